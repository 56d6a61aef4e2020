//! What a structure's physics step costs against the six-bar's, measured on this machine just
//! before a cost estimate is printed. The estimates' model (`mfprc_attractor::StudyCost`,
//! `evaluation_seconds`) is fitted to the six-bar; a structure's steps cost differently (a
//! quarter of the six-bar's rate for the 12-bar, docs/bodies.md), so its estimate is the
//! model's times this ratio. The clock is read here, in the binary, never in a core crate.
//! A body is timed once per process: a study's levels (basin zooms, shock bisections) reuse
//! its first ratio, so their estimates agree and the timing is not paid again.

use std::sync::Mutex;
use std::time::Instant;

use mfprc_reservoir::EvalConfig;
use mfprc_tensegrity::structure::StructureSpec;
use mfprc_tensegrity::{BodyModel, RobotSpec};

/// Control steps timed on each body: long enough to be above the clock's noise (2 000
/// physics steps, about 70 ms on the 12-bar at its measured rate), short enough to be
/// unnoticed before a run of minutes.
const TIMED_STEPS: u64 = 200;

/// A gentle drive that keeps the body moving (contacts come and go as they do in a run).
fn drive(t: u64) -> [f64; 2] {
    let s = t as f64 * 0.01;
    [
        0.8 + 0.2 * (12.0 * s).sin(),
        0.8 + 0.2 * (15.0 * s + 1.0).sin(),
    ]
}

/// The bodies timed so far in this process: each one's robot and structure sections, and its
/// ratio.
static TIMED: Mutex<Vec<(RobotSpec, StructureSpec, Option<f64>)>> = Mutex::new(Vec::new());

/// How a cost estimate is scaled for a config's body.
#[derive(Clone, Debug, PartialEq)]
pub struct StepCost {
    /// The model's estimate times this: 1 for the six-bar (the model's own rates) and for a
    /// structure that could not be timed.
    pub factor: f64,
    /// What the printed estimate adds about it (empty for the six-bar).
    pub note: String,
}

impl Default for StepCost {
    fn default() -> Self {
        StepCost {
            factor: 1.0,
            note: String::new(),
        }
    }
}

/// How the estimate of a run or study on `config`'s body is scaled (module docs): a
/// structure's step is timed against the six-bar's the first time its body is asked for.
pub fn step_cost(config: &EvalConfig) -> StepCost {
    match structure_step_ratio(config) {
        None => StepCost::default(),
        Some(ratio) => StepCost {
            factor: ratio.unwrap_or(1.0),
            note: ratio_note(ratio),
        },
    }
}

/// How many times the six-bar's time one physics step of `config`'s structure takes here:
/// None for the six-bar, whose rate the model is; `Some(None)` when its structure cannot be
/// built or stepped (the estimate then keeps the six-bar's rate and says so).
fn structure_step_ratio(config: &EvalConfig) -> Option<Option<f64>> {
    let structure = config.structure.as_ref()?;
    let mut timed = TIMED.lock().unwrap_or_else(|e| e.into_inner());
    let same = |(robot, s, _): &&(RobotSpec, StructureSpec, Option<f64>)| {
        *robot == config.robot && s == structure
    };
    if let Some((_, _, ratio)) = timed.iter().find(same) {
        return Some(*ratio);
    }
    let ratio = time_ratio(config);
    timed.push((config.robot.clone(), structure.clone(), ratio));
    Some(ratio)
}

/// One timing of the config's body against the six-bar: each settled at rest (7 000 physics
/// steps with the default resting spec), then `TIMED_STEPS` control steps timed.
fn time_ratio(config: &EvalConfig) -> Option<f64> {
    let mut body = config.body_model().ok()?.resting().ok()?;
    let six_bar_spec = RobotSpec::default();
    let mut six_bar = BodyModel::six_bar(&six_bar_spec).resting().ok()?;
    let six_bar_s = seconds_per_physics_step(&six_bar_spec, |t| six_bar.step(&drive(t)).is_ok())?;
    let body_s = seconds_per_physics_step(&config.robot, |t| body.step(&drive(t)).is_ok())?;
    (six_bar_s > 0.0 && body_s.is_finite()).then(|| body_s / six_bar_s)
}

/// Wall seconds per physics step of `TIMED_STEPS` control steps made by `step` (None when
/// one fails).
fn seconds_per_physics_step(spec: &RobotSpec, mut step: impl FnMut(u64) -> bool) -> Option<f64> {
    let started = Instant::now();
    for t in 0..TIMED_STEPS {
        if !step(t) {
            return None;
        }
    }
    let physics_steps = TIMED_STEPS * u64::from(spec.simulation.steps_per_control);
    Some(started.elapsed().as_secs_f64() / physics_steps.max(1) as f64)
}

/// The note an estimate scaled by `ratio` carries.
fn ratio_note(ratio: Option<f64>) -> String {
    match ratio {
        Some(r) => format!(
            "; the body's physics steps cost {r:.2} times the six-bar's here (timed over {TIMED_STEPS} control steps of each), and the estimate is scaled by that"
        ),
        None => "; the rates are the six-bar's, and this body's steps cost differently".into(),
    }
}
