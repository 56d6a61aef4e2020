//! `mfprc simulate`: open-loop drive of the robot with a Lissajous signal.

/// Arguments of `mfprc simulate`.
#[derive(Debug, clap::Args)]
pub struct SimulateArgs {}

pub fn run(_args: SimulateArgs) -> anyhow::Result<()> {
    anyhow::bail!("mfprc simulate is not built yet")
}
