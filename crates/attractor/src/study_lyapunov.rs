//! The `lyapunov` study's jobs (`crate::study`): each attractor's largest finite-time
//! Lyapunov exponent, and the conditional exponent of the training drives
//! (`crate::lyapunov`).
//!
//! **Jobs.** The closed loops first: from `s_A^I` and `s_B^I` (the trained attractors), or,
//! with `cases`, each case as given (one per distinct attractor of an earlier study, planned
//! like `spectra`'s), each measuring from where it ends. Then the two training drives, `d_A`
//! and `d_B` (`u_{0,0}` and `u_{1,1}`) for `drive_steps` from rest on the resting face
//! (`drive_face`, else the subject's, where training starts), each measuring the drive going
//! on: negative means the body forgets where it started, which the one readout for both
//! targets relies on.

use mfprc_reservoir::TargetId;

use crate::ClosedLoopSpec;
use crate::closed_loop_spec::BodyBounds;
use crate::closed_loop_spec::InitialCondition;
use crate::study::{StudyError, StudySpec, bad};

impl StudySpec {
    /// The jobs of a `lyapunov` study (module docs); `default_face` is the subject's resting
    /// face.
    pub(crate) fn lyapunov_jobs(&self, default_face: u8) -> Vec<ClosedLoopSpec> {
        let l = Some(self.lyapunov);
        let mut jobs: Vec<ClosedLoopSpec> = if self.cases.is_empty() {
            TargetId::BOTH
                .map(|target| self.job(InitialCondition::Trained { target }, Vec::new()))
                .to_vec()
        } else {
            self.cases.clone()
        };
        for job in &mut jobs {
            job.lyapunov = l;
        }
        let face = self.drive_face.unwrap_or(default_face);
        for pq in [0.0, 1.0] {
            let drive = self.job(
                InitialCondition::Drive {
                    p: pq,
                    q: pq,
                    face,
                    steps: self.drive_steps,
                },
                Vec::new(),
            );
            jobs.push(ClosedLoopSpec {
                steps: 0,
                lyapunov: l,
                ..drive
            });
        }
        jobs
    }

    /// The measurement's fields, the cases and the drives.
    pub(crate) fn validate_lyapunov(&self, body: BodyBounds) -> Result<(), StudyError> {
        self.lyapunov
            .validate()
            .map_err(|(field, reason)| bad(&format!("lyapunov.{field}"), reason))?;
        if self.cases.len() > crate::study::MAX_SPECTRA_CASES {
            return Err(bad(
                "cases",
                format!(
                    "must hold at most {} closed loops, got {}",
                    crate::study::MAX_SPECTRA_CASES,
                    self.cases.len()
                ),
            ));
        }
        for (i, c) in self.cases.iter().enumerate() {
            let case = ClosedLoopSpec {
                lyapunov: Some(self.lyapunov),
                ..c.clone()
            };
            case.validate_for(body)
                .map_err(|e| bad(&format!("cases[{i}].{}", e.field), e.reason))?;
            if case.steps == 0 {
                return Err(bad(
                    &format!("cases[{i}].steps"),
                    "must be at least 2: a case is a closed loop",
                ));
            }
        }
        if self.stiffness.is_some() {
            return Err(bad(
                "stiffness",
                "does not apply to `lyapunov`: it measures the subject as trained",
            ));
        }
        self.validate_drive()?;
        if let Some(f) = self.drive_face {
            crate::closed_loop_spec::validate_face("", f, body.faces)
                .map_err(|e| bad("drive_face", e.reason))?;
        }
        Ok(())
    }
}
