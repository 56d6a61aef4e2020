//! What a closed loop gives back ([`ClosedLoopResult`]: class, errors, bottom faces,
//! distance, `y1` extrema, tail, optional trace, a drive's touch windows) and the numbers a
//! worker reports of it ([`ClosedLoopResult::objectives`], [`class_code`]).

use mfprc_reservoir::plan::Overrides;
use mfprc_reservoir::{
    AttractorClass, ClassAmong, Classification, ClassificationAmong, Clipping,
    RECONSTRUCTION_ERROR_CAP,
};
use serde::{Deserialize, Serialize};

use crate::lyapunov::LyapunovRecord;

use crate::closed_loop_spec::{ClosedLoopSpec, InitialCondition, Stiffness};
use crate::early_stop::EarlyStopRecord;
use crate::study_sweep::SweepParam;

/// The touch sensors (12 on the six-bar) over one window `[start, end)` of an open-loop drive.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TouchWindow {
    /// First drive step of the window.
    pub start: usize,
    /// One past the last drive step.
    pub end: usize,
    /// Fraction of the window's steps in which each node (0..12 on the six-bar) touched the
    /// floor.
    pub rates: Vec<f64>,
    /// The face of the three most frequently touching nodes (None: they form no face).
    pub bottom_face: Option<u8>,
}

/// One decimated sample of a closed loop.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TracePoint {
    /// Closed-loop step.
    pub step: usize,
    /// Readout output.
    pub y: [f64; 2],
    /// Centre of mass, m.
    pub com: [f64; 3],
    /// Touch flags of the nodes as bits, node n at bit n (12 on the six-bar, at most 64).
    pub touch: u64,
}

/// Where a closed loop stopped early.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClosedLoopDivergence {
    /// Closed-loop step.
    pub step: usize,
    /// Why (physics or `|y| > max_output`).
    pub reason: String,
}

/// What a closed loop shows.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClosedLoopResult {
    /// The initial condition it ran from (echoed from the spec).
    pub initial: InitialCondition,
    /// The stiffness after training it ran with (echoed from the spec; None: unchanged).
    #[serde(default)]
    pub stiffness: Option<Stiffness>,
    /// The stiffness it was retrained with (echoed from the spec; None: not retrained).
    #[serde(default)]
    pub retrain: Option<Stiffness>,
    /// The body and environment of its rest or drive start (echoed from the spec; empty:
    /// the subject's robot).
    #[serde(default, skip_serializing_if = "Overrides::is_empty")]
    pub overrides: Overrides,
    /// Closed-loop steps completed.
    pub steps: usize,
    /// The policy asked for.
    pub clipping: Clipping,
    /// Whether the reported run was clipped (policy `always`, or `after_divergence` rerun).
    pub clipped: bool,
    /// Whether `after_divergence` had to rerun the closed loop clipped.
    pub clip_triggered: bool,
    /// Fraction of commands that clipping changed.
    pub clipped_fraction: f64,
    /// Set when the (reported) run diverged.
    pub diverged: Option<ClosedLoopDivergence>,
    /// Bottom face at the initial condition (trained: over the final 1000 open-loop steps;
    /// rest: the touching nodes at rest; drive: over the final `final_window` drive steps).
    pub initial_bottom_face: Option<u8>,
    /// Bottom face over the final `final_window` steps.
    pub final_bottom_face: Option<u8>,
    /// COM xy distance over the final `final_window` steps, m.
    pub distance: f64,
    /// `distance` per second.
    pub speed: f64,
    /// COM xy path over the final `final_window` steps, m.
    pub path_length: f64,
    /// Appendix C class with its errors and ACF peak (None if diverged).
    pub classification: Option<Classification>,
    /// A training plan's subject only: the class among its K targets (Appendix C's rule
    /// against each, the nearest under the threshold wins), with the winner's name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub among: Option<PlanClass>,
    /// Local maxima of `y1` over the final `extrema_window` steps (bifurcation diagrams).
    pub y1_maxima: Vec<f64>,
    /// Local minima of `y1` over the same window.
    pub y1_minima: Vec<f64>,
    /// The final `tail` outputs.
    pub tail: Vec<[f64; 2]>,
    /// Decimated trace (empty unless `trace_every > 0`).
    pub trace: Vec<TracePoint>,
    /// Physics steps simulated (drive included).
    pub physics_steps: u64,
    /// The drive's touch windows, in the spec's order (`touch_windows`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub drive_touch: Vec<TouchWindow>,
    /// Set when early identification stopped the loop (`steps` is then the length it stands
    /// for, and the final windows come from the identified attractor).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub early_stop: Option<EarlyStopRecord>,
    /// The parameter value the loop ran with, set after its initial condition (a spec's
    /// `continuation`; None without one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parameter: Option<ParameterValue>,
    /// A continuation chain's further loops, each from the end state of the one before at the
    /// chain's next value, in chain order (empty without a chain, and after a divergence).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub continued: Vec<ClosedLoopResult>,
    /// The finite-time Lyapunov exponent measured from where the loop (or, with no closed
    /// loop, the drive) ended (a spec's `lyapunov`; None without one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lyapunov: Option<LyapunovRecord>,
}

/// One value of a continuation parameter.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParameterValue {
    /// The parameter.
    pub param: SweepParam,
    /// Its value.
    pub value: f64,
}

/// A closed loop's class among a plan's K targets.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanClass {
    /// The name of the target it reproduces (None: no target).
    pub target: Option<String>,
    /// The targets' names, in plan order (what `classification.errors` are against).
    pub names: Vec<String>,
    /// The class with every quantity that decided it.
    pub classification: ClassificationAmong,
}

/// The class code of a plan's target at `index`: 0 and 1 for the first two (the colours and
/// codes of A and B), 7 onwards for the rest.
pub fn target_class_code(index: usize) -> f64 {
    match index {
        0 | 1 => index as f64,
        k => (k + 5) as f64,
    }
}

/// The codes of [`class_code`] with their names (a plan's targets take the plan's names).
pub const CLASS_NAMES: [(i64, &str); 7] = [
    (0, "A"),
    (1, "B"),
    (2, "fixed point"),
    (3, "periodic"),
    (4, "other"),
    (5, "diverged"),
    (6, "unclassified"),
];

/// Numeric code of a result's class for the cluster's objective vector and CSVs: 0 A, 1 B,
/// 2 fixed point, 3 periodic, 4 other, 5 diverged, 6 unclassified; a plan's subject codes its
/// targets by [`target_class_code`].
pub fn class_code(result: &ClosedLoopResult) -> f64 {
    if let (None, Some(among)) = (&result.diverged, &result.among) {
        return among_code(among.classification.class);
    }
    match (&result.diverged, &result.classification) {
        (Some(_), _) => 5.0,
        (None, None) => 6.0,
        (None, Some(c)) => attractor_code(c.class),
    }
}

/// [`class_code`] by the strict rule (every output channel under the threshold,
/// `mfprc_reservoir::classify`): None where there is no strict class (no classification, or a
/// result stored before channels were judged).
pub fn strict_class_code(result: &ClosedLoopResult) -> Option<f64> {
    if result.diverged.is_some() {
        return Some(5.0);
    }
    if let Some(among) = &result.among {
        return among.classification.strict_class.map(among_code);
    }
    result
        .classification
        .as_ref()?
        .strict_class
        .map(attractor_code)
}

fn among_code(class: ClassAmong) -> f64 {
    match class {
        ClassAmong::Target { index } => target_class_code(index),
        ClassAmong::FixedPoint => 2.0,
        ClassAmong::Periodic => 3.0,
        ClassAmong::Other => 4.0,
    }
}

fn attractor_code(class: AttractorClass) -> f64 {
    match class {
        AttractorClass::A => 0.0,
        AttractorClass::B => 1.0,
        AttractorClass::FixedPoint => 2.0,
        AttractorClass::Periodic => 3.0,
        AttractorClass::Other => 4.0,
    }
}

impl ClosedLoopResult {
    /// The result of a job whose initial drive diverged before the closed loop began
    /// (`steps` 0, `diverged` at step 0 naming the drive step).
    pub(crate) fn drive_diverged(
        spec: &ClosedLoopSpec,
        drive_step: usize,
        reason: String,
        physics_steps: u64,
    ) -> ClosedLoopResult {
        ClosedLoopResult {
            diverged: Some(ClosedLoopDivergence {
                step: 0,
                reason: format!("the open-loop drive diverged at its step {drive_step}: {reason}"),
            }),
            physics_steps,
            ..ClosedLoopResult::before_any_step(spec)
        }
    }

    /// The result of a job that ran no closed-loop step: everything zero or empty.
    pub(crate) fn before_any_step(spec: &ClosedLoopSpec) -> ClosedLoopResult {
        ClosedLoopResult {
            initial: spec.initial,
            stiffness: spec.stiffness,
            retrain: spec.retrain,
            overrides: spec.overrides,
            steps: 0,
            clipping: spec.clipping,
            clipped: false,
            clip_triggered: false,
            clipped_fraction: 0.0,
            diverged: None,
            initial_bottom_face: None,
            final_bottom_face: None,
            distance: 0.0,
            speed: 0.0,
            path_length: 0.0,
            classification: None,
            among: None,
            y1_maxima: Vec::new(),
            y1_minima: Vec::new(),
            tail: Vec::new(),
            trace: Vec::new(),
            physics_steps: 0,
            drive_touch: Vec::new(),
            early_stop: None,
            parameter: None,
            continued: Vec::new(),
            lyapunov: None,
        }
    }

    /// Names of [`ClosedLoopResult::objectives`].
    pub const OBJECTIVE_NAMES: [&'static str; 4] = ["class", "error_a", "error_b", "distance"];

    /// The objectives recorded for a job that cannot run (an invalid closed-loop spec):
    /// unclassified (class code 6), both errors at the cap, no distance. The worst a job
    /// can report, as [`mfprc_reservoir::Fitness::WORST`] is for an evaluation.
    pub const INVALID_JOB_OBJECTIVES: [f64; 4] =
        [6.0, RECONSTRUCTION_ERROR_CAP, RECONSTRUCTION_ERROR_CAP, 0.0];

    /// `[class code, E_A, E_B, distance]`, all finite (errors capped like `F3`).
    pub fn objectives(&self) -> [f64; 4] {
        let cap = |e: Option<f64>| {
            e.filter(|e| e.is_finite())
                .map_or(RECONSTRUCTION_ERROR_CAP, |e| {
                    e.min(RECONSTRUCTION_ERROR_CAP)
                })
        };
        let c = self.classification.as_ref();
        [
            class_code(self),
            cap(c.map(|c| c.error_a.error)),
            cap(c.map(|c| c.error_b.error)),
            if self.distance.is_finite() {
                self.distance
            } else {
                0.0
            },
        ]
    }
}

/// The attractor a result converged to, as a label for grouping: `A` and `B` for the trained
/// attractors (for a plan's subject, the name of the target among its K), otherwise the class
/// with the final bottom face (`periodic@16`), since the paper finds one attractor per bottom
/// face; `diverged` and `unclassified` for the rest.
pub fn attractor_label(result: &ClosedLoopResult) -> String {
    if result.diverged.is_some() {
        return "diverged".into();
    }
    if result.steps == 0 {
        let face = result
            .final_bottom_face
            .map_or_else(|| "none".to_string(), |f| f.to_string());
        return format!("open_loop@{face}");
    }
    let face = result.final_bottom_face;
    if let Some(among) = &result.among {
        return label_among(among.classification.class, &among.names, face);
    }
    let Some(c) = &result.classification else {
        return "unclassified".into();
    };
    let class = match c.class {
        AttractorClass::A => ClassAmong::Target { index: 0 },
        AttractorClass::B => ClassAmong::Target { index: 1 },
        AttractorClass::FixedPoint => ClassAmong::FixedPoint,
        AttractorClass::Periodic => ClassAmong::Periodic,
        AttractorClass::Other => ClassAmong::Other,
    };
    label_among(class, &["A".into(), "B".into()], face)
}

/// [`attractor_label`] of a class among targets named `names` with final bottom face `face`.
pub fn label_among(class: ClassAmong, names: &[String], face: Option<u8>) -> String {
    let face = face.map_or_else(|| "none".to_string(), |f| f.to_string());
    match class {
        ClassAmong::Target { index } => names
            .get(index)
            .cloned()
            .unwrap_or_else(|| format!("target {index}")),
        ClassAmong::FixedPoint => format!("fixed_point@{face}"),
        ClassAmong::Periodic => format!("periodic@{face}"),
        ClassAmong::Other => format!("other@{face}"),
    }
}
