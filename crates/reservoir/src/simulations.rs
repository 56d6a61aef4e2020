//! The simulations of an evaluation on any body (`mfprc_tensegrity::Body`): the one
//! open-loop step loop ([`drive`]) and the one closed-loop step loop ([`feed_back`]) that the
//! paper's procedure and every training plan run, and targets A and B side by side on two
//! threads.
//!
//! A and B never share state: each restores its own body from a snapshot and records into
//! its own [`Record`], and a simulation is deterministic, so running them on two threads gives
//! the same bits as running them one after the other. The observer must see the same calls in
//! the same order either way: B's per-step calls are buffered in a [`StepLog`] on B's thread
//! and replayed after A's, where the serial order has them.

use crate::body_detector::BodyDetector;
use crate::early_stop::EarlyStopRecord;
use crate::eval_config::{EvalConfig, clipped_command, output_diverged};
use crate::evaluation::{EvalFailure, EvalObserver, OpenLoopSummary, Stage};
use crate::plan::offset_command;
use crate::ridge::Readout;
use crate::scoring::open_loop_summary;
use crate::target::{Target, TargetId};
use mfprc_tensegrity::{Body, BodyFaces, BodyModel, BodyObservation, Divergence, RobotSnapshot};
use std::ops::Range;

/// What a driven stretch (an open loop, a plan's training segment) records at each step:
/// r(t), the centre of mass and the touch flags, for a body of `dim` reservoir channels and
/// `nodes` nodes.
#[derive(Debug, Default)]
pub(crate) struct Driven {
    /// r(t), one sample of `dim` channels after the other.
    pub(crate) r: Vec<f64>,
    pub(crate) com: Vec<[f64; 3]>,
    /// Touch flags, one node after the other, one step after the other.
    pub(crate) touch: Vec<bool>,
}

impl Driven {
    pub(crate) fn clear(&mut self) {
        self.r.clear();
        self.com.clear();
        self.touch.clear();
    }

    /// The last sample (`dim` channels): a continuing closed loop's first command is `W`
    /// times it.
    pub(crate) fn last_sample(&self, dim: usize) -> &[f64] {
        &self.r[self.r.len() - dim..]
    }
}

/// What a fed-back stretch (a closed loop, a plan's check) records at each step: the
/// readout's output y(t), the centre of mass and the touch flags.
#[derive(Debug, Default)]
pub(crate) struct FedBack {
    pub(crate) y: Vec<[f64; 2]>,
    pub(crate) com: Vec<[f64; 3]>,
    /// Touch flags, one node after the other, one step after the other.
    pub(crate) touch: Vec<bool>,
}

impl FedBack {
    pub(crate) fn clear(&mut self) {
        self.y.clear();
        self.com.clear();
        self.touch.clear();
    }
}

/// What one target's simulations recorded; reused across evaluations.
#[derive(Debug, Default)]
pub(crate) struct Record {
    pub(crate) open: Driven,
    pub(crate) closed: FedBack,
}

/// How an open loop ended: the body, or the failure that ended it.
pub(crate) struct OpenLoopRun {
    pub(crate) body: Result<Body, EvalFailure>,
    pub(crate) summary: Option<OpenLoopSummary>,
    pub(crate) physics_steps: u64,
}

/// How a closed loop ended.
pub(crate) struct ClosedLoopRun {
    pub(crate) body: Body,
    pub(crate) end: FeedBackEnd,
}

/// The largest |axial spin| of any bar so far, given the last step's spins.
pub(crate) fn max_spin(current: f64, axial_spin: &[f64]) -> f64 {
    axial_spin.iter().fold(current, |m, s| m.max(s.abs()))
}

/// How a driven stretch ended.
pub(crate) struct DriveEnd {
    /// The largest |axial spin| of any bar over the stretch.
    pub(crate) max_axial_spin: f64,
    /// The divergence that stopped it early.
    pub(crate) diverged: Option<Divergence>,
}

/// The one open-loop step loop: drives `body` with `command(t)` for the global control
/// steps `steps`, recording each state before its command acts (appended to `record`) and
/// showing it to `on_step` with the command.
pub(crate) fn drive(
    body: &mut Body,
    steps: Range<u64>,
    command: impl Fn(u64) -> [f64; 2],
    record: &mut Driven,
    mut on_step: impl FnMut(u64, &BodyObservation, [f64; 2]),
) -> DriveEnd {
    let mut observation = body.new_observation();
    let mut end = DriveEnd {
        max_axial_spin: 0.0,
        diverged: None,
    };
    for t in steps {
        let u = command(t);
        body.observe(&mut observation);
        record.r.extend_from_slice(&observation.measurement);
        record.com.push(observation.com);
        record.touch.extend_from_slice(&observation.touch);
        end.max_axial_spin = max_spin(end.max_axial_spin, &observation.axial_spin);
        on_step(t, &observation, u);
        if let Err(d) = body.step(&u) {
            end.diverged = Some(d);
            break;
        }
    }
    end
}

/// How a fed-back stretch ended.
pub(crate) struct FeedBackEnd {
    /// The step and reason it stopped early: an output past the bound, or the physics.
    pub(crate) diverged: Option<(u64, String)>,
    /// Steps whose output the clip changed.
    pub(crate) clipped_steps: usize,
    /// The largest |axial spin| of any bar over the simulated steps.
    pub(crate) max_axial_spin: f64,
    /// Where early identification stopped the simulation (the config's `early_stop`): the
    /// record's later steps are the identified attractor's.
    pub(crate) early_stop: Option<EarlyStopRecord>,
}

impl FeedBackEnd {
    /// The fraction of the simulated commands that clipping changed, of a record of
    /// `recorded` steps (early identification continued its steps after the stop).
    pub(crate) fn clipped_fraction(&self, recorded: usize) -> f64 {
        let simulated = self.early_stop.map_or(recorded, |e| e.simulated_steps);
        self.clipped_steps as f64 / simulated.max(1) as f64
    }
}

/// The one closed-loop step loop: for the global control steps `steps`, `y(t) = W r(t - 1)`
/// (the first from `previous`), `u(t) = y(t)` clipped to `clip` and then offset by
/// `offset`; each state before its command acts is recorded (appended to `record`) and shown
/// to `on_step` with `y` and `u`. Stops at the first output past the config's bound (one
/// check, [`output_diverged`]) or physics divergence. With the config's `early_stop`, a loop
/// whose state has settled or recurs stops simulating where it is identified (the fixed-point
/// and periodic rules of [`crate::early_stop`]) and its record is continued to the end from
/// the identified attractor, so the scores read the same number of steps; the observer sees
/// the simulated steps only.
#[allow(clippy::too_many_arguments)]
pub(crate) fn feed_back(
    body: &mut Body,
    readout: &Readout,
    mut previous: Vec<f64>,
    steps: Range<u64>,
    clip: Option<[f64; 2]>,
    offset: Option<[f64; 2]>,
    config: &EvalConfig,
    record: &mut FedBack,
    mut on_step: impl FnMut(u64, &BodyObservation, [f64; 2], [f64; 2]),
) -> FeedBackEnd {
    let mut observation = body.new_observation();
    let mut end = FeedBackEnd {
        diverged: None,
        clipped_steps: 0,
        max_axial_spin: 0.0,
        early_stop: None,
    };
    let total = (steps.end - steps.start) as usize;
    let first = steps.start;
    let mut detector = config
        .early_stop
        .map(|params| BodyDetector::new(params, &observation));
    for t in steps {
        let y = readout.apply(&previous);
        if let Some(why) = output_diverged(y, config) {
            end.diverged = Some((t, why));
            break;
        }
        let clipped = clipped_command(y, clip);
        end.clipped_steps += usize::from(clipped != y);
        let u = offset_command(clipped, offset);
        body.observe(&mut observation);
        record.y.push(y);
        record.com.push(observation.com);
        record.touch.extend_from_slice(&observation.touch);
        end.max_axial_spin = max_spin(end.max_axial_spin, &observation.axial_spin);
        on_step(t, &observation, y, u);
        if let Some(d) = &mut detector {
            d.record(&observation, y);
        }
        if let Err(d) = body.step(&u) {
            end.diverged = Some((t, d.to_string()));
            break;
        }
        previous.copy_from_slice(&observation.measurement);
        let done = (t + 1 - first) as usize;
        let found = match &detector {
            Some(d) if done < total && d.due(done, total, 0) => d.identify(),
            _ => None,
        };
        if let Some(found) = found {
            let nodes = observation.nodes.len();
            for s in done..total {
                let c = found.at(s);
                record.y.push(c.y);
                record.com.push(c.com);
                record.touch.extend_from_slice(&c.touch[..nodes]);
            }
            end.early_stop = Some(found.record());
            break;
        }
    }
    end
}

/// What every simulation of one evaluation shares: the body they run and how its faces
/// are labelled.
pub(crate) struct Bodies<'a> {
    pub(crate) model: &'a BodyModel,
    pub(crate) faces: &'a BodyFaces,
    pub(crate) nodes: usize,
}

/// One open loop from the resting state, recorded into `record`.
pub(crate) fn open_loop(
    id: TargetId,
    bodies: &Bodies<'_>,
    resting: &RobotSnapshot,
    target: &Target,
    config: &EvalConfig,
    record: &mut Record,
    observer: &mut dyn EvalObserver,
) -> OpenLoopRun {
    let window = config.fitness.locomotion_window;
    record.open.clear();
    let mut body = match bodies.model.restore(resting) {
        Ok(r) => r,
        Err(e) => {
            return OpenLoopRun {
                body: Err(EvalFailure::Resting {
                    message: e.to_string(),
                }),
                summary: None,
                physics_steps: 0,
            };
        }
    };
    let end = drive(
        &mut body,
        0..config.open_loop_steps as u64,
        |t| target.at_step(t as i64),
        &mut record.open,
        |t, observation, u| observer.open_loop_step(id, t, observation, u),
    );
    let face = bodies
        .faces
        .bottom_face_over(&record.open.touch, bodies.nodes, window);
    let summary = open_loop_summary(&record.open.com, face, end.max_axial_spin, config);
    let physics_steps = body.physics_steps();
    OpenLoopRun {
        body: match end.diverged {
            None => Ok(body),
            Some(divergence) => Err(EvalFailure::OpenLoopDiverged {
                target: id,
                divergence,
            }),
        },
        summary: Some(summary),
        physics_steps,
    }
}

/// One closed loop continuing `body` from the end of its open loop, recorded into `record`
/// (whose open-loop samples it starts from).
pub(crate) fn closed_loop(
    id: TargetId,
    mut body: Body,
    readout: &Readout,
    clip: Option<[f64; 2]>,
    config: &EvalConfig,
    record: &mut Record,
    observer: &mut dyn EvalObserver,
) -> ClosedLoopRun {
    record.closed.clear();
    let start = config.open_loop_steps as u64;
    let previous = record.open.last_sample(readout.dim()).to_vec();
    let end = feed_back(
        &mut body,
        readout,
        previous,
        start..start + config.closed_loop_steps as u64,
        clip,
        None,
        config,
        &mut record.closed,
        |t, observation, y, u| observer.closed_loop_step(id, t, observation, y, u),
    );
    ClosedLoopRun { body, end }
}

/// One buffered per-step call.
enum StepCall {
    Open {
        target: TargetId,
        step: u64,
        observation: BodyObservation,
        u: [f64; 2],
    },
    Closed {
        target: TargetId,
        step: u64,
        observation: BodyObservation,
        y: [f64; 2],
        u: [f64; 2],
    },
}

/// The per-step observer calls of a simulation run on another thread, kept for replay
/// (nothing is kept when the real observer does not want them).
pub(crate) struct StepLog {
    keep: bool,
    calls: Vec<StepCall>,
}

impl EvalObserver for StepLog {
    fn open_loop_step(
        &mut self,
        target: TargetId,
        step: u64,
        observation: &BodyObservation,
        u: [f64; 2],
    ) {
        if self.keep {
            self.calls.push(StepCall::Open {
                target,
                step,
                observation: observation.clone(),
                u,
            });
        }
    }

    fn closed_loop_step(
        &mut self,
        target: TargetId,
        step: u64,
        observation: &BodyObservation,
        y: [f64; 2],
        u: [f64; 2],
    ) {
        if self.keep {
            self.calls.push(StepCall::Closed {
                target,
                step,
                observation: observation.clone(),
                y,
                u,
            });
        }
    }
}

impl StepLog {
    fn replay(self, observer: &mut dyn EvalObserver) {
        for call in self.calls {
            match call {
                StepCall::Open {
                    target,
                    step,
                    observation,
                    u,
                } => observer.open_loop_step(target, step, &observation, u),
                StepCall::Closed {
                    target,
                    step,
                    observation,
                    y,
                    u,
                } => observer.closed_loop_step(target, step, &observation, y, u),
            }
        }
    }
}

/// A simulation of one target: its input (nothing, or the robot to continue), its record and
/// the observer of its steps.
pub(crate) type Simulation<'a, I, R> =
    &'a (dyn Fn(TargetId, I, &mut Record, &mut dyn EvalObserver) -> R + Sync);

/// B's simulation after [`run_both`]: done on its own thread (its calls wait in the log), or
/// still to run.
pub(crate) enum PendingB<I, R> {
    Ran { result: R, log: StepLog },
    Later(I),
}

/// Runs `simulation` for A, and for B too on a second thread when `parallel`; each announced
/// by `stage`. Returns A's result and B's pending one: [`PendingB::finish`] announces and
/// delivers it where the serial order has it, and dropping it unfinished (A failed, so B is
/// never wanted) leaves the observer as if B never ran.
pub(crate) fn run_both<I: Send, R: Send>(
    parallel: bool,
    [input_a, input_b]: [I; 2],
    records: &mut [Record; 2],
    observer: &mut dyn EvalObserver,
    stage: fn(TargetId) -> Stage,
    simulation: Simulation<'_, I, R>,
) -> (R, PendingB<I, R>) {
    let [record_a, record_b] = records;
    if !parallel {
        observer.stage(stage(TargetId::A));
        let a = simulation(TargetId::A, input_a, record_a, observer);
        return (a, PendingB::Later(input_b));
    }
    let keep = observer.wants_steps();
    std::thread::scope(|scope| {
        let b = scope.spawn(move || {
            let mut log = StepLog {
                keep,
                calls: Vec::new(),
            };
            let result = simulation(TargetId::B, input_b, record_b, &mut log);
            (result, log)
        });
        observer.stage(stage(TargetId::A));
        let a = simulation(TargetId::A, input_a, record_a, observer);
        let (result, log) = b
            .join()
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
        (a, PendingB::Ran { result, log })
    })
}

impl<I, R> PendingB<I, R> {
    /// Announces B's stage and delivers its result: replays its buffered calls, or runs it
    /// now on this thread.
    pub(crate) fn finish(
        self,
        record_b: &mut Record,
        observer: &mut dyn EvalObserver,
        stage: fn(TargetId) -> Stage,
        simulation: Simulation<'_, I, R>,
    ) -> R {
        observer.stage(stage(TargetId::B));
        match self {
            PendingB::Ran { result, log } => {
                log.replay(observer);
                result
            }
            PendingB::Later(input) => simulation(TargetId::B, input, record_b, observer),
        }
    }
}
