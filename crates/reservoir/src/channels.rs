//! Each closed loop of an evaluation with its output channels judged alone, as every front end
//! shows them (the printed reproduce report, the dashboard's candidate view, Python): the
//! paper's class beside the strict one, and per channel `E_i` at the best shift of the mean,
//! `E_i` at its own best shift, the output's range against the target's and whether it is
//! flat (below half the target's range: `metrics::FLAT_CHANNEL_FRACTION`).

use serde::{Deserialize, Serialize};

use crate::evaluation::Evaluation;
use crate::metrics::ShiftedNrmse;
use crate::plan::PlanEvaluation;

/// One output channel of a closed loop against its target.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct JudgedChannel {
    /// `E_i` at the best shift of the two channels' mean (the paper's comparison).
    pub error: f64,
    /// `E_i` at its own best shift (None: stored before channels were judged).
    pub own_error: Option<f64>,
    /// The output's range over the window.
    pub output_range: Option<f64>,
    /// The target's range over the window.
    pub target_range: Option<f64>,
    /// Whether the output's range is below half the target's.
    pub flat: bool,
}

/// One closed loop of an evaluation, judged per channel.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JudgedLoop {
    /// The loop's name: `A`, `B` or a plan check's.
    pub name: String,
    /// The target its error is against (a plan check without `expect` has none).
    pub target: Option<String>,
    /// Its class by the rule the evaluation used (the paper's unless the config is strict).
    pub class: String,
    /// Its class by the strict rule (None: stored before it was judged, or not classified).
    pub strict_class: Option<String>,
    /// The mean error against its target (None: not measured).
    pub error: Option<f64>,
    /// Each output channel (empty without an error).
    pub channels: Vec<JudgedChannel>,
}

/// Each channel of `error`.
pub fn judged_channels(error: &ShiftedNrmse) -> Vec<JudgedChannel> {
    let flat = error.flat_channels();
    (0..2)
        .map(|i| {
            let alone = error.channels.map(|c| c[i]);
            JudgedChannel {
                error: error.per_channel[i],
                own_error: alone.map(|c| c.error),
                output_range: alone.map(|c| c.output_range),
                target_range: alone.map(|c| c.target_range),
                flat: flat[i],
            }
        })
        .collect()
}

impl Evaluation {
    /// Closed loops A and B judged per channel (those that ran).
    pub fn judged_loops(&self) -> Vec<JudgedLoop> {
        ["A", "B"]
            .iter()
            .zip(&self.closed_loop)
            .filter_map(|(name, summary)| {
                let summary = summary.as_ref()?;
                let c = summary.classification.as_ref();
                Some(JudgedLoop {
                    name: name.to_string(),
                    target: Some(name.to_string()),
                    class: c.map_or_else(|| "not classified".into(), |c| c.class.to_string()),
                    strict_class: c.and_then(|c| c.strict_class).map(|k| k.to_string()),
                    error: summary.reconstruction.map(|e| e.error),
                    channels: summary
                        .reconstruction
                        .as_ref()
                        .map_or_else(Vec::new, judged_channels),
                })
            })
            .collect()
    }
}

impl PlanEvaluation {
    /// The plan's closed-loop checks judged per channel, in plan order.
    pub fn judged_loops(&self) -> Vec<JudgedLoop> {
        self.checks
            .iter()
            .map(|check| JudgedLoop {
                name: check.name.clone(),
                target: check.expect.clone(),
                class: check.class.clone(),
                strict_class: check.strict_class.clone(),
                error: check.reconstruction.map(|e| e.error),
                channels: check
                    .reconstruction
                    .as_ref()
                    .map_or_else(Vec::new, judged_channels),
            })
            .collect()
    }
}
