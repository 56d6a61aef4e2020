//! One closed loop of a trained system from a chosen initial condition: `y(t) = W r(t - 1)`,
//! `u(t) = clip(y(t))` (plus a plan's label offset, `drive::command_offset`), exactly as in
//! `evaluate`'s closed loop, for `steps` control steps,
//! with the stiffness optionally changed after training and scripted pushes on the way.
//!
//! Memory does not grow with `steps`: the outputs are kept in a ring of the longest window
//! the analysis needs (the classifier's 10 000 steps by default), the final-window distance,
//! path and bottom face are accumulated on the fly, and the optional trace is decimated and
//! capped ([`MAX_TRACE_POINTS`]).
//!
//! With a `continuation` the parameter is set on the live simulation once the initial
//! condition is made (before the snapshot a clipped rerun starts from), and each further value
//! of the chain starts a loop from the end state of the one before: its robot (where early
//! identification stopped it), its last reservoir sample and its step count. The chain's loops
//! are the result's `continued`.
//!
//! Time: a closed loop from `s_X^I` continues the global step count at `T`; from rest at 0;
//! after a drive of `n` steps at `n`. (The classifier's time shifts of up to 500 steps cover
//! a full period of any target in the phenotype bounds, so the origin does not change a
//! class.)

use std::collections::VecDeque;

use mfprc_reservoir::{
    ClassAmong, Clipping, Evaluator, MetricScratch, Target, classify, classify_among,
};

use mfprc_tensegrity::{Body, FaceTally};

use crate::body_detector::{BodyDetector, BodyIdentified};
use crate::closed_loop_result::{
    ClosedLoopDivergence, ClosedLoopResult, ParameterValue, PlanClass, TracePoint,
};
use crate::closed_loop_spec::{
    ClosedLoopError, ClosedLoopSpec, InitialCondition, MAX_EXTREMA, Stiffness, bad,
};
use crate::drive::{NoStart, Start, command_offset, drive_signal, prepare};
use crate::early_stop::{EarlyStopRecord, IdentifiedKind};
use crate::feedback::{Feedback, feedback};
use crate::final_window::{FinalWindow, Summary};
use crate::lyapunov::{Lyapunov, LyapunovOf, LyapunovRecord, Rule, measure};
use crate::observer::ClosedLoopObserver;
use crate::stationary::WindowStatistics;
use crate::stationary_judge::StationaryJudge;
use crate::study_sweep::SweepParam;
use crate::subject::Subject;

impl ClosedLoopResult {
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
}

/// Reusable buffers of [`run_closed_loop`], and whether a pre-learning job's retraining may
/// run its two open loops side by side ([`ClosedLoopScratch::set_parallel_training`]).
#[derive(Debug, Default)]
pub struct ClosedLoopScratch {
    metrics: MetricScratch,
    outputs: VecDeque<[f64; 2]>,
    parallel_training: bool,
    /// A shadowed loop's statistics at every check (`ShadowRun::checks`).
    checks: Vec<WindowStatistics>,
    /// A shadowed loop's result by the first rules alone, before and after `finish`.
    first_rule_raw: Option<EarlyOutcome>,
    first_rule: Option<ClosedLoopResult>,
}

impl ClosedLoopScratch {
    /// Lets a retraining job (`spec.retrain`) run its open loops A and B on two threads
    /// (`Evaluator::set_parallel_targets`; the same bits). For one-off jobs on a machine with
    /// a free core; a worker running one job per core leaves it off (the default).
    pub fn set_parallel_training(&mut self, parallel: bool) {
        self.parallel_training = parallel;
    }
}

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
    run(subject, spec, scratch, observer, false).map(|(result, _)| result)
}

/// What a shadowed loop gives ([`run_closed_loop_shadowed`]).
#[derive(Clone, Debug)]
pub struct ShadowRun {
    /// The loop run its full length.
    pub full: ClosedLoopResult,
    /// What early identification gives from the same steps (the full result when it
    /// identified nothing).
    pub early: ClosedLoopResult,
    /// What the fixed-point and periodic rules alone give (the full result when they
    /// identified nothing): `early` without the statistical rule.
    pub first_rules: ClosedLoopResult,
    /// The statistics of the final windows at every check of the statistical rule
    /// (`crate::stationary`) to the end, whether or not a rule stopped before: from them the
    /// rule's stop under any other parameters follows.
    pub checks: Vec<WindowStatistics>,
}

/// The validation of early identification: the loop run its full length, and the result
/// early identification gives from the same steps, with `spec.early_stop`'s parameters (the
/// defaults if None). Costs one full-length loop: the early result is what `--early-stop`
/// computes, since it is a function of the steps before it.
pub fn run_closed_loop_shadowed(
    subject: &Subject,
    spec: &ClosedLoopSpec,
    scratch: &mut ClosedLoopScratch,
) -> Result<ShadowRun, ClosedLoopError> {
    let spec = ClosedLoopSpec {
        early_stop: Some(spec.early_stop.unwrap_or_default()),
        ..spec.clone()
    };
    scratch.checks.clear();
    scratch.first_rule = None;
    let (full, early) = run(subject, &spec, scratch, &mut (), true)?;
    let early = early.unwrap_or_else(|| full.clone());
    let mut first_rules = scratch.first_rule.take().unwrap_or_else(|| full.clone());
    // A retrained or continued loop's echoes, as `run` sets them on `early`.
    first_rules.retrain = early.retrain;
    first_rules.parameter = early.parameter;
    Ok(ShadowRun {
        full,
        early,
        first_rules,
        checks: std::mem::take(&mut scratch.checks),
    })
}

/// A pre-learning job's training: `subject`'s phenotype trained anew with the robot's
/// stiffness set to `k` (the paper's Fig. 9), or why it failed. `parallel` runs its two open
/// loops on two threads (the same bits).
pub fn retrain(subject: &Subject, k: Stiffness, parallel: bool) -> Result<Subject, String> {
    let mut config = subject.config.clone();
    config.robot.passive.stiffness = k.passive;
    config.robot.actuators.stiffness = k.actuator;
    let failed = |e| {
        format!(
            "retraining with k_pas {} and k_act {} failed: {e}",
            k.passive, k.actuator
        )
    };
    if let Some(part) = &subject.plan {
        // A plan's segments run one after another (later ones may continue earlier ones).
        return Subject::train_plan(
            subject.source.clone(),
            &part.genes,
            &config,
            &mut Evaluator::new(),
        )
        .map_err(failed);
    }
    Subject::train(
        subject.source.clone(),
        &subject.phenotype,
        &config,
        &mut mfprc_reservoir::Evaluator::new().with_parallel_targets(parallel),
        &mut (),
    )
    .map_err(failed)
}

/// A pre-learning job (`spec.retrain` set) whose training is done: `retrained` is
/// [`retrain`]'s outcome for `spec.retrain`, perhaps shared with the job of the other
/// initial condition at the same stiffness. The same result as [`run_closed_loop`].
pub fn run_closed_loop_retrained(
    retrained: &Result<Subject, String>,
    spec: &ClosedLoopSpec,
    scratch: &mut ClosedLoopScratch,
) -> Result<ClosedLoopResult, ClosedLoopError> {
    match retrained {
        Ok(subject) => spec.validate_for(subject.bounds())?,
        Err(_) => spec.validate()?,
    }
    if spec.retrain.is_none() {
        return Err(bad("retrain", "must be set for a retrained closed loop"));
    }
    after_retraining(retrained, spec, scratch, &mut (), false).map(|(result, _)| result)
}

/// The closed loop after its retraining, with `retrain` echoed in the result.
fn after_retraining(
    retrained: &Result<Subject, String>,
    spec: &ClosedLoopSpec,
    scratch: &mut ClosedLoopScratch,
    observer: &mut dyn ClosedLoopObserver,
    shadow: bool,
) -> Result<(ClosedLoopResult, Option<ClosedLoopResult>), ClosedLoopError> {
    let k = spec.retrain;
    let inner = ClosedLoopSpec {
        retrain: None,
        ..spec.clone()
    };
    let (mut result, mut early) = match retrained {
        Ok(retrained) => run(retrained, &inner, scratch, observer, shadow)?,
        Err(reason) => (
            ClosedLoopResult {
                diverged: Some(ClosedLoopDivergence {
                    step: 0,
                    reason: reason.clone(),
                }),
                ..ClosedLoopResult::before_any_step(&inner)
            },
            None,
        ),
    };
    result.retrain = k;
    if let Some(e) = &mut early {
        e.retrain = k;
    }
    Ok((result, early))
}

/// Both public entry points; `shadow`: run the full length and also return what early
/// identification gave (None: it identified nothing).
fn run(
    subject: &Subject,
    spec: &ClosedLoopSpec,
    scratch: &mut ClosedLoopScratch,
    observer: &mut dyn ClosedLoopObserver,
    shadow: bool,
) -> Result<(ClosedLoopResult, Option<ClosedLoopResult>), ClosedLoopError> {
    spec.validate_for(subject.bounds())?;
    if let Some(k) = spec.retrain {
        let retrained = retrain(subject, k, scratch.parallel_training);
        return after_retraining(&retrained, spec, scratch, observer, shadow);
    }
    let mut start = match prepare(subject, spec, observer) {
        Ok(start) => start,
        Err(NoStart::Invalid(e)) => return Err(e),
        Err(NoStart::DriveDiverged {
            step,
            reason,
            physics_steps,
        }) => {
            let mut result = ClosedLoopResult::drive_diverged(spec, step, reason, physics_steps);
            result.parameter = first_value(spec);
            return Ok((result, None));
        }
    };
    if spec.steps == 0 {
        let lyapunov = spec
            .lyapunov
            .map(|l| drive_lyapunov(subject, spec, &start, &l));
        let mut result = ClosedLoopResult::drive_only(spec, start);
        result.lyapunov = lyapunov;
        return Ok((result, None));
    }
    let chain = spec.continuation.as_ref();
    if let Some(c) = chain {
        set_parameter(&mut start.robot, c.param, c.values[0]);
    }
    let (mut result, mut early, mut end) =
        from_start(subject, spec, start, scratch, observer, shadow)?;
    if let (Some(l), Some(last)) = (&spec.lyapunov, &end) {
        result.lyapunov = Some(closed_loop_lyapunov(subject, spec, &result, last, l));
    }
    let Some(c) = chain else {
        return Ok((result, early));
    };
    result.parameter = first_value(spec);
    if let Some(e) = &mut early {
        e.parameter = result.parameter;
    }
    if shadow {
        // The validation of early identification compares single loops: a chain's first.
        return Ok((result, early));
    }
    let mut bottom_face = result.final_bottom_face;
    for &value in &c.values[1..] {
        // A diverged loop has no state to continue from: the chain ends there.
        let Some(last) = end.take() else { break };
        let mut robot = last.robot;
        set_parameter(&mut robot, c.param, value);
        let start = Start {
            robot,
            previous: last.previous,
            first_step: last.step,
            bottom_face,
            physics_steps: 0,
            drive_touch: Vec::new(),
        };
        let (mut link, _, next) = from_start(subject, spec, start, scratch, observer, false)?;
        link.parameter = Some(ParameterValue {
            param: c.param,
            value,
        });
        bottom_face = link.final_bottom_face;
        result.continued.push(link);
        end = next;
    }
    Ok((result, early))
}

/// The exponent of a drive going on from where `start` ended it (validation makes the start
/// a drive).
fn drive_lyapunov(
    subject: &Subject,
    spec: &ClosedLoopSpec,
    start: &Start,
    l: &Lyapunov,
) -> LyapunovRecord {
    let InitialCondition::Drive { p, q, steps, .. } = spec.initial else {
        unreachable!("validated: lyapunov without a closed loop needs a drive")
    };
    let rule = Rule::Drive {
        drive: drive_signal(subject, p, q),
        first_step: steps,
        offset: command_offset(subject, spec),
    };
    measure(&start.robot, &start.previous, &rule, l, LyapunovOf::Drive)
}

/// The exponent of the closed loop from where it ended, under the clipping the loop ran with.
fn closed_loop_lyapunov(
    subject: &Subject,
    spec: &ClosedLoopSpec,
    result: &ClosedLoopResult,
    end: &LoopEnd,
    l: &Lyapunov,
) -> LyapunovRecord {
    let clip = match spec.clipping {
        Clipping::Always { min, max } => Some([min, max]),
        Clipping::AfterDivergence { min, max } if result.clipped => Some([min, max]),
        _ => None,
    };
    let rule = Rule::ClosedLoop {
        subject,
        clip,
        offset: command_offset(subject, spec),
    };
    measure(&end.robot, &end.previous, &rule, l, LyapunovOf::ClosedLoop)
}

/// The parameter value a spec's (first) loop runs with.
fn first_value(spec: &ClosedLoopSpec) -> Option<ParameterValue> {
    spec.continuation.as_ref().map(|c| ParameterValue {
        param: c.param,
        value: c.values[0],
    })
}

/// Sets a continuation parameter on the live simulation.
fn set_parameter(robot: &mut Body, param: SweepParam, value: f64) {
    match param {
        SweepParam::Gravity => robot.set_gravity(value),
        SweepParam::Friction => robot.set_ground_friction(value),
        SweepParam::KPas => robot.set_passive_stiffness(value),
        SweepParam::KAct => robot.set_actuator_stiffness(value),
    }
}

/// Where a loop that did not diverge ended: the state a continuation goes on from.
struct LoopEnd {
    robot: Body,
    /// The last reservoir sample (the next output's input).
    previous: Vec<f64>,
    /// The global step count reached.
    step: u64,
}

/// What one loop from a made start gives: its result, early identification's in a shadowed
/// loop, and its end state (None after a divergence).
type FromStart = (ClosedLoopResult, Option<ClosedLoopResult>, Option<LoopEnd>);

/// The closed loop from `start` with the spec's clipping policy (a rerun clipped after a
/// divergence), classified, with its extrema and tail.
fn from_start(
    subject: &Subject,
    spec: &ClosedLoopSpec,
    mut start: Start,
    scratch: &mut ClosedLoopScratch,
    observer: &mut dyn ClosedLoopObserver,
    shadow: bool,
) -> Result<FromStart, ClosedLoopError> {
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
    let (first_step, ic_face) = (start.first_step, start.bottom_face);
    let previous = start.previous;
    observer.closed_loop_start(false);
    let (mut result, mut early, mut end) = closed_loop(
        subject,
        spec,
        start.robot,
        previous.clone(),
        first_step,
        bounds,
        scratch,
        observer,
        shadow,
    );
    let mut physics = result.physics_steps;
    if let (Some(_), Some((clip, snapshot))) = (&result.diverged, rerun) {
        let robot = subject
            .body_model()
            .and_then(|model| model.restore(&snapshot))
            .map_err(|e| bad("initial", format!("snapshot: {e}")))?;
        observer.closed_loop_start(true);
        let first_early = early.take();
        let (rerun_result, rerun_early, rerun_end) = closed_loop(
            subject,
            spec,
            robot,
            previous,
            first_step,
            Some(clip),
            scratch,
            observer,
            shadow,
        );
        result = rerun_result;
        end = rerun_end;
        physics += result.physics_steps;
        result.clip_triggered = true;
        // Identified before the unclipped loop diverged: early stopping would not have rerun.
        early = match first_early {
            Some(e) => Some(e),
            None => rerun_early.map(|(mut e, ring)| {
                e.physics_steps += physics - result.physics_steps;
                e.clip_triggered = true;
                (e, ring)
            }),
        };
    }
    let targets = Target::pair(&subject.phenotype);
    let classifier = spec.classifier(&subject.config.classifier);
    let finish = |result: &mut ClosedLoopResult,
                  physics: u64,
                  ring: &[[f64; 2]],
                  metrics: &mut MetricScratch| {
        result.clipping = spec.clipping;
        result.initial_bottom_face = ic_face;
        result.physics_steps = physics + ic_physics;
        result.drive_touch = drive_touch.clone();
        if result.diverged.is_none() && !ring.is_empty() {
            // A stationary stop's ring is the simulated one, ending where the loop stopped.
            let ring_end = match result.early_stop {
                Some(r) if r.kind == IdentifiedKind::Stationary => r.simulated_steps,
                _ => result.steps,
            };
            let ring_start = first_step as i64 + (ring_end - ring.len()) as i64;
            result.classification = classify(
                ring,
                ring_start,
                &targets[0],
                &targets[1],
                &classifier,
                metrics,
            )
            .ok();
            if let Some(part) = &subject.plan {
                let names = subject.target_names();
                result.among =
                    classify_among(ring, ring_start, &part.targets, &classifier, metrics)
                        .ok()
                        .map(|classification| {
                            let target = match classification.class {
                                ClassAmong::Target { index } => Some(names[index].clone()),
                                _ => None,
                            };
                            PlanClass {
                                target,
                                names,
                                classification,
                            }
                        });
            }
        }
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
    };
    let early = early.map(|(mut e, ring)| {
        let physics = e.physics_steps;
        finish(&mut e, physics, &ring, &mut scratch.metrics);
        e
    });
    if let Some((mut e, ring)) = scratch.first_rule_raw.take() {
        let physics = e.physics_steps;
        finish(&mut e, physics, &ring, &mut scratch.metrics);
        scratch.first_rule = Some(e);
    }
    let ring = scratch.outputs.make_contiguous();
    finish(&mut result, physics, ring, &mut scratch.metrics);
    let end = end.map(|(robot, previous, done)| LoopEnd {
        robot,
        previous,
        step: first_step + done as u64,
    });
    Ok((result, early, end))
}

/// The result early identification gives at closed-loop step `done`: the final windows
/// (outputs, bottom face, distance, path) continued from the identified attractor, and the
/// output ring of the last `keep` steps.
#[allow(clippy::too_many_arguments)]
fn continued(
    subject: &Subject,
    spec: &ClosedLoopSpec,
    found: &BodyIdentified,
    tally: FaceTally,
    keep: usize,
    clip: Option<[f64; 2]>,
    clipped_steps: usize,
    done: usize,
    physics_steps: u64,
) -> (ClosedLoopResult, Vec<[f64; 2]>) {
    let steps = spec.steps;
    let window_start = steps.saturating_sub(spec.final_window);
    let ring: Vec<[f64; 2]> = (steps - keep..steps).map(|s| found.at(s).y).collect();
    let mut window = FinalWindow::new(tally);
    for s in window_start..steps {
        let c = found.at(s);
        window.add(c.com, &c.touch);
    }
    let result = window.result(
        subject,
        spec,
        steps,
        Summary {
            clip,
            clipped_steps,
            simulated: done,
            diverged: None,
            trace: Vec::new(),
            physics_steps,
            early_stop: Some(found.record()),
        },
    );
    (result, ring)
}

/// Where a loop that did not diverge stopped: its body, its last reservoir sample, the
/// closed-loop steps done.
type LiveEnd = (Body, Vec<f64>, usize);

/// What early identification gave in a shadowed loop: its result and output ring.
type EarlyOutcome = (ClosedLoopResult, Vec<[f64; 2]>);

/// The loop itself: `evaluate`'s closed loop with pushes, a bounded output ring and on-the-fly
/// final-window statistics. With `spec.early_stop` it ends where the attractor is identified,
/// the ring continued from it; with `shadow` it runs on and returns that result beside.
#[allow(clippy::too_many_arguments)]
fn closed_loop(
    subject: &Subject,
    spec: &ClosedLoopSpec,
    mut robot: Body,
    mut previous: Vec<f64>,
    first_step: u64,
    clip: Option<[f64; 2]>,
    scratch: &mut ClosedLoopScratch,
    observer: &mut dyn ClosedLoopObserver,
    shadow: bool,
) -> (ClosedLoopResult, Option<EarlyOutcome>, Option<LiveEnd>) {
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
    let tally = FaceTally::of(&robot);
    let mut window = FinalWindow::new(tally.clone());
    let mut observation = robot.new_observation();
    let mut diverged = None;
    let mut clipped_steps = 0usize;
    let mut trace = Vec::new();
    let start_physics = robot.physics_steps();
    // A trace would end where the loop stops, so a traced loop runs its full length.
    let mut detector = spec
        .early_stop
        .filter(|_| spec.trace_every == 0)
        .map(|params| BodyDetector::new(params, &observation));
    let windows = keep.max(spec.final_window);
    let offset = command_offset(subject, spec);
    let mut early = None;
    let mut done = 0;
    let mut judge = detector
        .as_ref()
        .and_then(|_| StationaryJudge::new(subject, spec, keep));
    // A shadowed loop goes on trying the first rules after a statistical stop (until they
    // find something, `first_rule_raw`), so that `ShadowRun::first_rules` is theirs alone.
    scratch.first_rule_raw = None;
    if shadow {
        scratch.checks.clear();
    }
    for i in 0..spec.steps {
        while next_push < pushes.len() && pushes[next_push].step == i {
            let p = pushes[next_push];
            next_push += 1;
            if let Err(e) = robot.apply_node_impulse(usize::from(p.node), p.impulse) {
                let reason = e.to_string();
                diverged = Some(ClosedLoopDivergence { step: i, reason });
                break;
            }
        }
        if diverged.is_some() {
            break;
        }
        let Feedback { y, clipped, u } = match feedback(subject, &previous, clip, offset) {
            Ok(command) => command,
            Err(reason) => {
                diverged = Some(ClosedLoopDivergence { step: i, reason });
                break;
            }
        };
        clipped_steps += usize::from(clipped != y);
        robot.observe(&mut observation);
        observer.closed_loop_step(i, &observation, y, u);
        if let Some(d) = &mut detector {
            d.record(&observation, y);
        }
        if scratch.outputs.len() == keep {
            scratch.outputs.pop_front();
        }
        scratch.outputs.push_back(y);
        if i >= window_start {
            window.add(observation.com, &observation.touch);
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
                    .fold(0u64, |m, (n, &t)| m | (u64::from(t) << n)),
            });
        }
        if let Err(d) = robot.step(&u) {
            diverged = Some(ClosedLoopDivergence {
                step: i,
                reason: d.to_string(),
            });
            break;
        }
        done = i + 1;
        previous.copy_from_slice(&observation.measurement);
        let settled = pushes.iter().all(|p| p.step < done);
        let found = match &detector {
            Some(d)
                if scratch.first_rule_raw.is_none()
                    && settled
                    && d.due(done, spec.steps, windows) =>
            {
                d.identify()
            }
            _ => None,
        };
        if let Some(found) = found {
            let physics = robot.physics_steps() - start_physics;
            let (result, ring) = continued(
                subject,
                spec,
                &found,
                tally.clone(),
                keep,
                clip,
                clipped_steps,
                done,
                physics,
            );
            if !shadow {
                scratch.outputs.clear();
                scratch.outputs.extend(ring);
                return (result, None, Some((robot, previous, done)));
            }
            if early.is_none() {
                early = Some((result.clone(), ring.clone()));
            }
            scratch.first_rule_raw = Some((result, ring));
            if judge.is_none() {
                detector = None;
            }
        }
        let (Some(j), Some(d)) = (&mut judge, &detector) else {
            continue;
        };
        if !settled || !j.due(done, spec.steps) {
            continue;
        }
        let ring = scratch.outputs.make_contiguous();
        let Some(judged) = j.check(d, &tally, ring, first_step, done, &mut scratch.metrics) else {
            continue;
        };
        if shadow {
            let last = j.recent.last().expect("a check was just recorded");
            scratch.checks.push(last.clone());
        }
        let (Some(worst), None) = (judged.stationary, &early) else {
            continue;
        };
        let record = EarlyStopRecord {
            simulated_steps: done,
            kind: IdentifiedKind::Stationary,
            period: 0.0,
            yaw_per_period: 0.0,
            drift_per_period: 0.0,
            mismatch: worst,
        };
        // The final window is the simulated one before the stop, as the check saw it.
        let result = judged.window.result_over(
            subject,
            spec,
            spec.steps,
            spec.final_window.max(1),
            Summary {
                clip,
                clipped_steps,
                simulated: done,
                diverged: None,
                trace: Vec::new(),
                physics_steps: robot.physics_steps() - start_physics,
                early_stop: Some(record),
            },
        );
        if !shadow {
            return (result, None, Some((robot, previous, done)));
        }
        early = Some((result, ring.to_vec()));
    }
    let result = window.result(
        subject,
        spec,
        done,
        Summary {
            clip,
            clipped_steps,
            simulated: done,
            diverged,
            trace,
            physics_steps: robot.physics_steps() - start_physics,
            early_stop: None,
        },
    );
    let end = result.diverged.is_none().then_some((robot, previous, done));
    (result, early, end)
}
