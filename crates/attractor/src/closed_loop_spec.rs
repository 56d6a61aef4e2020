//! What a closed loop of a trained system is asked to do ([`ClosedLoopSpec`]: its initial
//! condition, length, stiffness after training, pushes, clipping, what to record) and how a
//! spec is checked ([`ClosedLoopError`] names the field). Running one is `closed_loop`.

use mfprc_reservoir::plan::{MAX_SEGMENTS, Overrides};
use mfprc_reservoir::{ClassifierConfig, Clipping, MAX_STEPS, TargetId};
use serde::{Deserialize, Serialize};

pub use crate::body::BodyBounds;

use crate::early_stop::EarlyStop;
use crate::lyapunov::Lyapunov;
use crate::study_sweep::SweepParam;

/// Most touch windows of one drive.
pub const MAX_TOUCH_WINDOWS: usize = 64;

/// Most trace points a closed loop may record.
pub const MAX_TRACE_POINTS: usize = 200_000;
/// Most pushes in one closed loop.
pub const MAX_PUSHES: usize = 1000;
/// Most local extrema of `y1` reported (each of maxima and minima).
pub const MAX_EXTREMA: usize = 2000;

/// Most values of one continuation chain.
pub const MAX_CHAIN_VALUES: usize = 1001;

/// Where a closed loop starts.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum InitialCondition {
    /// `s_A^I` or `s_B^I`, continuing the open loop it ended.
    Trained {
        /// Which open loop.
        target: TargetId,
    },
    /// A training plan's subject only: the end state of its training segment at `index` (in
    /// plan order), continuing it like the plan's checks do (time, body, last sample).
    Segment {
        /// Position of the segment in the plan.
        index: usize,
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

/// A parameter set on the live simulation at the initial condition, post-learning (the
/// readout kept, like [`Stiffness`]), and a continuation chain: the loop runs at `values[0]`,
/// then on from its end state with the parameter set to each further value in turn (a
/// continuation study's sweep up or down, `crate::study_continuation`). The loop of every
/// value has the spec's length, clipping and early identification; a loop that diverges ends
/// the chain.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Continuation {
    /// The parameter (gravity, ground friction, `k_pas` or `k_act`).
    pub param: SweepParam,
    /// Its values, in the order the chain visits them (1..=[`MAX_CHAIN_VALUES`]).
    pub values: Vec<f64>,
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
    /// Body and environment of a `rest` or `drive` start (gravity, ground friction,
    /// stiffnesses): the robot is built with them and its resting state found anew, as a
    /// training plan's segment at rest is; none by default (the subject's robot). A trained
    /// or segment start keeps its own body (`stiffness` changes it after training).
    #[serde(skip_serializing_if = "Overrides::is_empty")]
    pub overrides: Overrides,
    /// Pushes, applied in step order.
    pub pushes: Vec<Push>,
    /// Final window of the distance, path and bottom face, steps (1000, the paper's Fig. 8(c)).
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
    /// Stop as soon as the attractor is identified and compute the final windows from it
    /// (`crate::early_stop`); None (the default): run every step. Not applied while pushes are
    /// still to come or with a trace.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub early_stop: Option<EarlyStop>,
    /// A parameter set after the initial condition, and the values a chain continues to
    /// ([`Continuation`]); None (the default): the body as the initial condition left it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub continuation: Option<Continuation>,
    /// Measure the finite-time Lyapunov exponent from where the loop ends (on its attractor),
    /// or with `steps` 0 from the end of a drive, the drive going on (`crate::lyapunov`); None
    /// (the default): not measured.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lyapunov: Option<Lyapunov>,
    /// Classify by the strict rule (each output channel under the threshold) whatever the
    /// subject's classifier says; false (the default): the subject's classifier.
    #[serde(skip_serializing_if = "crate::study::is_false")]
    pub strict_classes: bool,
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
            overrides: Overrides::default(),
            pushes: Vec::new(),
            final_window: 1000,
            extrema_window: 2000,
            tail: 1000,
            trace_every: 0,
            touch_windows: Vec::new(),
            early_stop: None,
            continuation: None,
            lyapunov: None,
            strict_classes: false,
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

/// Checks a face label against a body of `faces` faces.
pub fn validate_face(field: &str, face: u8, faces: usize) -> Result<(), ClosedLoopError> {
    if face == 0 || usize::from(face) > faces {
        return Err(bad(
            field,
            format!("must be a face label in 1..={faces}, got {face}"),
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
    /// The classifier this loop is judged by: the subject's, strict when either asks.
    pub(crate) fn classifier(&self, subject: &ClassifierConfig) -> ClassifierConfig {
        ClassifierConfig {
            strict: subject.strict || self.strict_classes,
            ..*subject
        }
    }

    /// Checks every field; the error names it.
    pub fn validate(&self) -> Result<(), ClosedLoopError> {
        self.validate_for(BodyBounds::SIX_BAR)
    }

    /// [`ClosedLoopSpec::validate`] for a body of `body`'s size (a structure's subject).
    pub fn validate_for(&self, body: BodyBounds) -> Result<(), ClosedLoopError> {
        match self.initial {
            InitialCondition::Trained { .. } => {}
            InitialCondition::Segment { index } => {
                if index >= MAX_SEGMENTS {
                    return Err(bad(
                        "initial.index",
                        format!("must be below {MAX_SEGMENTS} (a plan's segments), got {index}"),
                    ));
                }
            }
            InitialCondition::Rest { face } => validate_face("initial.face", face, body.faces)?,
            InitialCondition::Drive { p, q, face, steps } => {
                for (name, v) in [("initial.p", p), ("initial.q", q)] {
                    if !v.is_finite() || v.abs() > 10.0 {
                        return Err(bad(name, format!("must be finite in [-10, 10], got {v}")));
                    }
                }
                validate_face("initial.face", face, body.faces)?;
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
        if !self.overrides.is_empty() {
            if !matches!(
                self.initial,
                InitialCondition::Rest { .. } | InitialCondition::Drive { .. }
            ) {
                return Err(bad(
                    "overrides",
                    "apply to a rest or drive start; a trained state keeps its body (use \
                     `stiffness` to change it after training)",
                ));
            }
            self.overrides
                .validate("overrides")
                .map_err(|e| bad(e.field, e.reason))?;
        }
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
            if usize::from(p.node) >= body.nodes {
                return Err(bad(
                    format!("pushes[{i}].node"),
                    format!("must be in 0..{}, got {}", body.nodes, p.node),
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
        if let Some(e) = &self.early_stop {
            e.validate().map_err(|(field, reason)| bad(field, reason))?;
        }
        if let Some(c) = &self.continuation {
            self.validate_continuation(c)?;
        }
        if let Some(l) = &self.lyapunov {
            l.validate()
                .map_err(|(field, reason)| bad(format!("lyapunov.{field}"), reason))?;
            if self.continuation.is_some() {
                return Err(bad(
                    "lyapunov",
                    "cannot be combined with `continuation`: a chain has no one end state",
                ));
            }
            if self.steps == 0 && !matches!(self.initial, InitialCondition::Drive { .. }) {
                return Err(bad(
                    "lyapunov",
                    "with no closed loop (steps 0) needs a drive to go on with",
                ));
            }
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

    fn validate_continuation(&self, c: &Continuation) -> Result<(), ClosedLoopError> {
        if c.values.is_empty() || c.values.len() > MAX_CHAIN_VALUES {
            return Err(bad(
                "continuation.values",
                format!(
                    "must hold 1..={MAX_CHAIN_VALUES} values, got {}",
                    c.values.len()
                ),
            ));
        }
        for (i, &v) in c.values.iter().enumerate() {
            let ok = match c.param {
                SweepParam::Friction => v.is_finite() && (0.0..=1e3).contains(&v),
                SweepParam::Gravity => v.is_finite() && v > 0.0 && v <= 1e3,
                SweepParam::KPas | SweepParam::KAct => v.is_finite() && v > 0.0 && v <= 1e6,
            };
            if !ok {
                let range = match c.param {
                    SweepParam::Friction => "[0, 1000]",
                    SweepParam::Gravity => "(0, 1000] m/s^2",
                    _ => "(0, 1e6] N/m",
                };
                return Err(bad(
                    format!("continuation.values[{i}]"),
                    format!("must be a {} in {range}, got {v}", c.param.as_str()),
                ));
            }
        }
        for (field, set) in [
            ("stiffness", self.stiffness.is_some()),
            ("retrain", self.retrain.is_some()),
            ("pushes", !self.pushes.is_empty()),
        ] {
            if set {
                return Err(bad(
                    field,
                    "cannot be combined with `continuation`, which sets the body after the \
                     initial condition",
                ));
            }
        }
        if self.steps == 0 {
            return Err(bad("steps", "must be at least 2 with `continuation`"));
        }
        Ok(())
    }
}
