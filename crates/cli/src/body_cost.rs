//! What a structure's physics step costs against the six-bar's, measured on this machine just
//! before a cost estimate is printed. The estimates' model (`mfprc_attractor::StudyCost`,
//! `evaluation_seconds`) is fitted to the six-bar; a structure's steps cost differently (a
//! quarter of the six-bar's rate for the 12-bar, docs/bodies.md), so its estimate is the
//! model's times this ratio. The clock is read here, in the binary, never in a core crate.

use std::time::Instant;

use mfprc_reservoir::EvalConfig;
use mfprc_reservoir::structure_evaluate::STRUCTURE_RESTING_FACE;
use mfprc_tensegrity::structure::form_finding::{FormFinding, find_form};
use mfprc_tensegrity::structure::{MemberDefaults, StructureRobot};
use mfprc_tensegrity::{Robot, RobotSpec};

/// Control steps timed on each body: long enough to be above the clock's noise (a few tens of
/// milliseconds on the 12-bar), short enough to be unnoticed before a run of minutes.
const TIMED_STEPS: u64 = 200;

/// A gentle drive that keeps the body moving (contacts come and go as they do in a run).
fn drive(t: u64) -> [f64; 2] {
    let s = t as f64 * 0.01;
    [
        0.8 + 0.2 * (12.0 * s).sin(),
        0.8 + 0.2 * (15.0 * s + 1.0).sin(),
    ]
}

/// How many times the six-bar's time one physics step of `config`'s structure takes here
/// (None: the config is the six-bar's, or its structure cannot be built; then the estimate
/// keeps the six-bar's rate).
pub fn structure_step_ratio(config: &EvalConfig) -> Option<f64> {
    let structure = config.structure.as_ref()?;
    let defaults = MemberDefaults::of(&config.robot);
    let form = find_form(structure, &defaults, &FormFinding::default()).ok()?;
    let mut body =
        StructureRobot::resting_on(&config.robot, structure, &form, STRUCTURE_RESTING_FACE).ok()?;
    let mut six_bar = Robot::resting(&RobotSpec::default()).ok()?;
    let (before, started) = (six_bar.physics_steps(), Instant::now());
    for t in 0..TIMED_STEPS {
        six_bar.step(drive(t)).ok()?;
    }
    let steps = (six_bar.physics_steps() - before).max(1) as f64;
    let six_bar_s = started.elapsed().as_secs_f64() / steps;
    let (before, started) = (body.physics_steps(), Instant::now());
    for t in 0..TIMED_STEPS {
        body.step(&drive(t)).ok()?;
    }
    let steps = (body.physics_steps() - before).max(1) as f64;
    let body_s = started.elapsed().as_secs_f64() / steps;
    (six_bar_s > 0.0 && body_s.is_finite()).then(|| body_s / six_bar_s)
}

/// The note an estimate scaled by `ratio` carries.
pub fn ratio_note(ratio: Option<f64>) -> String {
    match ratio {
        Some(r) => format!(
            "; the body's physics steps cost {r:.2} times the six-bar's here (timed over {TIMED_STEPS} control steps of each), and the estimate is scaled by that"
        ),
        None => "; the rates are the six-bar's, and this body's steps cost differently".into(),
    }
}
