//! What the paper's procedure computes from its records, whatever the body: the open-loop
//! summary, F2's objective, the trained readout, and F3 with the closed-loop diagnostics.
//! The paper's procedure (`evaluate`) computes them the same way on every body; the
//! reservoir's dimension is the body's.

use crate::classify::classify;
use crate::early_stop::EarlyStopRecord;
use crate::eval_config::EvalConfig;
use crate::evaluation::{
    ClosedLoopSummary, EvalFailure, Evaluation, OpenLoopSummary, ReadoutSummary,
};
use crate::fitness::{Fitness, RECONSTRUCTION_ERROR_CAP};
use crate::metrics::{
    BehaviorDifference, MetricError, MetricScratch, final_window, locomotion_distance, path_length,
    shifted_nrmse,
};
use crate::ridge::{RidgeAccumulator, teacher_forced_nrmse_columns};
use crate::target::{Target, TargetId};

/// An open loop's summary from its centre-of-mass record, its bottom face over the
/// locomotion window and its largest axial spin.
pub(crate) fn open_loop_summary(
    com: &[[f64; 3]],
    bottom_face: Option<u8>,
    max_axial_spin: f64,
    config: &EvalConfig,
) -> OpenLoopSummary {
    let window = config.fitness.locomotion_window;
    let distance = locomotion_distance(com, window);
    let duration = window.min(com.len()) as f64 * config.robot.control_period();
    OpenLoopSummary {
        steps: com.len(),
        distance,
        speed: if duration > 0.0 {
            distance / duration
        } else {
            0.0
        },
        path_length: path_length(com, window),
        bottom_face,
        max_axial_spin,
    }
}

/// F2 from the behaviour difference, recorded in `evaluation`; a failed metric scores worst.
pub(crate) fn behaviour_objective(
    result: Result<BehaviorDifference, MetricError>,
    config: &EvalConfig,
    evaluation: &mut Evaluation,
) -> f64 {
    match result {
        Ok(bd) => {
            evaluation.behavior_difference = Some(bd);
            bd.value(config.fitness.behavior.normalisation)
        }
        Err(e) => {
            evaluation.failures.push(EvalFailure::Metric {
                what: "behavior_difference".into(),
                message: e.to_string(),
            });
            Fitness::WORST.behavior_difference
        }
    }
}

/// The multifunctional readout from both open loops' records (`dim` channels a sample, one
/// sample after the other): `R = [r_A, r_B]` paired with the next step's targets, and the
/// teacher-forced error on each half.
pub(crate) fn train_readout(
    records: [&[f64]; 2],
    dim: usize,
    targets: &[Target; 2],
    config: &EvalConfig,
) -> Result<ReadoutSummary, String> {
    let mut accumulator = RidgeAccumulator::with_dim(config.ridge, dim);
    let mut next_targets: [Vec<[f64; 2]>; 2] = [Vec::new(), Vec::new()];
    for (k, columns) in records.iter().enumerate() {
        // D holds d(t + 1) for each r(t).
        let d = &mut next_targets[k];
        d.resize(columns.len() / dim, [0.0; 2]);
        targets[k].fill(1, d);
        accumulator
            .add_columns(columns, d)
            .map_err(|e| e.to_string())?;
    }
    let fit = accumulator.fit().map_err(|e| e.to_string())?;
    let mut teacher = [[f64::NAN; 2]; 2];
    for (k, columns) in records.iter().enumerate() {
        teacher[k] = teacher_forced_nrmse_columns(&fit.readout, columns, &next_targets[k])
            .map_err(|e| e.to_string())?;
    }
    Ok(ReadoutSummary {
        readout: fit.readout,
        solver: fit.solver,
        relative_residual: fit.relative_residual,
        teacher_forced_nrmse: teacher,
    })
}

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
    /// The fraction of the simulated commands that clipping changed.
    pub(crate) clipped_fraction: f64,
    /// Largest |axial spin| of any bar, rad/s.
    pub(crate) max_axial_spin: f64,
    /// Where early identification stopped it.
    pub(crate) early_stop: Option<EarlyStopRecord>,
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
            clipped_fraction: record.clipped_fraction,
            reconstruction: None,
            classification: None,
            distance: locomotion_distance(record.com, window),
            path_length: path_length(record.com, window),
            bottom_face: record.bottom_face,
            max_axial_spin: record.max_axial_spin,
            early_stop: record.early_stop,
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
                    errors[k] = config.fitness.reconstruction_term(&e);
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
