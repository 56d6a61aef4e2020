//! One closed loop of a trained system from a chosen initial condition: `y(t) = W r(t - 1)`,
//! `u(t) = clip(y(t))`, exactly as in `evaluate`'s closed loop, for `steps` control steps,
//! with the stiffness optionally changed after training and scripted pushes on the way.
//!
//! Memory does not grow with `steps`: the outputs are kept in a ring of the longest window
//! the analysis needs (the classifier's 10 000 steps by default), the final-window distance,
//! path and bottom face are accumulated on the fly, and the optional trace is decimated and
//! capped ([`MAX_TRACE_POINTS`]).
//!
//! Time: a closed loop from `s_X^I` continues the global step count at `T`; from rest at 0;
//! after a drive of `n` steps at `n`. (The classifier's time shifts of up to 500 steps cover
//! a full period of any target in the phenotype bounds, so the origin does not change a
//! class.)

use std::collections::VecDeque;

use mfprc_reservoir::{
    AttractorClass, Classification, Clipping, MAX_STEPS, MetricScratch, RECONSTRUCTION_ERROR_CAP,
    ReservoirSample, Target, TargetId, classify, clipped_command,
};
use mfprc_tensegrity::{Face, NODE_COUNT, Observation, Robot, TouchCounter};
use serde::{Deserialize, Serialize};

use crate::drive::{MAX_TOUCH_WINDOWS, NoStart, Start, TouchWindow, prepare};
use crate::subject::Subject;

/// Most trace points a closed loop may record.
pub const MAX_TRACE_POINTS: usize = 200_000;
/// Most pushes in one closed loop.
pub const MAX_PUSHES: usize = 1000;
/// Most local extrema of `y1` reported (each of maxima and minima).
pub const MAX_EXTREMA: usize = 2000;

/// Where a closed loop starts.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum InitialCondition {
    /// `s_A^I` or `s_B^I`, continuing the open loop it ended.
    Trained {
        /// Which open loop.
        target: TargetId,
    },
    /// The robot at rest on `face` (1..=20, the labelling of `mfprc_tensegrity::Face`).
    Rest {
        /// The bottom face.
        face: u8,
    },
    /// The end state of an open-loop drive by `u_{p,q}(t)` (paper Eqs. basin_input and
    /// basin_param: every Lissajous parameter of channel 1 is `(1 - p) x_1 + p x_3`, of
    /// channel 2 `(1 - q) x_2 + q x_4`) for `steps` steps from rest on `face`.
    Drive {
        /// Interpolation of channel 1 from target A (0) to B (1).
        p: f64,
        /// Interpolation of channel 2 from target A (0) to B (1).
        q: f64,
        /// The bottom face of the resting state the drive starts from.
        face: u8,
        /// Drive length in control steps (the paper's 20 000).
        steps: usize,
    },
}

/// Stiffness applied after training, at the initial condition (paper Sec. IV E).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stiffness {
    /// All 24 passive tendons, N/m.
    pub passive: f64,
    /// Both actuators, N/m.
    pub actuator: f64,
}

/// An external impulse on one node before closed-loop step `step` (counted from the start of
/// the closed loop).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Push {
    /// Closed-loop step (0 = before the first command acts).
    pub step: usize,
    /// Node 0..12 (bar `node / 2`, its `+` end if even).
    pub node: u8,
    /// Impulse, N s, world frame (z up).
    pub impulse: [f64; 3],
}

/// Everything one closed-loop job does; `Default` is 80 000 steps from `s_A^I` with the
/// MuJoCo reference's clipping policy.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ClosedLoopSpec {
    /// The initial condition.
    pub initial: InitialCondition,
    /// Closed-loop control steps (80 000, the paper's persistence and basin length); 0 with a
    /// `drive` initial condition: the open-loop drive only (Fig. 12).
    pub steps: usize,
    /// Command clipping (after divergence, 0.2..2.0: raw output unless the loop diverges,
    /// then the whole closed loop again from the same initial condition clipped).
    pub clipping: Clipping,
    /// Stiffness changed after training (None: the trained robot's).
    pub stiffness: Option<Stiffness>,
    /// Pre-learning: train the subject's phenotype again, with the robot's stiffness set to
    /// this, before the closed loop (the paper's Fig. 9); None: the subject as trained.
    #[serde(default)]
    pub retrain: Option<Stiffness>,
    /// Pushes, applied in step order.
    pub pushes: Vec<Push>,
    /// Final window of the distance, path and bottom face, steps (1000, the paper's Fig. 10c).
    pub final_window: usize,
    /// Final window in which local extrema of `y1` are listed (2000).
    pub extrema_window: usize,
    /// Final outputs kept for figures (1000).
    pub tail: usize,
    /// Record a trace point every this many steps (0: no trace).
    pub trace_every: usize,
    /// `drive` only: windows `[start, end)` of drive steps over which the touch sensors' rates
    /// and the bottom face are reported (Fig. 12); none by default.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub touch_windows: Vec<[usize; 2]>,
}

impl Default for ClosedLoopSpec {
    fn default() -> Self {
        ClosedLoopSpec {
            initial: InitialCondition::Trained {
                target: TargetId::A,
            },
            steps: 80_000,
            clipping: Clipping::AfterDivergence { min: 0.2, max: 2.0 },
            stiffness: None,
            retrain: None,
            pushes: Vec::new(),
            final_window: 1000,
            extrema_window: 2000,
            tail: 1000,
            trace_every: 0,
            touch_windows: Vec::new(),
        }
    }
}

/// A closed-loop spec that cannot run; `field` is the dotted field name.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("`{field}` {reason}")]
pub struct ClosedLoopError {
    /// The field.
    pub field: String,
    /// What is wrong.
    pub reason: String,
}

pub(crate) fn bad(field: impl Into<String>, reason: impl Into<String>) -> ClosedLoopError {
    ClosedLoopError {
        field: field.into(),
        reason: reason.into(),
    }
}

/// Checks a clipping policy (the same rule as `EvalConfig::validate`).
pub fn validate_clipping(field: &str, clipping: &Clipping) -> Result<(), ClosedLoopError> {
    if let Clipping::Always { min, max } | Clipping::AfterDivergence { min, max } = *clipping
        && !(min.is_finite() && max.is_finite() && min < max)
    {
        return Err(bad(
            field,
            format!("needs finite min < max, got {min}..{max}"),
        ));
    }
    Ok(())
}

/// Checks a face label.
pub fn validate_face(field: &str, face: u8) -> Result<(), ClosedLoopError> {
    if Face::from_label(face).is_none() {
        return Err(bad(
            field,
            format!("must be a face label in 1..=20, got {face}"),
        ));
    }
    Ok(())
}

/// Checks a stiffness change.
pub fn validate_stiffness(field: &str, s: &Stiffness) -> Result<(), ClosedLoopError> {
    for (name, k) in [("passive", s.passive), ("actuator", s.actuator)] {
        if !(k.is_finite() && k > 0.0 && k <= 1e6) {
            return Err(bad(
                format!("{field}.{name}"),
                format!("must be in (0, 1e6] N/m, got {k}"),
            ));
        }
    }
    Ok(())
}

impl ClosedLoopSpec {
    /// Checks every field; the error names it.
    pub fn validate(&self) -> Result<(), ClosedLoopError> {
        match self.initial {
            InitialCondition::Trained { .. } => {}
            InitialCondition::Rest { face } => validate_face("initial.face", face)?,
            InitialCondition::Drive { p, q, face, steps } => {
                for (name, v) in [("initial.p", p), ("initial.q", q)] {
                    if !v.is_finite() || v.abs() > 10.0 {
                        return Err(bad(name, format!("must be finite in [-10, 10], got {v}")));
                    }
                }
                validate_face("initial.face", face)?;
                if !(1..=MAX_STEPS).contains(&steps) {
                    return Err(bad(
                        "initial.steps",
                        format!("must be in 1..={MAX_STEPS}, got {steps}"),
                    ));
                }
            }
        }
        let drive_steps = match self.initial {
            InitialCondition::Drive { steps, .. } => Some(steps),
            _ => None,
        };
        if !(self.steps == 0 && drive_steps.is_some() || (2..=MAX_STEPS).contains(&self.steps)) {
            return Err(bad(
                "steps",
                format!(
                    "must be in 2..={MAX_STEPS} (or 0 after a drive: the drive only), got {}",
                    self.steps
                ),
            ));
        }
        if !self.touch_windows.is_empty() {
            let Some(drive_steps) = drive_steps else {
                return Err(bad(
                    "touch_windows",
                    "needs a `drive` initial condition (they are windows of the drive)",
                ));
            };
            if self.touch_windows.len() > MAX_TOUCH_WINDOWS {
                return Err(bad(
                    "touch_windows",
                    format!("at most {MAX_TOUCH_WINDOWS} windows"),
                ));
            }
            for (i, w) in self.touch_windows.iter().enumerate() {
                if !(w[0] < w[1] && w[1] <= drive_steps) {
                    return Err(bad(
                        format!("touch_windows[{i}]"),
                        format!(
                            "must be START..END with START < END <= the drive's {drive_steps} steps, got {}..{}",
                            w[0], w[1]
                        ),
                    ));
                }
            }
        }
        validate_clipping("clipping", &self.clipping)?;
        if let Some(s) = &self.stiffness {
            validate_stiffness("stiffness", s)?;
        }
        if let Some(s) = &self.retrain {
            validate_stiffness("retrain", s)?;
        }
        if self.pushes.len() > MAX_PUSHES {
            return Err(bad("pushes", format!("at most {MAX_PUSHES}")));
        }
        for (i, p) in self.pushes.iter().enumerate() {
            if p.step >= self.steps {
                return Err(bad(
                    format!("pushes[{i}].step"),
                    format!("must be below steps ({}), got {}", self.steps, p.step),
                ));
            }
            if usize::from(p.node) >= NODE_COUNT {
                return Err(bad(
                    format!("pushes[{i}].node"),
                    format!("must be in 0..{NODE_COUNT}, got {}", p.node),
                ));
            }
            if !p.impulse.iter().all(|x| x.is_finite() && x.abs() <= 1e3) {
                return Err(bad(
                    format!("pushes[{i}].impulse"),
                    format!(
                        "must be finite, at most 1000 N s each, got {}, {}, {}",
                        p.impulse[0], p.impulse[1], p.impulse[2]
                    ),
                ));
            }
        }
        for (name, v) in [
            ("final_window", self.final_window),
            ("extrema_window", self.extrema_window),
        ] {
            if !(1..=MAX_STEPS).contains(&v) {
                return Err(bad(name, format!("must be in 1..={MAX_STEPS}, got {v}")));
            }
        }
        if self.tail > 100_000 {
            return Err(bad(
                "tail",
                format!("must be at most 100000, got {}", self.tail),
            ));
        }
        if self.trace_every > 0 && self.steps / self.trace_every > MAX_TRACE_POINTS {
            return Err(bad(
                "trace_every",
                format!(
                    "{} steps every {} is more than {MAX_TRACE_POINTS} trace points",
                    self.steps, self.trace_every
                ),
            ));
        }
        Ok(())
    }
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
    /// Touch flags of nodes 0..12 as bits.
    pub touch: u16,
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
}

/// Numeric code of a result's class for the cluster's objective vector and CSVs.
pub fn class_code(result: &ClosedLoopResult) -> f64 {
    match (&result.diverged, &result.classification) {
        (Some(_), _) => 5.0,
        (None, None) => 6.0,
        (None, Some(c)) => match c.class {
            AttractorClass::A => 0.0,
            AttractorClass::B => 1.0,
            AttractorClass::FixedPoint => 2.0,
            AttractorClass::Periodic => 3.0,
            AttractorClass::Other => 4.0,
        },
    }
}

impl ClosedLoopResult {
    /// The result of a job whose initial drive diverged before the closed loop began
    /// (`steps` 0, `diverged` at step 0 naming the drive step).
    fn drive_diverged(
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
    fn before_any_step(spec: &ClosedLoopSpec) -> ClosedLoopResult {
        ClosedLoopResult {
            initial: spec.initial,
            stiffness: spec.stiffness,
            retrain: spec.retrain,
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
            y1_maxima: Vec::new(),
            y1_minima: Vec::new(),
            tail: Vec::new(),
            trace: Vec::new(),
            physics_steps: 0,
            drive_touch: Vec::new(),
        }
    }

    /// The result of a drive-only job (`steps` 0): the drive's bottom face and touch windows.
    fn drive_only(spec: &ClosedLoopSpec, start: Start) -> ClosedLoopResult {
        ClosedLoopResult {
            initial_bottom_face: start.bottom_face,
            final_bottom_face: start.bottom_face,
            physics_steps: start.physics_steps,
            drive_touch: start.drive_touch,
            ..ClosedLoopResult::before_any_step(spec)
        }
    }

    /// Names of [`ClosedLoopResult::objectives`].
    pub const OBJECTIVE_NAMES: [&'static str; 4] = ["class", "error_a", "error_b", "distance"];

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

/// Reusable buffers of [`run_closed_loop`], and whether a pre-learning job's retraining may
/// run its two open loops side by side ([`ClosedLoopScratch::set_parallel_training`]).
#[derive(Debug, Default)]
pub struct ClosedLoopScratch {
    metrics: MetricScratch,
    outputs: VecDeque<[f64; 2]>,
    parallel_training: bool,
}

impl ClosedLoopScratch {
    /// Lets a retraining job (`spec.retrain`) run its open loops A and B on two threads
    /// (`Evaluator::set_parallel_targets`; the same bits). For one-off jobs on a machine with
    /// a free core; a worker running one job per core leaves it off (the default).
    pub fn set_parallel_training(&mut self, parallel: bool) {
        self.parallel_training = parallel;
    }
}

/// What a closed loop shows as it runs, step by step (a replay); every method defaults to
/// doing nothing, and `()` is the observer that watches nothing. Observing never changes
/// the loop.
pub trait ClosedLoopObserver {
    /// Drive step `step` of a `drive` initial condition: the robot before it, the command.
    fn drive_step(&mut self, _step: usize, _observation: &Observation, _u: [f64; 2]) {}
    /// The closed loop (re)starts: `rerun` for the clipped rerun after a divergence.
    fn closed_loop_start(&mut self, _rerun: bool) {}
    /// Closed-loop step `step`: the robot before it, the readout output, the command.
    fn closed_loop_step(
        &mut self,
        _step: usize,
        _observation: &Observation,
        _y: [f64; 2],
        _u: [f64; 2],
    ) {
    }
}

impl ClosedLoopObserver for () {}

/// Runs one closed loop (module docs). `Err` only for an invalid spec or an initial
/// condition that cannot be made; divergence is a result.
pub fn run_closed_loop(
    subject: &Subject,
    spec: &ClosedLoopSpec,
    scratch: &mut ClosedLoopScratch,
) -> Result<ClosedLoopResult, ClosedLoopError> {
    run_closed_loop_observed(subject, spec, scratch, &mut ())
}

/// [`run_closed_loop`], reporting every drive and closed-loop step to `observer` (a
/// pre-learning job's training is not reported, only the closed loop after it).
pub fn run_closed_loop_observed(
    subject: &Subject,
    spec: &ClosedLoopSpec,
    scratch: &mut ClosedLoopScratch,
    observer: &mut dyn ClosedLoopObserver,
) -> Result<ClosedLoopResult, ClosedLoopError> {
    spec.validate()?;
    if let Some(k) = spec.retrain {
        // Pre-learning: the whole training again on the changed body, then this loop.
        let mut config = subject.config.clone();
        config.robot.passive.stiffness = k.passive;
        config.robot.actuators.stiffness = k.actuator;
        let inner = ClosedLoopSpec {
            retrain: None,
            ..spec.clone()
        };
        let mut result = match Subject::train(
            subject.source.clone(),
            &subject.phenotype,
            &config,
            &mut mfprc_reservoir::Evaluator::new().with_parallel_targets(scratch.parallel_training),
            &mut (),
        ) {
            Ok(retrained) => run_closed_loop_observed(&retrained, &inner, scratch, observer)?,
            Err(e) => ClosedLoopResult {
                diverged: Some(ClosedLoopDivergence {
                    step: 0,
                    reason: format!(
                        "retraining with k_pas {} and k_act {} failed: {e}",
                        k.passive, k.actuator
                    ),
                }),
                ..ClosedLoopResult::before_any_step(&inner)
            },
        };
        result.retrain = Some(k);
        return Ok(result);
    }
    let mut start = match prepare(subject, spec, observer) {
        Ok(start) => start,
        Err(NoStart::Invalid(e)) => return Err(e),
        Err(NoStart::DriveDiverged {
            step,
            reason,
            physics_steps,
        }) => {
            return Ok(ClosedLoopResult::drive_diverged(
                spec,
                step,
                reason,
                physics_steps,
            ));
        }
    };
    if spec.steps == 0 {
        return Ok(ClosedLoopResult::drive_only(spec, start));
    }
    let ic_physics = start.physics_steps;
    let drive_touch = std::mem::take(&mut start.drive_touch);
    let bounds = match spec.clipping {
        Clipping::Always { min, max } => Some([min, max]),
        _ => None,
    };
    let rerun = match spec.clipping {
        Clipping::AfterDivergence { min, max } => Some(([min, max], start.robot.snapshot())),
        _ => None,
    };
    let (previous, first_step, ic_face) = (start.previous, start.first_step, start.bottom_face);
    observer.closed_loop_start(false);
    let mut result = closed_loop(
        subject,
        spec,
        start.robot,
        previous,
        bounds,
        scratch,
        observer,
    );
    let mut physics = result.physics_steps;
    if let (Some(_), Some((clip, snapshot))) = (&result.diverged, rerun) {
        let robot =
            Robot::restore(&snapshot).map_err(|e| bad("initial", format!("snapshot: {e}")))?;
        observer.closed_loop_start(true);
        result = closed_loop(
            subject,
            spec,
            robot,
            previous,
            Some(clip),
            scratch,
            observer,
        );
        physics += result.physics_steps;
        result.clip_triggered = true;
    }
    result.clipping = spec.clipping;
    result.initial_bottom_face = ic_face;
    result.physics_steps = physics + ic_physics;
    result.drive_touch = drive_touch;
    let targets = Target::pair(&subject.phenotype);
    if result.diverged.is_none() && !scratch.outputs.is_empty() {
        let ring = scratch.outputs.make_contiguous();
        let ring_start = first_step as i64 + (result.steps - ring.len()) as i64;
        result.classification = classify(
            ring,
            ring_start,
            &targets[0],
            &targets[1],
            &subject.config.classifier,
            &mut scratch.metrics,
        )
        .ok();
    }
    let ring = scratch.outputs.make_contiguous();
    let extrema = &ring[ring.len().saturating_sub(spec.extrema_window)..];
    for w in extrema.windows(3) {
        let (a, b, c) = (w[0][0], w[1][0], w[2][0]);
        if a < b && b >= c && result.y1_maxima.len() < MAX_EXTREMA {
            result.y1_maxima.push(b);
        }
        if a > b && b <= c && result.y1_minima.len() < MAX_EXTREMA {
            result.y1_minima.push(b);
        }
    }
    result.tail = ring[ring.len().saturating_sub(spec.tail)..].to_vec();
    Ok(result)
}

/// The loop itself: `evaluate`'s closed loop with pushes, a bounded output ring and on-the-fly
/// final-window statistics.
fn closed_loop(
    subject: &Subject,
    spec: &ClosedLoopSpec,
    mut robot: Robot,
    mut previous: ReservoirSample,
    clip: Option<[f64; 2]>,
    scratch: &mut ClosedLoopScratch,
    observer: &mut dyn ClosedLoopObserver,
) -> ClosedLoopResult {
    let config = &subject.config;
    let classifier = &config.classifier;
    let keep = [
        classifier.reconstruction_window,
        classifier.fixed_point_window,
        classifier.acf_window,
        spec.extrema_window,
        spec.tail,
    ]
    .into_iter()
    .max()
    .unwrap_or(1)
    .min(spec.steps);
    scratch.outputs.clear();
    scratch.outputs.reserve(keep);
    if let Some(s) = &spec.stiffness {
        robot.set_passive_stiffness(s.passive);
        robot.set_actuator_stiffness(s.actuator);
    }
    let mut pushes = spec.pushes.clone();
    pushes.sort_by_key(|p| p.step);
    let mut next_push = 0;
    let window_start = spec.steps.saturating_sub(spec.final_window);
    let mut touch = TouchCounter::default();
    let mut window_first_com: Option<[f64; 3]> = None;
    let mut last_com = [0.0; 3];
    let mut path = 0.0;
    let mut observation = Observation::default();
    let mut diverged = None;
    let mut clipped_steps = 0usize;
    let mut trace = Vec::new();
    let start_physics = robot.physics_steps();
    let mut done = 0;
    for i in 0..spec.steps {
        while next_push < pushes.len() && pushes[next_push].step == i {
            let p = pushes[next_push];
            next_push += 1;
            if let Err(e) = robot.apply_node_impulse(usize::from(p.node), p.impulse) {
                diverged = Some(ClosedLoopDivergence {
                    step: i,
                    reason: e.to_string(),
                });
                break;
            }
        }
        if diverged.is_some() {
            break;
        }
        let y = subject.readout.apply(&previous);
        if !(y[0].is_finite() && y[1].is_finite())
            || y[0].abs() > config.max_output
            || y[1].abs() > config.max_output
        {
            diverged = Some(ClosedLoopDivergence {
                step: i,
                reason: format!(
                    "readout output ({}, {}) beyond {}",
                    y[0], y[1], config.max_output
                ),
            });
            break;
        }
        let u = clipped_command(y, clip);
        clipped_steps += usize::from(u != y);
        robot.observe(&mut observation);
        observer.closed_loop_step(i, &observation, y, u);
        if scratch.outputs.len() == keep {
            scratch.outputs.pop_front();
        }
        scratch.outputs.push_back(y);
        if i >= window_start {
            touch.add(&observation.touch);
            match window_first_com {
                None => window_first_com = Some(observation.com),
                Some(_) => {
                    path +=
                        (observation.com[0] - last_com[0]).hypot(observation.com[1] - last_com[1]);
                }
            }
            last_com = observation.com;
        }
        if spec.trace_every > 0 && i % spec.trace_every == 0 {
            trace.push(TracePoint {
                step: i,
                y,
                com: observation.com,
                touch: observation
                    .touch
                    .iter()
                    .enumerate()
                    .fold(0u16, |m, (n, &t)| m | (u16::from(t) << n)),
            });
        }
        if let Err(d) = robot.step(u) {
            diverged = Some(ClosedLoopDivergence {
                step: i,
                reason: d.to_string(),
            });
            break;
        }
        done = i + 1;
        previous = observation.measurement.0;
    }
    let distance = window_first_com.map_or(0.0, |f| (last_com[0] - f[0]).hypot(last_com[1] - f[1]));
    let window_len = done.saturating_sub(window_start).max(1);
    ClosedLoopResult {
        initial: spec.initial,
        stiffness: spec.stiffness,
        retrain: spec.retrain,
        steps: done,
        clipping: spec.clipping,
        clipped: clip.is_some(),
        clip_triggered: false,
        clipped_fraction: clipped_steps as f64 / done.max(1) as f64,
        diverged,
        initial_bottom_face: None,
        final_bottom_face: touch.bottom_face().map(|f| f.label()),
        distance,
        speed: distance / (window_len as f64 * config.robot.control_period()),
        path_length: path,
        classification: None,
        y1_maxima: Vec::new(),
        y1_minima: Vec::new(),
        tail: Vec::new(),
        trace,
        physics_steps: robot.physics_steps() - start_physics,
        drive_touch: Vec::new(),
    }
}
