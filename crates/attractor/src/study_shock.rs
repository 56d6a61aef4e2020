//! The `shock` study's jobs (`crate::study`): one level of the minimal-critical-shock search
//! (`crate::shock`). Job 0 is the closed loop from `s_X^I` (`from`) unperturbed, the attractor
//! every shock is measured against; job `1 + i` is the same loop with `pushes[i]` alone, one
//! impulse on one node. The search (which magnitudes a level tries) lives in `crate::shock`;
//! a level is an ordinary study, so it runs embedded or on a cluster like any other.

use crate::ClosedLoopSpec;
use crate::closed_loop_spec::BodyBounds;
use crate::closed_loop_spec::{InitialCondition, Push};
use crate::study::{StudyError, StudySpec, bad};

/// Most shocks (jobs after the unperturbed one) in one level.
pub const MAX_SHOCKS: usize = 10_000;

impl StudySpec {
    /// The jobs of a `shock` level (module docs).
    pub(crate) fn shock_jobs(&self) -> Vec<ClosedLoopSpec> {
        let initial = InitialCondition::Trained { target: self.from };
        std::iter::once(self.job(initial, Vec::new()))
            .chain(self.pushes.iter().map(|&p| self.job(initial, vec![p])))
            .collect()
    }

    /// `pushes`: 1..=[`MAX_SHOCKS`] shocks, each valid on its own job (its field named by its
    /// index in the study's list).
    pub(crate) fn validate_shock(&self, body: BodyBounds) -> Result<(), StudyError> {
        if self.pushes.is_empty() || self.pushes.len() > MAX_SHOCKS {
            return Err(bad(
                "pushes",
                format!(
                    "must hold 1..={MAX_SHOCKS} shocks (one job each), got {}",
                    self.pushes.len()
                ),
            ));
        }
        if self.stiffness.is_some() {
            return Err(bad(
                "stiffness",
                "does not apply to `shock`: the shocks start from the trained states as trained",
            ));
        }
        for (i, &p) in self.pushes.iter().enumerate() {
            if p.impulse.iter().all(|&x| x == 0.0) {
                return Err(bad(
                    &format!("pushes[{i}].impulse"),
                    "must not be zero: the unperturbed loop is job 0 already",
                ));
            }
            let job = self.job(InitialCondition::Trained { target: self.from }, vec![p]);
            job.validate_for(body).map_err(|e| {
                let field = e.field.replacen("pushes[0]", &format!("pushes[{i}]"), 1);
                bad(&field, e.reason)
            })?;
        }
        Ok(())
    }
}

/// The shock of job `job` of a `shock` level with these `pushes` (None for job 0, the
/// unperturbed loop, and for a job beyond the list).
pub fn shock_of_job(pushes: &[Push], job: u64) -> Option<Push> {
    let i = usize::try_from(job).ok()?.checked_sub(1)?;
    pushes.get(i).copied()
}
