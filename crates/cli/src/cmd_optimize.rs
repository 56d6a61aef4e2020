//! `mfprc optimize`: NSGA-II presets on standard test problems (owned by the nsga2 work).

/// Arguments of `mfprc optimize`.
#[derive(Debug, clap::Args)]
pub struct OptimizeArgs {}

pub fn run(_args: OptimizeArgs) -> anyhow::Result<()> {
    anyhow::bail!("mfprc optimize is not built yet")
}
