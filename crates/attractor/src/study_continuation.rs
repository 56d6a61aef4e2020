//! The `continuation` study's jobs (`crate::study`): attractors followed across one body or
//! environment parameter, after Attractors.jl's global continuation (Datseris et al. 2023),
//! with a sweep up and down for hysteresis.
//!
//! **Jobs.** First the four chains of [`CHAINS`]: from `s_A^I` and from `s_B^I`, the values
//! of `sweep_param` visited upwards, then downwards, each value's loop starting from the end
//! state of the loop at the value before (`ClosedLoopSpec::continuation`). Then for each value
//! (outer) the independent starts: `s_A^I`, `s_B^I`, and the `samples` draws of the stability
//! sampler (`crate::study_stability`, the same `(p, q, face)` at every value, so a basin's
//! share can be followed draw by draw).
//!
//! **How the value is set.** Post-learning, the readout kept, like the paper's Fig. 8: the
//! trained states get it set on the live simulation at the initial condition, and so do the
//! drives of a stiffness, which run on the trained body (the `stiffness`/`bifurcation` rule:
//! the chain's `k_act` loops from `s_B^I` are the bifurcation study's). A drive of a gravity or
//! friction study runs on the body built with the value, as a `sweep`'s rest starts do (the
//! robot is on the Moon from the start of its drive); setting it again after the drive
//! changes nothing.

use mfprc_reservoir::TargetId;

use crate::ClosedLoopSpec;
use crate::closed_loop_spec::BodyBounds;
use crate::closed_loop_spec::{Continuation, InitialCondition, MAX_CHAIN_VALUES};
use crate::study::{StudyError, StudySpec, bad};
use crate::study_sweep::SweepParam;

/// The direction of a chain through the values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// From the lowest value up.
    Up,
    /// From the highest value down.
    Down,
}

impl Direction {
    /// `up` or `down`.
    pub fn as_str(self) -> &'static str {
        match self {
            Direction::Up => "up",
            Direction::Down => "down",
        }
    }
}

/// The chains of a continuation study, in job order: `(start, direction)`.
pub const CHAINS: [(TargetId, Direction); 4] = [
    (TargetId::A, Direction::Up),
    (TargetId::B, Direction::Up),
    (TargetId::A, Direction::Down),
    (TargetId::B, Direction::Down),
];

impl StudySpec {
    /// The jobs of a `continuation` study (module docs).
    pub(crate) fn continuation_jobs(&self) -> Vec<ClosedLoopSpec> {
        let values = self.sweep_values();
        let param = self.sweep_param;
        let chain = |values: Vec<f64>| Some(Continuation { param, values });
        let mut jobs = Vec::with_capacity(self.job_count());
        for (target, direction) in CHAINS {
            let mut ordered = values.clone();
            if direction == Direction::Down {
                ordered.reverse();
            }
            jobs.push(ClosedLoopSpec {
                continuation: chain(ordered),
                ..self.job(InitialCondition::Trained { target }, Vec::new())
            });
        }
        let built = matches!(param, SweepParam::Gravity | SweepParam::Friction);
        for &value in &values {
            for target in TargetId::BOTH {
                jobs.push(ClosedLoopSpec {
                    continuation: chain(vec![value]),
                    ..self.job(InitialCondition::Trained { target }, Vec::new())
                });
            }
            for i in 0..self.samples {
                let d = self.stability_draw(i);
                let job = self.drive_job(d.p, d.q, d.face);
                jobs.push(ClosedLoopSpec {
                    overrides: if built {
                        param.set(job.overrides, value)
                    } else {
                        job.overrides
                    },
                    continuation: chain(vec![value]),
                    ..job
                });
            }
        }
        jobs
    }

    /// The number of jobs: the chains, then two trained starts and the draws per value.
    pub(crate) fn continuation_job_count(&self) -> usize {
        CHAINS.len() + self.sweep_values().len() * (2 + self.samples)
    }

    /// The fields a `continuation` study uses: the parameter's range and step, the draws
    /// (`samples` may be 0: the trained starts and the chains alone), `faces` and the drives.
    pub(crate) fn validate_continuation(&self, body: BodyBounds) -> Result<(), StudyError> {
        self.validate_sweep()?;
        let n = self.sweep_values().len();
        if n > MAX_CHAIN_VALUES {
            return Err(bad(
                "sweep_step",
                format!("gives {n} values, more than a chain's {MAX_CHAIN_VALUES}"),
            ));
        }
        if self.stiffness.is_some() {
            return Err(bad(
                "stiffness",
                "is set by a `continuation` study's parameter: leave it out",
            ));
        }
        if self.tail == 0 {
            return Err(bad(
                "tail",
                "must be at least 1: a `continuation` study matches attractors by their final outputs",
            ));
        }
        // `samples` may be 0: the trained starts and the chains alone.
        self.validate_draws(0, body)
    }
}
