//! F3 and the closed-loop diagnostics of one evaluation, from what the two closed loops
//! recorded: shared by the six-bar's procedure (`evaluate`) and any structure's
//! (`structure_evaluate`), so both score a closed loop the same way.

use crate::classify::classify;
use crate::eval_config::EvalConfig;
use crate::evaluation::{ClosedLoopSummary, EvalFailure, Evaluation};
use crate::fitness::RECONSTRUCTION_ERROR_CAP;
use crate::metrics::{
    MetricScratch, final_window, locomotion_distance, path_length, shifted_nrmse,
};
use crate::target::{Target, TargetId};

/// What one closed loop left to score.
#[derive(Debug)]
pub(crate) struct ClosedLoopRecord<'a> {
    /// Every step's readout output.
    pub(crate) y: &'a [[f64; 2]],
    /// Every step's centre of mass.
    pub(crate) com: &'a [[f64; 3]],
    /// The bottom face over the locomotion window.
    pub(crate) bottom_face: Option<u8>,
    /// The global step at which it stopped, and why.
    pub(crate) diverged: Option<(u64, String)>,
    /// Steps whose command was clipped.
    pub(crate) clipped_steps: usize,
    /// Largest |axial spin| of any bar, rad/s.
    pub(crate) max_axial_spin: f64,
}

/// Writes both closed loops' summaries into `evaluation` (failures included, A before B) and
/// returns F3 = -(F3A + F3B): a diverged loop or a failed metric scores the cap.
pub(crate) fn score_closed_loops(
    records: [ClosedLoopRecord<'_>; 2],
    clipped: bool,
    targets: &[Target; 2],
    config: &EvalConfig,
    scratch: &mut MetricScratch,
    evaluation: &mut Evaluation,
) -> f64 {
    let window = config.fitness.locomotion_window;
    let first_step = config.open_loop_steps as i64;
    let mut errors = [RECONSTRUCTION_ERROR_CAP; 2];
    for (k, (id, record)) in TargetId::BOTH.into_iter().zip(records).enumerate() {
        let mut summary = ClosedLoopSummary {
            steps: record.y.len(),
            clipped,
            clipped_fraction: record.clipped_steps as f64 / record.y.len().max(1) as f64,
            reconstruction: None,
            classification: None,
            distance: locomotion_distance(record.com, window),
            path_length: path_length(record.com, window),
            bottom_face: record.bottom_face,
            max_axial_spin: record.max_axial_spin,
        };
        if let Some((step, reason)) = record.diverged {
            evaluation.failures.push(EvalFailure::ClosedLoopDiverged {
                target: id,
                step,
                reason,
            });
        } else {
            let (y, start) =
                final_window(record.y, first_step, config.fitness.reconstruction_window);
            match shifted_nrmse(
                y,
                start,
                &targets[k],
                config.fitness.reconstruction_max_shift,
                scratch,
            ) {
                Ok(e) => {
                    errors[k] = if e.error.is_finite() {
                        e.error.min(RECONSTRUCTION_ERROR_CAP)
                    } else {
                        RECONSTRUCTION_ERROR_CAP
                    };
                    summary.reconstruction = Some(e);
                }
                Err(e) => evaluation.failures.push(EvalFailure::Metric {
                    what: format!("reconstruction {id:?}"),
                    message: e.to_string(),
                }),
            }
            match classify(
                record.y,
                first_step,
                &targets[0],
                &targets[1],
                &config.classifier,
                scratch,
            ) {
                Ok(c) => summary.classification = Some(c),
                Err(e) => evaluation.failures.push(EvalFailure::Metric {
                    what: format!("classification {id:?}"),
                    message: e.to_string(),
                }),
            }
        }
        evaluation.closed_loop[k] = Some(summary);
    }
    -(errors[0] + errors[1])
}
