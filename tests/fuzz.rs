//! Fuzzing on stable Rust: proptest generators for what mfprc accepts from outside, each run
//! against the real entry point, asserting no panic, no hang and no allocation beyond a
//! stated bound per case.
//!
//! Targets: run specs and study specs (`RunPlan::from_submission`, then the stored form and a
//! study's job list), robot files (`RobotSpec::from_toml_str`, then building the body),
//! robot files with a `[structure]` (`parse_robot_file`, then form-finding),
//! subject bytes (`Subject::decode`), every request the coordinator's two gRPC services
//! accept (handled by an in-process driver on an in-memory store), and every answer a worker
//! takes from a coordinator (its job conversion, subject check and job execution). Inputs
//! are mutations of valid seeds (values swapped for any TOML value, keys dropped or added,
//! bytes flipped or cut), raw bytes, and free-form text.
//!
//! Cases per target: `MFPRC_FUZZ_CASES` (10 000 by default, what CI runs). The documented
//! campaign (docs/cluster.md, "Fuzzing") runs 1 000 000:
//! `MFPRC_FUZZ_CASES=1000000 cargo test --release -p mfprc-cli --test fuzz -- --nocapture --test-threads 1`.
//! Every crash found became a regression test at the end of this file.

use std::cell::{Cell, RefCell};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use mfprc_attractor::Subject;
use mfprc_reservoir::{EvalConfig, Evaluator, Phenotype};
use mfprc_runs::{RunPlan, SubjectId};
use mfprc_tensegrity::{Face, Robot, RobotSpec};
use peak_alloc::PeakAlloc;
use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestRunner};
use toml::Value;

#[global_allocator]
static ALLOCATOR: PeakAlloc = PeakAlloc;

/// The targets share the allocator's peak counter, so they run one at a time.
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// The most a single case may allocate beyond what was live before it. Parsing, decoding
/// and validating take far less (the figures are printed); a study's job list is bounded by
/// `MAX_STUDY_JOBS`, an evolution's population by the spec's limits.
const CASE_ALLOCATION_BOUND: usize = 256 << 20;

/// The longest a single case may take before it counts as a hang (a whole case, an
/// in-process coordinator round trip included; nothing legitimate comes near it).
const CASE_TIME_BOUND: Duration = Duration::from_secs(10);

fn cases() -> u32 {
    std::env::var("MFPRC_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(10_000)
}

/// Runs `cases()` cases of `strategy` through `check`, each bounded in allocation and time,
/// and prints the figures.
fn fuzz<S: Strategy>(name: &str, strategy: S, check: impl FnMut(S::Value))
where
    S::Value: std::fmt::Debug,
{
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let config = Config {
        cases: cases(),
        failure_persistence: None,
        ..Config::default()
    };
    let mut runner = TestRunner::new_with_rng(
        config,
        proptest::test_runner::TestRng::deterministic_rng(
            proptest::test_runner::RngAlgorithm::ChaCha,
        ),
    );
    let (peak, slowest, started) = (Cell::new(0usize), Cell::new(Duration::ZERO), Instant::now());
    let check = RefCell::new(check);
    let result = runner.run(&strategy, |value| {
        let live = ALLOCATOR.current_usage();
        ALLOCATOR.reset_peak_usage();
        let t = Instant::now();
        (check.borrow_mut())(value);
        let took = t.elapsed();
        let grew = ALLOCATOR.peak_usage().saturating_sub(live);
        peak.set(peak.get().max(grew));
        slowest.set(slowest.get().max(took));
        if grew > CASE_ALLOCATION_BOUND {
            return Err(TestCaseError::fail(format!("allocated {grew} bytes")));
        }
        if took > CASE_TIME_BOUND {
            return Err(TestCaseError::fail(format!("took {took:?}")));
        }
        Ok(())
    });
    eprintln!(
        "fuzz {name}: {} cases in {:.1?}, at most {:.2} MiB allocated and {:.1?} taken by one case",
        cases(),
        started.elapsed(),
        peak.get() as f64 / (1 << 20) as f64,
        slowest.get()
    );
    if let Err(e) = result {
        panic!("fuzz {name}: {e}");
    }
}

/// Any TOML value, the awkward ones (NaN, infinities, extremes, empty, nested) often.
fn toml_value() -> impl Strategy<Value = Value> {
    let leaf = prop_oneof![
        any::<i64>().prop_map(Value::Integer),
        prop::sample::select(vec![
            0i64,
            1,
            -1,
            2,
            3,
            4,
            7,
            20,
            100,
            4096,
            100_000,
            10_000_000,
            i64::MAX,
            i64::MIN
        ])
        .prop_map(Value::Integer),
        any::<f64>().prop_map(Value::Float),
        prop::sample::select(vec![
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            -0.0,
            0.5,
            1e300,
            5e-324,
            -1.0
        ])
        .prop_map(Value::Float),
        any::<bool>().prop_map(Value::Boolean),
        "[a-z_0-9]{0,12}".prop_map(Value::String),
        any::<String>().prop_map(Value::String),
    ];
    leaf.prop_recursive(3, 24, 5, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..6).prop_map(Value::Array),
            prop::collection::btree_map("[a-z_]{1,10}", inner, 0..4)
                .prop_map(|m| Value::Table(m.into_iter().collect())),
        ]
    })
}

/// What is done to a seed document.
#[derive(Clone, Debug)]
enum Mutation {
    /// The value at the n-th key path (of those there are, modulo) becomes this one.
    Replace(usize, Value),
    Remove(usize),
    /// A key the schema does not have, beside the n-th path.
    Add(usize, String, Value),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        4 => (any::<usize>(), toml_value()).prop_map(|(i, v)| Mutation::Replace(i, v)),
        1 => any::<usize>().prop_map(Mutation::Remove),
        1 => (any::<usize>(), "[a-z_]{1,12}", toml_value()).prop_map(|(i, k, v)| Mutation::Add(i, k, v)),
    ]
}

/// Every key path of a table, depth first.
fn paths(table: &toml::Table, prefix: &[String], out: &mut Vec<Vec<String>>) {
    for (k, v) in table {
        let mut path = prefix.to_vec();
        path.push(k.clone());
        out.push(path.clone());
        if let Value::Table(t) = v {
            paths(t, &path, out);
        }
    }
}

fn parent<'a>(table: &'a mut toml::Table, path: &[String]) -> Option<&'a mut toml::Table> {
    let mut t = table;
    for k in &path[..path.len() - 1] {
        t = t.get_mut(k)?.as_table_mut()?;
    }
    Some(t)
}

fn mutate(seed: &str, mutations: &[Mutation]) -> String {
    let mut table: toml::Table = seed.parse().expect("seeds are TOML");
    for m in mutations {
        let mut all = Vec::new();
        paths(&table, &[], &mut all);
        if all.is_empty() {
            break;
        }
        let (Mutation::Replace(i, _) | Mutation::Remove(i) | Mutation::Add(i, _, _)) = m;
        let path = &all[i % all.len()];
        let Some(t) = parent(&mut table, path) else {
            continue;
        };
        let key = path.last().expect("a path has a key");
        match m {
            Mutation::Replace(_, v) => {
                t.insert(key.clone(), v.clone());
            }
            Mutation::Remove(_) => {
                t.remove(key);
            }
            Mutation::Add(_, k, v) => {
                t.insert(k.clone(), v.clone());
            }
        }
    }
    toml::to_string(&table).unwrap_or_default()
}

/// A text input: a seed mutated as a document, a seed with bytes changed, or any text.
fn text_input(seeds: Vec<String>) -> impl Strategy<Value = String> {
    let documents = seeds.clone();
    let texts = seeds.clone();
    prop_oneof![
        // The seeds as they are: the accepting paths (a stored run, a repeated key) get cases.
        1 => prop::sample::select(seeds),
        6 => (prop::sample::select(documents), prop::collection::vec(mutation(), 1..4))
            .prop_map(|(seed, ms)| mutate(&seed, &ms)),
        2 => (prop::sample::select(texts), prop::collection::vec((any::<usize>(), any::<char>(), 0u8..3), 1..6))
            .prop_map(|(seed, edits)| {
                let mut chars: Vec<char> = seed.chars().collect();
                for (at, c, how) in edits {
                    let i = at % (chars.len() + 1);
                    match how {
                        0 => chars.insert(i, c),
                        1 if i < chars.len() => { chars.remove(i); }
                        _ => chars.truncate(i),
                    }
                }
                chars.into_iter().collect()
            }),
        1 => any::<String>(),
    ]
}

/// Bytes: a seed with bytes flipped, cut, extended or its varints enlarged, or any bytes.
fn bytes_input(seed: Vec<u8>) -> impl Strategy<Value = Vec<u8>> {
    let edits = prop::collection::vec((any::<usize>(), any::<u8>(), 0u8..4), 1..8);
    prop_oneof![
        6 => edits.prop_map(move |edits| {
            let mut b = seed.clone();
            for (at, byte, how) in edits {
                let i = at % (b.len() + 1);
                match how {
                    0 if i < b.len() => b[i] = byte,
                    1 => b.truncate(i),
                    // A bincode varint marker: a length that claims up to 2^64.
                    2 if i < b.len() => b[i] = 251 + byte % 5,
                    _ => b.insert(i, byte),
                }
            }
            b
        }),
        1 => prop::collection::vec(any::<u8>(), 0..256),
    ]
}

fn test_problem_seed() -> String {
    "name = \"t\"\nseed = 1\n[evolution]\npopulation_size = 8\ngenerations = 2\n\
     [evaluation]\nkind = \"test_problem\"\nproblem = \"dtlz2\"\ncost_ms = 0\n"
        .into()
}

fn evolution_seeds() -> Vec<String> {
    let default = toml::to_string(&mfprc_runs::RunSpec::default()).expect("the default spec");
    vec![test_problem_seed(), default]
}

const STUDY_KINDS: &[&str] = &[
    "persistence",
    "faces",
    "basin",
    "switch",
    "stiffness",
    "bifurcation",
    "region",
    "touch",
    "spectra",
    "sweep",
    "stability",
    "continuation",
    "shock",
    "lyapunov",
];

fn study_seeds(subject: &SubjectId) -> Vec<String> {
    STUDY_KINDS
        .iter()
        .map(|kind| {
            format!(
                "name = \"s\"\nsubject = \"{}\"\n[study]\nkind = \"{kind}\"\nsteps = 100\n",
                subject.to_hex()
            )
        })
        .collect()
}

/// A real subject (Table 2's pair trained on short loops), made once.
fn subject_bytes() -> &'static [u8] {
    static BYTES: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
    BYTES.get_or_init(|| {
        let config = EvalConfig::quick(600);
        Subject::train(
            "table2",
            &Phenotype::table2(),
            &config,
            &mut Evaluator::new(),
            &mut (),
        )
        .expect("Table 2 trains")
        .encode()
    })
}

/// Checks a submission as the coordinator does before storing it.
fn check_submission(text: &str, subject: &[u8]) {
    if let Ok(plan) = RunPlan::from_submission(text, subject) {
        let stored = plan.to_json();
        let again = RunPlan::from_json(&stored).expect("a stored plan reads back");
        assert_eq!(again.to_json(), stored, "the stored form is lossless");
        if let RunPlan::Study(run) = &plan {
            assert!(run.jobs().len() <= mfprc_runs::MAX_STUDY_JOBS);
        }
    }
}

#[test]
fn run_specs() {
    fuzz("run specs", text_input(evolution_seeds()), |text| {
        check_submission(&text, &[]);
    });
}

#[test]
fn study_specs() {
    let bytes = subject_bytes();
    let id = SubjectId::of(bytes);
    let subjects = prop_oneof![
        8 => Just(bytes.to_vec()),
        1 => bytes_input(bytes.to_vec()),
        1 => Just(Vec::new()),
    ];
    fuzz(
        "study specs",
        (text_input(study_seeds(&id)), subjects),
        |(text, subject)| check_submission(&text, &subject),
    );
}

#[test]
fn robot_files() {
    let seeds = vec![mfprc_tensegrity::DEFAULT_ROBOT_TOML.to_string()];
    fuzz("robot files", text_input(seeds), |text| {
        if let Ok(spec) = RobotSpec::from_toml_str(&text) {
            // A spec that validates is built: a body without an equilibrium is an error, not a
            // panic (no step is taken: that is the physics' cost).
            if spec.validate().is_ok() {
                let _ = Robot::placed(&spec, Face::from_label(1).expect("face 1"), 0.05);
            }
        }
    });
}

#[test]
fn structure_files() {
    use mfprc_tensegrity::structure::form_finding::{FormFinding, find_form};
    use mfprc_tensegrity::structure::{MemberDefaults, parse_robot_file};
    let seeds = vec![
        include_str!("../robots/prism3.toml").to_string(),
        include_str!("../robots/prism4.toml").to_string(),
    ];
    fuzz("structure files", text_input(seeds), |text| {
        // What checks out is form-found (on a short budget: the descent's cost is not what is
        // tested; the hull and the stability check on what it reaches are): an answer or a
        // refusal, never a panic.
        if let Ok((spec, Some(structure))) = parse_robot_file(&text) {
            let settings = FormFinding {
                max_iterations: 2_000,
                starts: 1,
                ..FormFinding::default()
            };
            let _ = find_form(&structure, &MemberDefaults::of(&spec), &settings);
        }
    });
}

#[test]
fn subject_bytes_decode() {
    let bytes = subject_bytes().to_vec();
    fuzz("subject bytes", bytes_input(bytes), |b| {
        if let Ok(subject) = Subject::decode(&b) {
            // What decodes is a subject: it encodes, and its encoding decodes.
            Subject::decode(&subject.encode()).expect("a decoded subject round-trips");
        }
    });
}

#[path = "fuzz/messages.rs"]
mod messages;

#[test]
fn coordinator_requests() {
    messages::coordinator_requests(subject_bytes());
}

#[test]
fn worker_answers() {
    messages::worker_answers(subject_bytes());
}

/// Crashes the fuzzing found, kept as regression tests.
mod regressions {
    use super::*;

    /// The allocation peak of `f`, beyond what was live before it.
    fn peak_of(f: impl FnOnce()) -> usize {
        let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
        let live = ALLOCATOR.current_usage();
        ALLOCATOR.reset_peak_usage();
        f();
        ALLOCATOR.peak_usage().saturating_sub(live)
    }

    /// Subject bytes whose first string claims 2^40 bytes: bincode allocated the claimed
    /// length before reading it (4 GiB in the fuzzing); the decode limit refuses it first.
    #[test]
    fn a_forged_length_in_subject_bytes_allocates_nothing() {
        let mut bytes = vec![1u8, 253];
        bytes.extend((1u64 << 40).to_le_bytes());
        bytes.extend([b'x'; 64]);
        let peak = peak_of(|| {
            let err = Subject::decode(&bytes).unwrap_err().to_string();
            assert!(err.contains("imit"), "{err}");
        });
        assert!(peak < 1 << 20, "{peak} bytes");
    }

    /// A test problem with 2^32 - 1 objectives: the worker built the problem (and its bounds,
    /// 32 GiB) before checking the genes, and aborted; it is now refused as unsupported.
    #[test]
    fn a_test_problem_with_a_forged_objective_count_is_unsupported() {
        let job = mfprc_runs::Job::TestProblem {
            problem: "dtlz2".into(),
            n_obj: Some(u32::MAX as usize),
            genes: vec![0.5; 12],
            cost_ms: 0,
        };
        let peak = peak_of(|| {
            let result = mfprc_worker::execute(&job);
            assert!(result.unsupported, "{result:?}");
        });
        assert!(peak < 1 << 20, "{peak} bytes");
    }
}
