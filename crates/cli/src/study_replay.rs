//! `mfprc study ... --replay FILE.html [--replay-job N]`: one job of a finished study run
//! again here, recorded as a 3D replay (its drive, its closed loop, and the clipped rerun if
//! there was one). A job's result depends only on the subject and its spec, so the replayed
//! loop is the one the study stored.

use std::path::Path;

use anyhow::Context;
use mfprc_attractor::{
    ClosedLoopObserver, ClosedLoopScratch, ClosedLoopSpec, InitialCondition, StudySpec, Subject,
    drive_signal, run_closed_loop_observed,
};
use mfprc_replay::ReplayRecorder;
use mfprc_reservoir::Target;
use mfprc_tensegrity::{BodyModel, BodyObservation};

/// Records a closed loop's steps into replay segments.
struct Recording<'a> {
    recorder: &'a mut ReplayRecorder,
    segment: Option<usize>,
    drive: Option<(usize, Target)>,
    /// The target the loop is compared with (the trained one for `s_X^I`) and the global
    /// step of closed-loop step 0.
    target: Option<Target>,
    first_step: u64,
}

impl ClosedLoopObserver for Recording<'_> {
    fn drive_step(&mut self, _step: usize, observation: &BodyObservation, u: [f64; 2]) {
        if let Some((segment, _)) = self.drive {
            let (nodes, touch) = (&observation.nodes, &observation.touch);
            self.recorder
                .record_nodes(segment, nodes, touch, u, None, Some(u));
        }
    }

    fn closed_loop_start(&mut self, rerun: bool) {
        let name = if rerun {
            "closed loop, rerun clipped"
        } else {
            "closed loop"
        };
        self.segment = Some(self.recorder.begin(name, self.first_step));
    }

    fn closed_loop_step(
        &mut self,
        step: usize,
        observation: &BodyObservation,
        y: [f64; 2],
        u: [f64; 2],
    ) {
        let d = self
            .target
            .as_ref()
            .map(|t| t.at_step((self.first_step + step as u64) as i64));
        if let Some(segment) = self.segment {
            let (nodes, touch) = (&observation.nodes, &observation.touch);
            self.recorder
                .record_nodes(segment, nodes, touch, u, Some(y), d);
        }
    }
}

/// Runs job `job` of `spec` on `subject` with a replay and writes it as `path`.
pub fn write_study_replay(
    path: &Path,
    args: &crate::replay_file::ReplayArgs,
    subject: &Subject,
    spec: &StudySpec,
    job: usize,
) -> anyhow::Result<()> {
    let jobs = spec.jobs(subject.resting_face());
    let Some(job_spec) = jobs.get(job).cloned() else {
        anyhow::bail!(
            "--replay-job {job}: the study has jobs 0..{}",
            jobs.len().saturating_sub(1)
        );
    };
    let robot_spec = match job_spec.retrain {
        // A pre-learning job's robot has the retrained stiffness.
        Some(k) => {
            let mut r = subject.config.robot.clone();
            r.passive.stiffness = k.passive;
            r.actuators.stiffness = k.actuator;
            r
        }
        None => subject.config.robot.clone(),
    };
    let model = BodyModel::new(&robot_spec, subject.config.structure.as_ref())
        .map_err(|e| anyhow::anyhow!("the subject's body: {e}"))?;
    let recorder = args.recorder(&model)?;
    let mut recorder = recorder.context("--replay-job needs --replay FILE.html")?;
    let (target, first_step, drive) = match job_spec.initial {
        InitialCondition::Trained { target } => (
            Some(Target::pair(&subject.phenotype)[target.index()]),
            subject.config.open_loop_steps as u64,
            None,
        ),
        InitialCondition::Segment { index } => {
            let part = subject
                .plan
                .as_ref()
                .context("a segment start needs a training plan's subject")?;
            let end = part
                .segments
                .get(index)
                .with_context(|| format!("the subject's plan has no segment {index}"))?;
            (Some(part.targets[end.target]), end.step, None)
        }
        InitialCondition::Rest { .. } => (None, 0, None),
        InitialCondition::Drive { p, q, steps, .. } => {
            let segment = recorder.begin(&format!("drive u(p = {p}, q = {q})"), 0);
            (
                None,
                steps as u64,
                Some((segment, drive_signal(subject, p, q))),
            )
        }
    };
    let mut recording = Recording {
        recorder: &mut recorder,
        segment: None,
        drive,
        target,
        first_step,
    };
    // One job, once: a retraining job may run its two open loops side by side.
    let mut scratch = ClosedLoopScratch::default();
    scratch.set_parallel_training(crate::parallel::default_threads() >= 2);
    let result = run_closed_loop_observed(
        subject,
        &ClosedLoopSpec {
            trace_every: 0,
            ..job_spec
        },
        &mut scratch,
        &mut recording,
    )
    .map_err(|e| anyhow::anyhow!("replaying job {job}: {e}"))?;
    let title = format!(
        "mfprc study {}: job {job} of {} ({})",
        spec.kind.as_str(),
        subject.source,
        mfprc_attractor::attractor_label(&result)
    );
    crate::replay_file::write_replay(path, &recorder.finish(), &title)
}
