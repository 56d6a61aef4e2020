//! The start of a closed loop: its initial condition made into a robot state, including the
//! open-loop drive by `u_{p,q}` (paper Eqs. basin_input and basin_param) with the touch
//! sensors' rates and bottom face over chosen windows of the drive (Fig. 12).

use mfprc_reservoir::plan::offset_command;
use mfprc_reservoir::{Sinusoid, Target};

use mfprc_tensegrity::{Body, FaceTally};

use crate::closed_loop_result::TouchWindow;
use crate::closed_loop_spec::{ClosedLoopError, ClosedLoopSpec, InitialCondition, bad};
use crate::observer::ClosedLoopObserver;
use crate::subject::Subject;
use crate::subject_plan::SubjectPlan;

/// `u_{p,q}`: the paper's interpolation between the two targets.
pub fn drive_signal(subject: &Subject, p: f64, q: f64) -> Target {
    let [a, b] = Target::pair(&subject.phenotype);
    let mix = |x: &Sinusoid, y: &Sinusoid, w: f64| Sinusoid {
        amplitude: (1.0 - w) * x.amplitude + w * y.amplitude,
        angular_frequency: (1.0 - w) * x.angular_frequency + w * y.angular_frequency,
        phase: (1.0 - w) * x.phase + w * y.phase,
        offset: (1.0 - w) * x.offset + w * y.offset,
    };
    Target {
        channels: [
            mix(&a.channels[0], &b.channels[0], p),
            mix(&a.channels[1], &b.channels[1], q),
        ],
    }
}

/// The label offset on the motor commands of a loop from `spec.initial`
/// (`Overrides::command_offset`): a trained or segment start carries its training segment's,
/// a rest or drive start the spec's `overrides`.
pub(crate) fn command_offset(subject: &Subject, spec: &ClosedLoopSpec) -> Option<[f64; 2]> {
    let plan = subject.config.plan.as_ref();
    match spec.initial {
        InitialCondition::Trained { target } => plan.and_then(|plan| {
            plan.segment_command_offset(SubjectPlan::trained_segments(plan)[target.index()])
        }),
        InitialCondition::Segment { index } => plan
            .filter(|plan| index < plan.train.len())
            .and_then(|plan| plan.segment_command_offset(index)),
        InitialCondition::Rest { .. } | InitialCondition::Drive { .. } => {
            spec.overrides.command_offset
        }
    }
}

/// The prepared initial condition.
pub(crate) struct Start {
    pub robot: Body,
    /// The last reservoir sample (the first output's input).
    pub previous: Vec<f64>,
    pub first_step: u64,
    pub bottom_face: Option<u8>,
    pub physics_steps: u64,
    /// The drive's touch windows (empty unless asked for).
    pub drive_touch: Vec<TouchWindow>,
}

/// Why no closed loop could start: a bad spec, or a drive that diverged (a result).
pub(crate) enum NoStart {
    Invalid(ClosedLoopError),
    DriveDiverged {
        step: usize,
        reason: String,
        physics_steps: u64,
    },
}

impl From<ClosedLoopError> for NoStart {
    fn from(e: ClosedLoopError) -> NoStart {
        NoStart::Invalid(e)
    }
}

/// Makes the spec's initial condition.
pub(crate) fn prepare(
    subject: &Subject,
    spec: &ClosedLoopSpec,
    observer: &mut dyn ClosedLoopObserver,
) -> Result<Start, NoStart> {
    let config = &subject.config;
    let robot_spec = &spec.overrides.apply(&config.robot);
    let model = subject
        .body_model()
        .map_err(|e| bad("subject.initial_states", e.to_string()))?;
    // A rest or drive start is built with the spec's overrides (a structure's form found
    // again for them when they change it).
    let resting_on = |face: u8| -> Result<Body, ClosedLoopError> {
        let model = model
            .with_spec(robot_spec)
            .map_err(|e| bad("overrides", e.to_string()))?;
        model
            .check_face(face)
            .map_err(|e| bad("initial.face", e.to_string()))?;
        model
            .resting_on(face)
            .map_err(|e| bad("initial.face", format!("no resting state: {e}")))
    };
    let start = match spec.initial {
        InitialCondition::Trained { target } => {
            let k = target.index();
            let robot = model
                .restore(&subject.initial_states[k])
                .map_err(|e| bad("subject.initial_states", e.to_string()))?;
            Start {
                robot,
                previous: subject.last_samples[k].clone(),
                first_step: subject.config.open_loop_steps as u64,
                bottom_face: subject.initial_bottom_faces[k],
                physics_steps: 0,
                drive_touch: Vec::new(),
            }
        }
        InitialCondition::Segment { index } => {
            let part = subject
                .plan
                .as_ref()
                .ok_or_else(|| bad("initial", "a segment start needs a training plan's subject"))?;
            let end = part.segments.get(index).ok_or_else(|| {
                bad(
                    "initial.index",
                    format!(
                        "is {index}, the subject's plan has {} segments",
                        part.segments.len()
                    ),
                )
            })?;
            let robot = model
                .restore(&end.state)
                .map_err(|e| bad("subject.segments", e.to_string()))?;
            Start {
                robot,
                previous: end.last_sample.to_vec(),
                first_step: end.step,
                bottom_face: end.bottom_face,
                physics_steps: 0,
                drive_touch: Vec::new(),
            }
        }
        InitialCondition::Rest { face } => {
            let mut robot = resting_on(face)?;
            let mut observation = robot.new_observation();
            robot.observe(&mut observation);
            let mut touch = FaceTally::of(&robot);
            touch.add(&observation.touch);
            Start {
                robot,
                previous: observation.measurement.clone(),
                first_step: 0,
                bottom_face: touch.bottom_face(),
                physics_steps: 0,
                drive_touch: Vec::new(),
            }
        }
        InitialCondition::Drive { p, q, face, steps } => {
            let mut robot = resting_on(face)?;
            let drive = drive_signal(subject, p, q);
            let offset = command_offset(subject, spec);
            let mut touch = FaceTally::of(&robot);
            let mut windows = vec![touch.clone(); spec.touch_windows.len()];
            let mut observation = robot.new_observation();
            let mut previous = vec![0.0; observation.dim()];
            for t in 0..steps {
                robot.observe(&mut observation);
                if t + spec.final_window >= steps {
                    touch.add(&observation.touch);
                }
                for (counter, w) in windows.iter_mut().zip(&spec.touch_windows) {
                    if (w[0]..w[1]).contains(&t) {
                        counter.add(&observation.touch);
                    }
                }
                previous.copy_from_slice(&observation.measurement);
                let u = offset_command(drive.at_step(t as i64), offset);
                observer.drive_step(t, &observation, u);
                if let Err(d) = robot.step(&u) {
                    return Err(NoStart::DriveDiverged {
                        step: t,
                        reason: d.to_string(),
                        physics_steps: robot.physics_steps(),
                    });
                }
            }
            let physics_steps = robot.physics_steps();
            Start {
                robot,
                previous,
                first_step: steps as u64,
                bottom_face: touch.bottom_face(),
                physics_steps,
                drive_touch: windows
                    .iter()
                    .zip(&spec.touch_windows)
                    .map(|(c, w)| TouchWindow {
                        start: w[0],
                        end: w[1],
                        rates: c.rates(),
                        bottom_face: c.bottom_face(),
                    })
                    .collect(),
            }
        }
    };
    Ok(start)
}
