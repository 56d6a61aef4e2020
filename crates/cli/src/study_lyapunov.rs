//! `mfprc study lyapunov [--of DIR]`: the flags of the measurement
//! (`mfprc_attractor::lyapunov`); its report is `mfprc_reports::lyapunov`'s.

use anyhow::bail;
use mfprc_attractor::{Lyapunov, StudyKind};

/// The flags of the measurement (all `lyapunov` only).
#[derive(Debug, Default, clap::Args)]
pub struct LyapunovArgs {
    /// `lyapunov`: control steps measured (default 4000).
    #[arg(long)]
    pub lyapunov_steps: Option<usize>,
    /// `lyapunov`: control steps between renormalisations (default 50).
    #[arg(long)]
    pub renormalise_every: Option<usize>,
    /// `lyapunov`: perturbed copies, each from its own random direction (default 4).
    #[arg(long)]
    pub perturbations: Option<usize>,
    /// `lyapunov`: the distance copies are set back to, in tendon lengths (m) and rates (m/s)
    /// (default 0.01).
    #[arg(long)]
    pub perturbation_size: Option<f64>,
}

impl LyapunovArgs {
    /// The measurement the flags describe; an error names the flag.
    pub fn lyapunov(&self, kind: StudyKind) -> anyhow::Result<Option<Lyapunov>> {
        let any = self.lyapunov_steps.is_some()
            || self.renormalise_every.is_some()
            || self.perturbations.is_some()
            || self.perturbation_size.is_some();
        if kind != StudyKind::Lyapunov {
            if any {
                bail!(
                    "--lyapunov-steps, --renormalise-every, --perturbations and --perturbation-size are for `lyapunov`"
                );
            }
            return Ok(None);
        }
        let d = Lyapunov::default();
        let l = Lyapunov {
            steps: self.lyapunov_steps.unwrap_or(d.steps),
            every: self.renormalise_every.unwrap_or(d.every),
            directions: self.perturbations.unwrap_or(d.directions),
            size: self.perturbation_size.unwrap_or(d.size),
        };
        l.validate().map_err(|(field, reason)| {
            let flag = match field {
                "steps" => "--lyapunov-steps",
                "every" => "--renormalise-every",
                "directions" => "--perturbations",
                _ => "--perturbation-size",
            };
            anyhow::anyhow!("{flag} {reason}")
        })?;
        Ok(Some(l))
    }
}
