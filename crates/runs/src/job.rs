//! Jobs (what a worker evaluates), their results, and the result-cache key.

use std::sync::Arc;

use sha2::{Digest, Sha256};

use crate::encoded_subject::EncodedSubject;
use crate::spec::{EvaluationSpec, RunSpec};

/// Identifies the evaluation code: a fingerprint of the sources of the robot, the reservoir
/// pipeline and the test problems, and of Cargo.lock, taken at build time. It is part of
/// every result-cache key (results of different code are never reused), and a coordinator
/// refuses workers built from other evaluation code (their numbers could differ).
pub const EVALUATOR_ID: &str = concat!(
    "mfprc-evaluator/",
    env!("CARGO_PKG_VERSION"),
    "/",
    env!("MFPRC_EVALUATOR_FINGERPRINT")
);

/// One unit of work.
#[derive(Clone, Debug, PartialEq)]
pub enum Job {
    /// `mfprc_reservoir::evaluate` of the phenotype `genes` under the config in
    /// `config_json` (an `EvalConfig` as JSON).
    Mfprc {
        genes: Vec<f64>,
        config_json: Arc<str>,
    },
    /// A closed loop of a trained subject (`mfprc_attractor::run_closed_loop`) under the
    /// `mfprc_attractor::ClosedLoopSpec` in `spec_json`.
    ClosedLoop {
        subject: Arc<EncodedSubject>,
        spec_json: Arc<str>,
    },
    /// A test problem from `mfprc_nsga2::problems`, taking `cost_ms` of wall time.
    TestProblem {
        problem: String,
        n_obj: Option<usize>,
        genes: Vec<f64>,
        cost_ms: u32,
    },
}

impl Job {
    /// The genes being evaluated.
    pub fn genes(&self) -> &[f64] {
        match self {
            Job::Mfprc { genes, .. } | Job::TestProblem { genes, .. } => genes,
            Job::ClosedLoop { .. } => &[],
        }
    }

    /// The result-cache key of a closed-loop job: SHA-256 of the evaluator id, the subject's
    /// id and the job spec. (Evaluations get theirs from [`JobTemplate::cache_key`].)
    pub fn closed_loop_key(subject: &EncodedSubject, spec_json: &str) -> CacheKey {
        let mut h = Sha256::new();
        h.update(EVALUATOR_ID.as_bytes());
        h.update(b"\0closed_loop\0");
        h.update(subject.id.0);
        h.update(spec_json.as_bytes());
        CacheKey(h.finalize().into())
    }

    /// A short kind name for logs.
    pub fn kind(&self) -> &'static str {
        match self {
            Job::Mfprc { .. } => "mfprc",
            Job::ClosedLoop { .. } => "closed_loop",
            Job::TestProblem { .. } => "test_problem",
        }
    }
}

/// How a run's candidates become jobs: the evaluation part of a [`RunSpec`], ready to use.
#[derive(Clone, Debug)]
pub struct JobTemplate {
    evaluation: EvaluationTemplate,
    /// SHA-256 state after hashing the evaluator id and the evaluation spec.
    hasher: Sha256,
    n_objectives: usize,
}

#[derive(Clone, Debug)]
enum EvaluationTemplate {
    Mfprc {
        config_json: Arc<str>,
    },
    TestProblem {
        problem: String,
        n_obj: Option<usize>,
        cost_ms: u32,
    },
}

impl JobTemplate {
    /// The template of a (valid) run spec.
    pub fn new(spec: &RunSpec) -> JobTemplate {
        let evaluation = match &spec.evaluation {
            EvaluationSpec::Mfprc(config) => EvaluationTemplate::Mfprc {
                config_json: serde_json::to_string(config)
                    .expect("an eval config always serialises")
                    .into(),
            },
            EvaluationSpec::TestProblem(tp) => EvaluationTemplate::TestProblem {
                problem: tp.problem.to_ascii_lowercase(),
                n_obj: tp.n_obj,
                cost_ms: tp.cost_ms,
            },
        };
        let mut hasher = Sha256::new();
        hasher.update(EVALUATOR_ID.as_bytes());
        hasher.update([0]);
        match &evaluation {
            EvaluationTemplate::Mfprc { config_json } => {
                hasher.update(b"mfprc\0");
                hasher.update(config_json.as_bytes());
            }
            EvaluationTemplate::TestProblem { problem, n_obj, .. } => {
                // The cost changes how long an evaluation takes, not its result.
                hasher.update(b"test_problem\0");
                hasher.update(problem.as_bytes());
                hasher.update([0]);
                hasher.update(n_obj.map_or(0u64, |m| m as u64 + 1).to_le_bytes());
            }
        }
        hasher.update([0]);
        JobTemplate {
            evaluation,
            hasher,
            n_objectives: spec.n_objectives(),
        }
    }

    /// The job evaluating `genes`.
    pub fn job(&self, genes: &[f64]) -> Job {
        match &self.evaluation {
            EvaluationTemplate::Mfprc { config_json } => Job::Mfprc {
                genes: genes.to_vec(),
                config_json: config_json.clone(),
            },
            EvaluationTemplate::TestProblem {
                problem,
                n_obj,
                cost_ms,
            } => Job::TestProblem {
                problem: problem.clone(),
                n_obj: *n_obj,
                genes: genes.to_vec(),
                cost_ms: *cost_ms,
            },
        }
    }

    /// The cache key of evaluating `genes`: SHA-256 of the evaluator id, the evaluation
    /// config and the genes' bit patterns. Equal keys mean equal results.
    pub fn cache_key(&self, genes: &[f64]) -> CacheKey {
        let mut h = self.hasher.clone();
        h.update((genes.len() as u64).to_le_bytes());
        for g in genes {
            // -0.0 and 0.0 may evaluate differently; the exact bits are the key.
            h.update(g.to_bits().to_le_bytes());
        }
        CacheKey(h.finalize().into())
    }

    /// Objectives an evaluation returns.
    pub fn n_objectives(&self) -> usize {
        self.n_objectives
    }
}

/// Key of the result cache (see [`JobTemplate::cache_key`]).
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct CacheKey(pub [u8; 32]);

impl std::fmt::Debug for CacheKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "CacheKey(")?;
        for b in &self.0[..8] {
            write!(f, "{b:02x}")?;
        }
        write!(f, "..)")
    }
}

/// What a worker returns for a job.
#[derive(Clone, Debug, PartialEq)]
pub struct JobResult {
    /// The objective vector (finite, one value per objective).
    pub objectives: Vec<f64>,
    /// A recorded failure of the evaluation (the objectives then hold worst-case values).
    pub failure: Option<String>,
    /// Wall time spent, seconds.
    pub duration_s: f64,
    /// Kind-specific diagnostics as JSON, possibly empty.
    pub diagnostics_json: String,
    /// The job could not be run at all by this worker.
    pub unsupported: bool,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cache_keys_separate_configs_and_genes() {
        let a = RunSpec::default();
        let mut b = RunSpec::default();
        if let EvaluationSpec::Mfprc(c) = &mut b.evaluation {
            c.open_loop_steps = 300;
        }
        let (ta, tb) = (JobTemplate::new(&a), JobTemplate::new(&b));
        let genes = vec![0.5; 16];
        assert_eq!(ta.cache_key(&genes), ta.cache_key(&genes.clone()));
        assert_ne!(ta.cache_key(&genes), tb.cache_key(&genes));
        let mut other = genes.clone();
        other[3] = f64::from_bits(other[3].to_bits() + 1);
        assert_ne!(ta.cache_key(&genes), ta.cache_key(&other));
        // A seed or population change does not change what an evaluation means.
        let mut c = a.clone();
        c.seed = 99;
        assert_eq!(JobTemplate::new(&c).cache_key(&genes), ta.cache_key(&genes));
    }
}
