//! Running one job: blocking, deterministic, never panicking on bad input (a job this
//! worker cannot run comes back `unsupported`).

use std::cell::RefCell;
use std::sync::Arc;
use std::time::{Duration, Instant};

use mfprc_proto::{Job, JobResult};
use mfprc_reservoir::{EvalConfig, Evaluator, GENE_COUNT, Phenotype};

/// A thread's evaluator and the last evaluation config it parsed (with its JSON).
type ThreadEvaluator = (Evaluator, Option<(Arc<str>, EvalConfig)>);

thread_local! {
    /// Each blocking thread keeps an evaluator (its resting-state cache saves about 7 000
    /// physics steps per evaluation) and the last evaluation config it parsed.
    static EVALUATOR: RefCell<ThreadEvaluator> =
        RefCell::new((Evaluator::new(), None));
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
        Job::Mfprc { genes, config_json } => {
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
            EVALUATOR.with(|cell| {
                let mut guard = cell.borrow_mut();
                let (evaluator, cached) = &mut *guard;
                let fresh = !matches!(cached, Some((text, _)) if **text == **config_json);
                if fresh {
                    match serde_json::from_str::<EvalConfig>(config_json) {
                        Ok(config) => *cached = Some((config_json.clone(), config)),
                        Err(e) => {
                            return unsupported(
                                format!("unreadable evaluation config: {e}"),
                                start,
                            );
                        }
                    }
                }
                let config = &cached.as_ref().expect("parsed above").1;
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
            })
        }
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
}
