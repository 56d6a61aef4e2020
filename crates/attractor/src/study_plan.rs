//! Planning studies before they run: what a study will cost ([`StudyCost`]), how its
//! attractor labels are ordered for people ([`label_order`]), and the `spectra` study of an
//! earlier study ([`spectra_study`]: one representative closed loop per distinct attractor,
//! paper Fig. 10).
//!
//! Pure functions of the study's spec and its recorded labels; reading the folders they come
//! from is the caller's.

use crate::closed_loop_spec::{ClosedLoopSpec, InitialCondition};
use crate::study::{StudyError, StudyKind, StudySpec};

/// Seconds one control step of a closed loop costs, measured: an 80 000-step closed loop of the
/// paper's phenotype takes 4.16 s on one core of the 2-core development machine
/// (`cargo run --release -p mfprc-attractor --example closed_loop_cost`, docs/studies.md).
pub const SECONDS_PER_STEP: f64 = 4.16 / 80_000.0;

/// Seconds one control step of an open loop of training costs inside a study, measured: the
/// 18 pre-learning jobs of `mfprc study region --grid 3 --subject
/// phenotypes/evolved-p64g20-s1-c1082.json` took 70 s on 2 cores, 7.8 core-seconds a job, 4.16
/// of them its closed loop and 3.6 its two open loops of 20 000 steps (alone, on an idle core,
/// those take 2.09 s: `closed_loop_cost`).
pub const SECONDS_PER_TRAINING_STEP: f64 = 3.6 / 40_000.0;

/// Control steps one snapshot restore with a body state set costs in a Lyapunov measurement,
/// measured on an idle 2-core machine: `mfprc study lyapunov --subject table2 --early-stop
/// --workers 1` took 1.31 s for `s_B^I`'s job, of which its 4 000-step loop is 0.21 s and the
/// measurement's 20 000 control steps (4 000 by the reference and 4 copies) 1.04 s, leaving
/// 0.06 s for its 328 restores: 0.18 ms, about 4 control steps, each.
pub const RESTORE_STEPS: usize = 4;

/// Fraction of its closed-loop steps a job with early identification simulates, by study
/// kind, measured (docs/studies.md, "Early attractor identification": the simulated
/// closed-loop steps over those the jobs stand for, with both rules): the mean over the
/// validation studies of Table 1's pair, c1082, c4973 and c261, whose own fractions differ
/// more than the kinds do (the 12 x 12 basin: 0.35, 0.22, 0.18 and 0.06). `region` is that of
/// the whole 41 x 41 region of c261 with the first rules alone (153.1 M of its 269.0 M
/// closed-loop steps; with the statistical rule not measured); `persistence` and `switch`,
/// two loops each, and `shock`, a switch per job, a cautious half.
pub fn early_stop_fraction(kind: StudyKind) -> f64 {
    match kind {
        // `sweep` jobs are rest starts like `faces`' (its own fraction is not measured).
        StudyKind::Faces | StudyKind::Sweep => 0.23,
        // `stability` jobs are drives like `basin`'s (its own fraction is not measured).
        // `continuation` jobs are mostly drives (its own fraction is not measured).
        StudyKind::Basin | StudyKind::Stability | StudyKind::Continuation => 0.20,
        StudyKind::Stiffness => 0.31,
        StudyKind::Region => 0.57,
        StudyKind::Bifurcation => 0.30,
        // `shock` loops are switch loops with one push (their own fraction is not measured).
        StudyKind::Persistence | StudyKind::Switch | StudyKind::Shock => 0.5,
        // Its loops reach their attractors like `persistence`'s (not measured).
        StudyKind::Lyapunov => 0.5,
        // No closed loop, or cases that always run their full length.
        StudyKind::Touch | StudyKind::Spectra => 1.0,
    }
}

/// What a study costs, estimated before it starts from [`SECONDS_PER_STEP`] and
/// [`SECONDS_PER_TRAINING_STEP`] (and [`early_stop_fraction`] when it stops early).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StudyCost {
    /// Its jobs.
    pub jobs: usize,
    /// Control steps they simulate in all (closed loops, drives, retraining), as planned:
    /// early identification is not subtracted.
    pub steps: usize,
    /// Seconds of one core's time they take in all.
    pub seconds: f64,
}

impl StudyCost {
    /// The cost of `spec`'s jobs; `train_steps` is the subject's T (a pre-learning job trains
    /// again: two open loops of T steps).
    pub fn of(spec: &StudySpec, resting_face: u8, train_steps: usize) -> StudyCost {
        let jobs = spec.jobs(resting_face);
        let early = if spec.early_stop.is_some() {
            early_stop_fraction(spec.kind)
        } else {
            1.0
        };
        let (mut steps, mut seconds) = (0, 0.0);
        let mut trained = None;
        for job in &jobs {
            let (closed, drive, mut training) = job_steps(job, train_steps);
            // The two jobs of a pre-learning point share one training in a worker
            // (`mfprc-worker`'s retraining memo), run on two threads.
            if job.retrain.is_some() && trained == job.retrain.map(|k| (k.passive, k.actuator)) {
                training = 0;
            }
            trained = job.retrain.map(|k| (k.passive, k.actuator));
            steps += closed + drive + training;
            let closed = if job.early_stop.is_some() {
                closed as f64 * early
            } else {
                closed as f64
            };
            seconds += (closed + drive as f64) * SECONDS_PER_STEP
                + training as f64 * SECONDS_PER_TRAINING_STEP;
        }
        StudyCost {
            jobs: jobs.len(),
            steps,
            seconds,
        }
    }

    /// Seconds per job on average.
    pub fn seconds_per_job(&self) -> f64 {
        self.seconds / self.jobs.max(1) as f64
    }
}

/// Evolutions measured alone on the 2-core machine, two evaluations at once (`mfprc evolve
/// --preset default --seed 1`; docs/evolution.md): `(T = Tc, seconds of one core per
/// evaluation)`. 64 x 5 generations at 5 000 steps took 225.5 s for 384 evaluations, 16 x 1 at
/// 20 000 steps 65.0 s for 32.
const EVOLUTIONS_MEASURED: [(f64, f64); 2] = [
    (5_000.0, 225.5 * 2.0 / 384.0),
    (20_000.0, 65.0 * 2.0 / 32.0),
];

/// Seconds one control step of an evaluation costs (open or closed loop), fitted to
/// [`EVOLUTIONS_MEASURED`]: the line through its two points, an evaluation being four loops.
pub const EVALUATION_SECONDS_PER_STEP: f64 = (EVOLUTIONS_MEASURED[1].1 - EVOLUTIONS_MEASURED[0].1)
    / (4.0 * (EVOLUTIONS_MEASURED[1].0 - EVOLUTIONS_MEASURED[0].0));

/// Seconds an evaluation costs whatever its length (the resting state, the readout's fit, F2's
/// and F3's shifts, the classifier, the run's bookkeeping), fitted with
/// [`EVALUATION_SECONDS_PER_STEP`].
pub const EVALUATION_SECONDS_FIXED: f64 =
    EVOLUTIONS_MEASURED[0].1 - 4.0 * EVOLUTIONS_MEASURED[0].0 * EVALUATION_SECONDS_PER_STEP;

/// The fraction of an evaluation's closed-loop time that early identification leaves
/// (`EvalConfig::early_stop`), measured on the campaign seed's candidates (docs/evolution.md,
/// "Early identification in evaluations"): none saved at `Tc = 5 000` (the 2 % of steps saved
/// pay for the detector), 81 % of the closed-loop steps simulated at 20 000; straight between.
pub fn evaluation_early_stop_fraction(closed_loop_steps: usize) -> f64 {
    let (short, long) = (5_000.0, 20_000.0);
    let at_long = 0.81;
    let t = ((closed_loop_steps as f64 - short) / (long - short)).clamp(0.0, 1.0);
    1.0 + t * (at_long - 1.0)
}

/// Seconds of one core one MF-PRC evaluation costs: two open loops of `open_loop_steps` and
/// two closed loops of `closed_loop_steps` at [`EVALUATION_SECONDS_PER_STEP`], the closed loops
/// scaled by [`evaluation_early_stop_fraction`] with `early_stop`, plus
/// [`EVALUATION_SECONDS_FIXED`].
pub fn evaluation_seconds(
    open_loop_steps: usize,
    closed_loop_steps: usize,
    early_stop: bool,
) -> f64 {
    let closed = if early_stop {
        evaluation_early_stop_fraction(closed_loop_steps)
    } else {
        1.0
    };
    EVALUATION_SECONDS_FIXED
        + 2.0
            * (open_loop_steps as f64 + closed * closed_loop_steps as f64)
            * EVALUATION_SECONDS_PER_STEP
}

/// Seconds one evaluation of a training plan takes on one core: every segment's and check's
/// control steps at the closed-loop rate (a plan's resting states are made once per
/// evaluator and then reused, so settling is left out). Against the designed-basin campaign
/// (`docs/plans-campaign.sh`, 8 segments and 22 checks of 5 000 steps) it reads 7.8 s where
/// its first generation's evaluations took 7.4 s each on average, two at once on 2 cores.
pub fn plan_evaluation_seconds(
    plan: &mfprc_reservoir::plan::TrainingPlan,
    open_loop_steps: usize,
    closed_loop_steps: usize,
) -> f64 {
    let steps = plan
        .total_steps(open_loop_steps, closed_loop_steps)
        .unwrap_or(0);
    steps as f64 * SECONDS_PER_STEP
}

/// Control steps one job simulates: its closed loop (each of a chain's), its drive, and for a pre-learning job
/// the two open loops of training (`train_steps` each).
fn job_steps(job: &ClosedLoopSpec, train_steps: usize) -> (usize, usize, usize) {
    let drive = match job.initial {
        InitialCondition::Drive { steps, .. } => steps,
        _ => 0,
    };
    let retrain = if job.retrain.is_some() {
        2 * train_steps
    } else {
        0
    };
    // A continuation chain runs a loop of `steps` at each of its values.
    let loops = job.continuation.as_ref().map_or(1, |c| c.values.len());
    // A Lyapunov measurement steps the reference and each copy, and restores a snapshot per
    // copy at each renormalisation; it is not stopped early.
    let lyapunov = job.lyapunov.map_or(0, |l| {
        l.steps * (l.directions + 1) + (l.steps / l.every) * l.directions * RESTORE_STEPS
    });
    (job.steps * loops, drive + lyapunov, retrain)
}

/// Row order of attractor labels (`attractor_label`): A, B (and a plan's other targets by
/// name), then fixed points, periodic and other attractors, open loops, diverged,
/// unclassified; within a kind by face number.
pub fn label_order(label: &str) -> (u8, u8, String) {
    let rank = match label.split_once('@').map_or(label, |(kind, _)| kind) {
        "A" => 0,
        "B" => 1,
        "fixed_point" => 2,
        "periodic" => 3,
        "other" => 4,
        "open_loop" => 5,
        "diverged" => 5,
        "unclassified" => 6,
        // A plan's target, named freely.
        _ if !label.contains('@') => 1,
        _ => 7,
    };
    let face = label
        .split_once('@')
        .and_then(|(_, f)| f.parse::<u8>().ok())
        .unwrap_or(u8::MAX);
    (rank, face, label.to_string())
}

/// Labels whose output has nothing to analyse.
fn analysable(label: &str) -> bool {
    !matches!(label, "diverged" | "unclassified" | "failed") && !label.starts_with("open_loop@")
}

/// The `spectra` study of an earlier study, and where its cases come from.
#[derive(Clone, Debug, PartialEq)]
pub struct SpectraStudy {
    /// One case per distinct attractor, in [`label_order`].
    pub spec: StudySpec,
    /// Per case: the source job and its attractor label there.
    pub sources: Vec<(u64, String)>,
    /// Cases whose source job ran fewer steps than the ACF window: (job, label, steps).
    pub short: Vec<(u64, String, usize)>,
}

/// Why no spectra study can be planned.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SpectraPlanError {
    /// The source is an open-loop `touch` study.
    #[error("a `touch` study: open-loop drives have no closed-loop output to analyse")]
    OpenLoopSource,
    /// Every row diverged, failed or is an open loop.
    #[error("no classified closed loop to analyse (all diverged, failed or open loop)")]
    NothingToAnalyse,
    /// A row names a job the source study does not have.
    #[error("lists job {job}, but its study has {jobs} jobs")]
    UnknownJob {
        /// The job.
        job: u64,
        /// The source study's job count.
        jobs: usize,
    },
    /// The planned study is invalid.
    #[error("invalid spectra study: {0}")]
    Invalid(StudyError),
}

/// Plans the `spectra` study of `source` (run with the subject's `resting_face`) from its rows
/// `(job, attractor label)`: the first job of each analysable label is run again exactly as
/// the source ran it, keeping the final `acf_window` outputs.
pub fn spectra_study(
    source: &StudySpec,
    resting_face: u8,
    rows: &[(u64, String)],
    acf_window: usize,
) -> Result<SpectraStudy, SpectraPlanError> {
    if source.kind == StudyKind::Touch {
        return Err(SpectraPlanError::OpenLoopSource);
    }
    let mut firsts: Vec<(u64, String)> = Vec::new();
    for (job, label) in rows {
        if analysable(label) && !firsts.iter().any(|(_, l)| l == label) {
            firsts.push((*job, label.clone()));
        }
    }
    if firsts.is_empty() {
        return Err(SpectraPlanError::NothingToAnalyse);
    }
    firsts.sort_by_key(|(_, l)| label_order(l));
    let jobs = source.jobs(resting_face);
    let mut cases = Vec::new();
    let mut short = Vec::new();
    for (job, label) in &firsts {
        let Some(spec) = jobs.get(*job as usize) else {
            return Err(SpectraPlanError::UnknownJob {
                job: *job,
                jobs: jobs.len(),
            });
        };
        if spec.steps < acf_window {
            short.push((*job, label.clone(), spec.steps));
        }
        // The spectra are of the simulated signal: full length, even where the source
        // study stopped early.
        cases.push(ClosedLoopSpec {
            tail: spec.tail.max(acf_window),
            trace_every: 0,
            early_stop: None,
            ..spec.clone()
        });
    }
    let spec = StudySpec {
        cases,
        ..StudySpec::new(StudyKind::Spectra)
    };
    spec.validate().map_err(SpectraPlanError::Invalid)?;
    Ok(SpectraStudy {
        spec,
        sources: firsts,
        short,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_evaluation_rates_are_the_measured_evolutions() {
        for (steps, seconds) in EVOLUTIONS_MEASURED {
            let model = evaluation_seconds(steps as usize, steps as usize, false);
            assert!(
                (model - seconds).abs() < 1e-9,
                "{steps}: {model} vs {seconds}"
            );
        }
        // A third measurement the fit did not see: `mfprc evolve --population 8 --generations
        // 2` (T = Tc = 20 000) took 45 s for 24 evaluations, 3.75 s of a core each.
        let model = evaluation_seconds(20_000, 20_000, false);
        assert!((model / 3.75 - 1.0).abs() < 0.2, "{model}");
        // Early identification saves nothing at 5 000 steps and a fifth of the closed loops
        // at 20 000: 16 x 1 generations took 51.1 s with it (32 evaluations, 3.19 s each).
        assert_eq!(
            evaluation_seconds(5_000, 5_000, true),
            evaluation_seconds(5_000, 5_000, false)
        );
        let model = evaluation_seconds(20_000, 20_000, true);
        assert!((model / (51.1 * 2.0 / 32.0) - 1.0).abs() < 0.2, "{model}");
        const { assert!(EVALUATION_SECONDS_FIXED > 0.0 && EVALUATION_SECONDS_PER_STEP > 0.0) };
    }

    #[test]
    fn labels_order_a_b_then_kinds_by_face() {
        let mut labels = vec![
            "periodic@3",
            "B",
            "fixed_point@10",
            "A",
            "mystery@4",
            "fixed_point@2",
            "C",
        ];
        labels.sort_by_key(|l| label_order(l));
        // A plan's third target (any name without a face) right after B; an unknown kind last.
        assert_eq!(
            labels,
            [
                "A",
                "B",
                "C",
                "fixed_point@2",
                "fixed_point@10",
                "periodic@3",
                "mystery@4"
            ]
        );
    }

    #[test]
    fn spectra_of_a_faces_study_takes_the_first_job_of_each_attractor() {
        let source = StudySpec {
            steps: 500,
            ..StudySpec::new(StudyKind::Faces)
        };
        let rows: Vec<(u64, String)> = [
            (0, "fixed_point@14"),
            (1, "A"),
            (2, "fixed_point@14"),
            (3, "diverged"),
            (4, "A"),
        ]
        .into_iter()
        .map(|(j, l)| (j, l.to_string()))
        .collect();
        let plan = spectra_study(&source, 19, &rows, 1000).unwrap();
        assert_eq!(
            plan.sources,
            [(1, "A".to_string()), (0, "fixed_point@14".to_string())]
        );
        assert_eq!(plan.spec.cases.len(), 2);
        assert!(plan.spec.cases.iter().all(|c| c.tail >= 1000));
        assert_eq!(
            plan.short.len(),
            2,
            "500-step jobs are shorter than the window"
        );
        let none = [(0, "diverged".to_string())];
        assert_eq!(
            spectra_study(&source, 19, &none, 1000),
            Err(SpectraPlanError::NothingToAnalyse)
        );
        let touch = StudySpec::new(StudyKind::Touch);
        assert_eq!(
            spectra_study(&touch, 19, &rows, 1000),
            Err(SpectraPlanError::OpenLoopSource)
        );
    }

    #[test]
    fn cost_counts_drives_and_retraining() {
        let faces = StudySpec {
            steps: 1000,
            ..StudySpec::new(StudyKind::Faces)
        };
        let cost = StudyCost::of(&faces, 19, 20_000);
        assert_eq!(cost.jobs, 20);
        assert_eq!(cost.steps, 20 * 1000);
        assert!((cost.seconds - 20_000.0 * SECONDS_PER_STEP).abs() < 1e-9);
        // A region's pair of jobs at one stiffness shares its training.
        let region = StudySpec {
            steps: 1000,
            grid: 2,
            ..StudySpec::new(StudyKind::Region)
        };
        let cost = StudyCost::of(&region, 19, 20_000);
        assert_eq!(cost.jobs, 8);
        assert_eq!(cost.steps, 8 * 1000 + 4 * 40_000);
        let expected = 8_000.0 * SECONDS_PER_STEP + 160_000.0 * SECONDS_PER_TRAINING_STEP;
        assert!((cost.seconds - expected).abs() < 1e-9);
        // Early identification shortens the closed loops only.
        let early = StudySpec {
            early_stop: Some(crate::EarlyStop::default()),
            ..region
        };
        let cost = StudyCost::of(&early, 19, 20_000);
        let f = early_stop_fraction(StudyKind::Region);
        let expected = 8_000.0 * f * SECONDS_PER_STEP + 160_000.0 * SECONDS_PER_TRAINING_STEP;
        assert!((cost.seconds - expected).abs() < 1e-9);
    }
}
