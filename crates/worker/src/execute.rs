//! Running one job: blocking, deterministic, never panicking on bad input (a job this
//! worker cannot run comes back `unsupported`).

use std::cell::RefCell;
use std::collections::VecDeque;
use std::sync::{Arc, Mutex, OnceLock};
use std::time::{Duration, Instant};

use mfprc_attractor::{
    ClosedLoopResult, ClosedLoopScratch, ClosedLoopSpec, Stiffness, Subject, SubjectId, retrain,
    run_closed_loop, run_closed_loop_retrained,
};
use mfprc_reservoir::{EvalConfig, Evaluator, GENE_COUNT, Phenotype};
use mfprc_runs::{EncodedSubject, Job, JobResult};

/// A thread's evaluators (the paper's procedure, training plans) and the last evaluation
/// config it parsed (with its JSON).
type ThreadEvaluator = (Evaluator, Option<(Arc<str>, EvalConfig)>);

/// A thread's closed-loop buffers and the last subject it decoded.
type ThreadClosedLoop = (ClosedLoopScratch, Option<(SubjectId, Subject)>);

thread_local! {
    /// Each blocking thread keeps an evaluator (its resting-state cache saves about 7 000
    /// physics steps per evaluation) and the last evaluation config it parsed.
    static EVALUATOR: RefCell<ThreadEvaluator> =
        RefCell::new((Evaluator::new(), None));
    /// Each blocking thread keeps closed-loop scratch and the last decoded subject (a study
    /// sends the same subject with every job).
    static CLOSED_LOOP: RefCell<ThreadClosedLoop> =
        RefCell::new((ClosedLoopScratch::default(), None));
}

/// A subject trained anew at one stiffness, shared by the jobs that need it.
type Retrained = Arc<OnceLock<Result<Subject, String>>>;

/// What a pre-learning training is of: the subject and the stiffness's bits.
type RetrainKey = (SubjectId, u64, u64);

/// The pre-learning trainings this process holds: a `region` study's jobs come in pairs (from
/// `s_A^I`, then `s_B^I`) on the same body, so the second job of a pair, on another thread or
/// later on this one, takes the first one's training instead of repeating it (the same bits:
/// training is deterministic). A thread asking while another trains the same body waits for
/// it; the training then runs its two open loops on two threads.
static RETRAINED: Mutex<VecDeque<(RetrainKey, Retrained)>> = Mutex::new(VecDeque::new());

/// Trainings kept (a few pairs in flight per worker).
const RETRAINED_KEPT: usize = 16;

fn retrained(subject_id: SubjectId, subject: &Subject, k: Stiffness) -> Retrained {
    let key: RetrainKey = (subject_id, k.passive.to_bits(), k.actuator.to_bits());
    let cell = {
        let mut memo = RETRAINED.lock().unwrap_or_else(|e| e.into_inner());
        match memo.iter().find(|(k, _)| *k == key) {
            Some((_, cell)) => cell.clone(),
            None => {
                let cell = Retrained::default();
                if memo.len() == RETRAINED_KEPT {
                    memo.pop_front();
                }
                memo.push_back((key, cell.clone()));
                cell
            }
        }
    };
    cell.get_or_init(|| retrain(subject, k, true));
    cell
}

/// Runs a closed-loop job: objectives `[class code, E_A, E_B, distance]`, the whole result as
/// diagnostics. An invalid spec is a recorded failure with the worst values, not unsupported:
/// it is a property of the job, and every worker would answer the same.
fn closed_loop(subject: &EncodedSubject, spec_json: &str, start: Instant) -> JobResult {
    let spec: ClosedLoopSpec = match serde_json::from_str(spec_json) {
        Ok(s) => s,
        Err(e) => return unsupported(format!("unreadable closed-loop spec: {e}"), start),
    };
    CLOSED_LOOP.with(|cell| {
        let mut guard = cell.borrow_mut();
        let (scratch, cached) = &mut *guard;
        if !matches!(cached, Some((id, _)) if *id == subject.id) {
            match Subject::decode(&subject.bytes) {
                Ok(s) => *cached = Some((subject.id, s)),
                Err(e) => return unsupported(format!("unreadable subject: {e}"), start),
            }
        }
        let decoded = &cached.as_ref().expect("decoded above").1;
        let outcome = match spec.retrain {
            Some(k) if spec.validate_for(decoded.bounds()).is_ok() => {
                let shared = retrained(subject.id, decoded, k);
                let retrained = shared.get().expect("initialised by retrained()");
                run_closed_loop_retrained(retrained, &spec, scratch)
            }
            _ => run_closed_loop(decoded, &spec, scratch),
        };
        match outcome {
            Ok(result) => JobResult {
                objectives: result.objectives().to_vec(),
                failure: result
                    .diverged
                    .as_ref()
                    .map(|d| format!("closed loop diverged at step {}: {}", d.step, d.reason)),
                duration_s: start.elapsed().as_secs_f64(),
                diagnostics_json: serde_json::to_string(&result).unwrap_or_default(),
                unsupported: false,
            },
            Err(e) => JobResult {
                objectives: ClosedLoopResult::INVALID_JOB_OBJECTIVES.to_vec(),
                failure: Some(format!("invalid closed-loop job: {e}")),
                duration_s: start.elapsed().as_secs_f64(),
                diagnostics_json: String::new(),
                unsupported: false,
            },
        }
    })
}

fn unsupported(reason: String, start: Instant) -> JobResult {
    JobResult {
        objectives: Vec::new(),
        failure: Some(reason),
        duration_s: start.elapsed().as_secs_f64(),
        diagnostics_json: String::new(),
        unsupported: true,
    }
}

/// Evaluates `job` on the calling thread (call it from a blocking thread, never from the
/// async runtime). The same job gives the same objective bits on the same binary.
pub fn execute(job: &Job) -> JobResult {
    let start = Instant::now();
    match job {
        Job::TestProblem {
            problem,
            n_obj,
            genes,
            cost_ms,
        } => {
            let Some(p) = mfprc_nsga2::problems::problem(problem, *n_obj) else {
                return unsupported(format!("unknown test problem {problem:?}/{n_obj:?}"), start);
            };
            if !p.bounds().contains(genes) {
                return unsupported(
                    format!("{} genes outside the bounds of {problem}", genes.len()),
                    start,
                );
            }
            if *cost_ms > 0 {
                std::thread::sleep(Duration::from_millis(*cost_ms as u64));
            }
            JobResult {
                objectives: p.evaluate(genes),
                failure: None,
                duration_s: start.elapsed().as_secs_f64(),
                diagnostics_json: String::new(),
                unsupported: false,
            }
        }
        Job::ClosedLoop { subject, spec_json } => closed_loop(subject, spec_json, start),
        Job::Mfprc { genes, config_json } => EVALUATOR.with(|cell| {
            let mut guard = cell.borrow_mut();
            let (evaluator, cached) = &mut *guard;
            let fresh = !matches!(cached, Some((text, _)) if **text == **config_json);
            if fresh {
                match serde_json::from_str::<EvalConfig>(config_json) {
                    Ok(config) => *cached = Some((config_json.clone(), config)),
                    Err(e) => {
                        return unsupported(format!("unreadable evaluation config: {e}"), start);
                    }
                }
            }
            let config = &cached.as_ref().expect("parsed above").1;
            if let Some(plan) = &config.plan {
                // A malformed plan is the job's own failure (named in it), not this worker's.
                let evaluation = evaluator.evaluate_plan(plan, genes, config, &mut ());
                let failure = (!evaluation.failures.is_empty()).then(|| {
                    let all: Vec<String> = evaluation
                        .failures
                        .iter()
                        .map(ToString::to_string)
                        .collect();
                    all.join("; ")
                });
                return JobResult {
                    objectives: evaluation.fitness.to_array().to_vec(),
                    failure,
                    duration_s: start.elapsed().as_secs_f64(),
                    diagnostics_json: serde_json::to_string(&evaluation).unwrap_or_default(),
                    unsupported: false,
                };
            }
            let Ok(genes16) = <[f64; GENE_COUNT]>::try_from(genes.as_slice()) else {
                return unsupported(
                    format!(
                        "an MF-PRC phenotype has {GENE_COUNT} genes, got {}",
                        genes.len()
                    ),
                    start,
                );
            };
            let phenotype = Phenotype::from_genes(&genes16);
            let evaluation = evaluator.evaluate(&phenotype, config, &mut ());
            let failure = (!evaluation.failures.is_empty()).then(|| {
                serde_json::to_string(&evaluation.failures)
                    .unwrap_or_else(|_| format!("{:?}", evaluation.failures))
            });
            JobResult {
                objectives: evaluation.fitness.to_array().to_vec(),
                failure,
                duration_s: start.elapsed().as_secs_f64(),
                diagnostics_json: serde_json::to_string(&evaluation).unwrap_or_default(),
                unsupported: false,
            }
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn test_problem_matches_the_library() {
        let p = mfprc_nsga2::problems::problem("zdt1", None).unwrap();
        let genes = vec![0.3; 30];
        let r = execute(&Job::TestProblem {
            problem: "zdt1".into(),
            n_obj: None,
            genes: genes.clone(),
            cost_ms: 0,
        });
        assert!(!r.unsupported);
        assert_eq!(r.objectives, p.evaluate(&genes));
    }

    #[test]
    fn bad_jobs_are_unsupported() {
        let r = execute(&Job::TestProblem {
            problem: "nope".into(),
            n_obj: None,
            genes: vec![],
            cost_ms: 0,
        });
        assert!(r.unsupported);
        let r = execute(&Job::Mfprc {
            genes: vec![0.5; 3],
            config_json: Arc::from("{}"),
        });
        assert!(r.unsupported);
        let r = execute(&Job::Mfprc {
            genes: Phenotype::table2().to_genes().to_vec(),
            config_json: Arc::from("{not json"),
        });
        assert!(r.unsupported);
    }

    #[test]
    fn a_plan_job_runs_the_plan_and_a_malformed_plan_is_its_recorded_failure() {
        use mfprc_reservoir::plan::{Start, TrainingPlan};
        let plan = TrainingPlan::from_toml_str(
            "version = 1\n[[targets]]\nname = \"A\"\n[[train]]\nname = \"A\"\n\
             target = \"A\"\nface = 4\n[[closed_loop]]\nname = \"A\"\nafter = \"A\"\n\
             expect = \"A\"\n",
        )
        .unwrap();
        let config = EvalConfig {
            plan: Some(plan.clone()),
            ..EvalConfig::quick(300)
        };
        // One free target: Table 1's d_A, its genes grouped by kind.
        let all = Phenotype::table2().to_genes();
        let genes: Vec<f64> = [0, 1, 4, 5, 8, 9, 12, 13].map(|i| all[i]).to_vec();
        let job = |config: &EvalConfig| Job::Mfprc {
            genes: genes.clone(),
            config_json: Arc::from(serde_json::to_string(config).unwrap()),
        };
        let r = execute(&job(&config));
        let direct = Evaluator::new().evaluate_plan(&plan, &genes, &config, &mut ());
        assert!(!r.unsupported, "{:?}", r.failure);
        assert_eq!(r.objectives, direct.fitness.to_array().to_vec());
        assert_eq!(r.diagnostics_json, serde_json::to_string(&direct).unwrap());
        let mut bad = config.clone();
        if let Some(p) = &mut bad.plan {
            p.train[0].start = Start::Rest { face: Some(30) };
        }
        let r = execute(&job(&bad));
        assert!(!r.unsupported);
        assert_eq!(
            r.objectives,
            mfprc_reservoir::Fitness::WORST.to_array().to_vec()
        );
        let failure = r.failure.unwrap();
        assert!(failure.contains("train[0].face"), "{failure}");
    }

    #[test]
    fn a_region_pair_shares_its_training_and_gives_the_jobs_own_bits() {
        let config = EvalConfig::quick(300);
        let subject = Subject::train(
            "table2",
            &Phenotype::table2(),
            &config,
            &mut Evaluator::new(),
            &mut (),
        )
        .unwrap();
        let encoded = Arc::new(EncodedSubject::new(subject.encode()));
        let k = Stiffness {
            passive: 360.0,
            actuator: 390.0,
        };
        let spec = |target| ClosedLoopSpec {
            initial: mfprc_attractor::InitialCondition::Trained { target },
            steps: 400,
            retrain: Some(k),
            ..ClosedLoopSpec::default()
        };
        let decoded = Subject::decode(&encoded.bytes).unwrap();
        // Two threads at once, as an embedded worker runs a pair: both take one training.
        let results: Vec<JobResult> = std::thread::scope(|scope| {
            let jobs: Vec<_> = [mfprc_reservoir::TargetId::A, mfprc_reservoir::TargetId::B]
                .map(|target| {
                    let job = Job::ClosedLoop {
                        subject: encoded.clone(),
                        spec_json: Arc::from(serde_json::to_string(&spec(target)).unwrap()),
                    };
                    scope.spawn(move || execute(&job))
                })
                .into();
            jobs.into_iter().map(|h| h.join().unwrap()).collect()
        });
        for (r, target) in results
            .iter()
            .zip([mfprc_reservoir::TargetId::A, mfprc_reservoir::TargetId::B])
        {
            // The same bits as a job that trains on its own.
            let alone = run_closed_loop(&decoded, &spec(target), &mut ClosedLoopScratch::default())
                .unwrap();
            assert_eq!(r.diagnostics_json, serde_json::to_string(&alone).unwrap());
            assert_eq!(r.objectives, alone.objectives().to_vec());
        }
        let memo = RETRAINED.lock().unwrap();
        let held = memo
            .iter()
            .filter(|((id, p, a), _)| {
                *id == encoded.id && *p == k.passive.to_bits() && *a == k.actuator.to_bits()
            })
            .count();
        assert_eq!(held, 1, "one training for the pair");
    }
}
