//! Training plans: the paper's plan gives `evaluate`'s bits; plans parse, round-trip and are
//! refused with the field named; a K = 3 plan with rest starts, overrides and a check that
//! expects nothing runs end to end; a label offset reaches the motors and is inherited.

use mfprc_reservoir::Evaluator;
use mfprc_reservoir::plan::{PlanFailure, PlanObserver, TrainingPlan};
use mfprc_reservoir::{
    AttractorClass, ClassAmong, Clipping, EvalConfig, Phenotype, RECONSTRUCTION_ERROR_CAP, evaluate,
};
use mfprc_tensegrity::BodyObservation;

const STEPS: usize = 1200;

fn bits(values: [f64; 3]) -> [u64; 3] {
    values.map(f64::to_bits)
}

/// The paper's plan against `evaluate`: objectives, readout, and each closed loop's errors and
/// class, bit for bit.
fn paper_plan_matches(phenotype: &Phenotype, config: &EvalConfig) {
    let expected = evaluate(phenotype, config);
    let plan = TrainingPlan::paper();
    let got = Evaluator::new().evaluate_plan(&plan, &phenotype.to_genes(), config, &mut ());
    assert_eq!(
        bits(got.fitness.to_array()),
        bits(expected.fitness.to_array()),
        "{:?} vs {:?}",
        got.fitness,
        expected.fitness
    );
    let (Some(a), Some(b)) = (&got.readout, &expected.readout) else {
        panic!("both trained: {:?} / {:?}", got.failures, expected.failures);
    };
    assert_eq!(a.readout, b.readout);
    for (k, check) in got.checks.iter().enumerate() {
        let closed = expected.closed_loop[k].as_ref().expect("ran");
        assert_eq!(check.steps, closed.steps);
        assert_eq!(check.clipped, closed.clipped);
        assert_eq!(check.bottom_face, closed.bottom_face);
        assert_eq!(check.distance.to_bits(), closed.distance.to_bits());
        assert_eq!(check.early_stop, closed.early_stop);
        match (&check.classification, &closed.classification) {
            (Some(c), Some(e)) => {
                assert_eq!(c.errors[0], e.error_a);
                assert_eq!(c.errors[1], e.error_b);
                assert_eq!(c.output_range.to_bits(), e.output_range.to_bits());
                let class = match e.class {
                    AttractorClass::A => ClassAmong::Target { index: 0 },
                    AttractorClass::B => ClassAmong::Target { index: 1 },
                    AttractorClass::FixedPoint => ClassAmong::FixedPoint,
                    AttractorClass::Periodic => ClassAmong::Periodic,
                    AttractorClass::Other => ClassAmong::Other,
                };
                assert_eq!(c.class, class);
            }
            (None, None) => {}
            other => panic!("classified differently: {other:?}"),
        }
    }
    for (k, segment) in got.segments.iter().enumerate() {
        let open = expected.open_loop[k].as_ref().expect("ran");
        assert_eq!(segment.distance.to_bits(), open.distance.to_bits());
        assert_eq!(segment.bottom_face, open.bottom_face);
    }
}

#[test]
fn the_papers_plan_gives_evaluates_bits() {
    paper_plan_matches(&Phenotype::table2(), &EvalConfig::quick(STEPS));
    // A phenotype whose closed loops are rerun clipped after a divergence, and one clipped
    // throughout: the same reruns and the same bits.
    let mut wild = Phenotype::table2();
    wild.a = [0.3, 0.3, 0.3, 0.3];
    wild.omega = [120.0, 7.0, 110.0, 9.0];
    for clipping in [
        Clipping::AfterDivergence { min: 0.2, max: 2.0 },
        Clipping::Always { min: 0.5, max: 1.5 },
    ] {
        let config = EvalConfig {
            clipping,
            ..EvalConfig::quick(STEPS)
        };
        paper_plan_matches(&Phenotype::table2(), &config);
        paper_plan_matches(&wild, &config);
    }
}

#[test]
fn the_papers_plan_has_the_phenotypes_genome() {
    let plan = TrainingPlan::paper();
    let config = EvalConfig::default();
    assert_eq!(plan.gene_count(), 16);
    assert_eq!(
        plan.gene_bounds(&config.bounds),
        config.bounds.gene_bounds()
    );
    let p = Phenotype::table2();
    let targets = plan.targets_for(&p.to_genes(), &config.bounds).unwrap();
    assert_eq!(targets, mfprc_reservoir::Target::pair(&p).to_vec());
    let with_plan = EvalConfig {
        plan: Some(plan.clone()),
        ..EvalConfig::default()
    };
    assert_eq!(with_plan.gene_bounds(), config.gene_bounds());
    // A config without a plan keeps its JSON (and so its cache keys).
    let json = serde_json::to_string(&config).unwrap();
    assert!(!json.contains("plan"), "{json}");
    let back: EvalConfig =
        serde_json::from_str(&serde_json::to_string(&with_plan).unwrap()).unwrap();
    assert_eq!(back, with_plan);
}

const THREE: &str = r#"
# Three behaviours: A and B free, C fixed; C trained from rest on face 5 with stiffer tendons.
version = 1
locomotion = ["A"]

[[targets]]
name = "A"

[[targets]]
name = "B"

[[targets]]
name = "C"
a = [0.2, 0.15]
omega = [30.0, 30.0]
phi = [0.0, 1.57]
b = [0.7, 0.7]

[[train]]
name = "A"
target = "A"

[[train]]
name = "B"
target = "B"
face = 8
washout = 100

[[train]]
name = "C"
target = "C"
face = 5
k_pas = 400.0
steps = 900

[[train]]
name = "C-on"
target = "C"
after = "C"
k_act = 380
steps = 300

[[closed_loop]]
name = "A"
after = "A"
expect = "A"

[[closed_loop]]
name = "B"
after = "B"
expect = "B"

[[closed_loop]]
name = "C"
after = "C-on"
expect = "C"

[[closed_loop]]
name = "from-rest"
face = 3
gravity = 1.62
steps = 700
"#;

#[test]
fn a_three_target_plan_runs_end_to_end() {
    let plan = TrainingPlan::from_toml_str(THREE).unwrap();
    assert_eq!(plan.gene_count(), 16, "A and B free, C fixed");
    assert_eq!(
        TrainingPlan::from_toml_str(&plan.to_toml_string()).unwrap(),
        plan
    );
    let config = EvalConfig::quick(STEPS);
    let genes = Phenotype::table2().to_genes();
    let mut evaluator = Evaluator::new();
    let e = evaluator.evaluate_plan(&plan, &genes, &config, &mut ());
    assert!(e.failures.is_empty(), "{:?}", e.failures);
    assert_eq!(e.segments.len(), 4);
    assert_eq!(e.checks.len(), 4);
    assert_eq!(e.behavior_differences.len(), 3, "pairs AB, AC, BC");
    let [f1, f2, f3] = e.fitness.to_array();
    assert_eq!(
        f1.to_bits(),
        e.segments[0].distance.to_bits(),
        "F1 is A's distance alone"
    );
    let smallest = e
        .behavior_differences
        .iter()
        .map(|d| d.value)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(f2, smallest);
    let errors: Vec<f64> = e.checks[..3]
        .iter()
        .map(|c| {
            c.reconstruction
                .unwrap()
                .error
                .min(RECONSTRUCTION_ERROR_CAP)
        })
        .collect();
    assert_eq!(f3, -(errors.iter().sum::<f64>() * (2.0 / 3.0)));
    // Times: B starts at rest (step 0), C-on continues C's 900 steps, the rest check at 0.
    assert_eq!(e.segments[1].first_step, 0);
    assert_eq!(e.segments[1].steps, STEPS);
    assert_eq!(e.segments[3].first_step, 900);
    assert_eq!(e.checks[2].first_step, 1200);
    assert_eq!(e.checks[3].first_step, 0);
    assert_eq!(e.checks[3].steps, 700);
    assert_eq!(e.checks[3].expect, None);
    assert_eq!(e.checks[3].reconstruction, None);
    for c in &e.checks {
        let among = c.classification.as_ref().expect("classified");
        assert_eq!(among.errors.len(), 3);
        let names = ["A", "B", "C", "fixed point", "periodic", "other"];
        assert!(names.contains(&c.class.as_str()), "{}", c.class);
    }
    // The same bits again with a used evaluator (its resting cache), and with a fresh one.
    let again = evaluator.evaluate_plan(&plan, &genes, &config, &mut ());
    let fresh = Evaluator::new().evaluate_plan(&plan, &genes, &config, &mut ());
    let json = serde_json::to_string(&e).unwrap();
    assert_eq!(serde_json::to_string(&again).unwrap(), json);
    assert_eq!(serde_json::to_string(&fresh).unwrap(), json);
}

#[test]
fn genes_that_do_not_fit_the_plan_are_recorded_failures() {
    let plan = TrainingPlan::from_toml_str(THREE).unwrap();
    let config = EvalConfig::quick(STEPS);
    let e = Evaluator::new().evaluate_plan(&plan, &[0.5; 8], &config, &mut ());
    assert!(
        matches!(&e.failures[..], [PlanFailure::InvalidGenes { message }] if message.contains("need 16")),
        "{:?}",
        e.failures
    );
    let mut genes = Phenotype::table2().to_genes();
    genes[5] = 900.0; // omega_2: channel 2 of A.
    let e = Evaluator::new().evaluate_plan(&plan, &genes, &config, &mut ());
    let [PlanFailure::InvalidGenes { message }] = &e.failures[..] else {
        panic!("{:?}", e.failures)
    };
    assert!(message.contains("targets[0].omega[1]"), "{message}");
    assert!(message.contains("outside [6.2832, 125.6637]"), "{message}");
    assert_eq!(e.fitness, mfprc_reservoir::Fitness::WORST);
}

/// The test plan with a label input (B's segment and checks carry `command_offset`).
const LABELLED: &str = include_str!("../../../tests/support/labelled.toml");

/// Every motor command of training segment 1 and of checks 1 and 2.
#[derive(Default)]
struct Commands {
    segment: Vec<(u64, [f64; 2])>,
    check_outputs: Vec<(usize, [f64; 2], [f64; 2])>,
}

impl PlanObserver for Commands {
    fn segment_step(&mut self, segment: usize, step: u64, _: &BodyObservation, u: [f64; 2]) {
        if segment == 1 {
            self.segment.push((step, u));
        }
    }
    fn check_step(&mut self, check: usize, _: u64, _: &BodyObservation, y: [f64; 2], u: [f64; 2]) {
        self.check_outputs.push((check, y, u));
    }
}

#[test]
fn a_label_offset_reaches_the_motors_and_is_inherited() {
    let plan = TrainingPlan::from_toml_str(LABELLED).unwrap();
    assert_eq!(
        TrainingPlan::from_toml_str(&plan.to_toml_string()).unwrap(),
        plan
    );
    assert_eq!(plan.segment_command_offset(0), None);
    assert_eq!(plan.segment_command_offset(1), Some([0.1, 0.1]));
    assert_eq!(
        plan.inherited_command_offset(&plan.closed_loop[1].start),
        Some([0.1, 0.1]),
        "the check after B inherits B's label"
    );
    let config = EvalConfig {
        clipping: Clipping::Off,
        ..EvalConfig::quick(400)
    };
    let genes = Phenotype::table2().to_genes();
    let mut seen = Commands::default();
    let e = Evaluator::new().evaluate_plan(&plan, &genes, &config, &mut seen);
    assert!(e.failures.is_empty(), "{:?}", e.failures);
    // Training: u = d_B(t) + c.
    let targets = plan.targets_for(&genes, &config.bounds).unwrap();
    assert_eq!(seen.segment.len(), 400);
    for (t, u) in &seen.segment {
        let d = targets[1].at_step(*t as i64);
        assert_eq!(u, &[d[0] + 0.1, d[1] + 0.1], "step {t}");
    }
    // Closed loops: u = y + c where labelled (B, B-rest), u = y elsewhere (A, rest).
    for (check, y, u) in &seen.check_outputs {
        let want = match check {
            1 | 2 => [y[0] + 0.1, y[1] + 0.1],
            _ => *y,
        };
        assert_eq!(u, &want, "check {check}");
    }
    // The label changes B's data and so the readout and every loop; an unlabelled twin
    // differs, and a zero label is no label at all (the same bits).
    let unlabelled = |c: Option<[f64; 2]>| {
        let mut p = plan.clone();
        p.train[1].overrides.command_offset = c;
        p.closed_loop[2].overrides.command_offset = c;
        Evaluator::new().evaluate_plan(&p, &genes, &config, &mut ())
    };
    let none = unlabelled(None);
    assert_ne!(none.fitness.to_array(), e.fitness.to_array());
    assert_eq!(
        none.readout.as_ref().map(|r| r.readout.clone()),
        unlabelled(Some([0.0, 0.0])).readout.map(|r| r.readout)
    );
}

/// (plan text, the field its error must name, a word of the reason).
const MALFORMED: &[(&str, &str, &str)] = &[
    ("version = 1\n[[targets]\n", "plan", "TOML"),
    ("version = 2\n", "version", "version 1"),
    ("[[targets]]\nname = \"A\"\n", "version", "missing"),
    ("version = 1\ncolour = 3\n", "colour", "not a known key"),
    ("version = 1\n", "targets", "at least one"),
    (
        "version = 1\n[[targets]]\nname = \"A\"\nphase = 2\n",
        "targets[0].phase",
        "not a known key",
    ),
    ("version = 1\n[[targets]]\n", "targets[0].name", "missing"),
    (
        "version = 1\n[[targets]]\nname = \"\"\n",
        "targets[0].name",
        "letters",
    ),
    (
        "version = 1\n[[targets]]\nname = \"A\"\n[[targets]]\nname = \"A\"\n",
        "targets[1].name",
        "repeats",
    ),
    (
        "version = 1\n[[targets]]\nname = \"A\"\na = [0.1, 0.1]\n",
        "targets[0].omega",
        "missing",
    ),
    (
        "version = 1\n[[targets]]\nname = \"A\"\na = [0.1]\nomega = [1, 1]\nphi = [0, 0]\nb = [1, 1]\n",
        "targets[0].a",
        "two numbers",
    ),
    (
        "version = 1\n[[targets]]\nname = \"A\"\na = [nan, 0.1]\nomega = [1, 1]\nphi = [0, 0]\nb = [1, 1]\n",
        "targets[0].a[0]",
        "finite",
    ),
    (
        "version = 1\n[[targets]]\nname = \"A\"\n",
        "train",
        "at least one",
    ),
    (
        "version = 1\n[[targets]]\nname = \"A\"\n[[train]]\nname = \"s\"\ntarget = \"Z\"\n",
        "train[0].target",
        "no target",
    ),
    (
        "version = 1\n[[targets]]\nname = \"A\"\n[[train]]\nname = \"s\"\ntarget = \"A\"\nface = 21\n",
        "train[0].face",
        "1..=20",
    ),
    (
        "version = 1\n[[targets]]\nname = \"A\"\n[[train]]\nname = \"s\"\ntarget = \"A\"\nface = 0\n",
        "train[0].face",
        "1..=20",
    ),
    (
        "version = 1\n[[targets]]\nname = \"A\"\n[[train]]\nname = \"s\"\ntarget = \"A\"\nface = -2\n",
        "train[0].face",
        ">= 0",
    ),
    (
        "version = 1\n[[targets]]\nname = \"A\"\n[[train]]\nname = \"s\"\ntarget = \"A\"\nafter = \"s\"\n",
        "train[0].after",
        "not earlier",
    ),
    (
        "version = 1\n[[targets]]\nname = \"A\"\n[[train]]\nname = \"s\"\ntarget = \"A\"\nafter = \"t\"\n[[train]]\nname = \"t\"\ntarget = \"A\"\nafter = \"s\"\n",
        "train[0].after",
        "not earlier",
    ),
    (
        "version = 1\n[[targets]]\nname = \"A\"\n[[train]]\nname = \"s\"\ntarget = \"A\"\nafter = \"nope\"\n",
        "train[0].after",
        "no training segment",
    ),
    (
        "version = 1\n[[targets]]\nname = \"A\"\n[[train]]\nname = \"s\"\ntarget = \"A\"\nface = 2\nafter = \"s\"\n",
        "train[0].after",
        "both",
    ),
    (
        "version = 1\n[[targets]]\nname = \"A\"\n[[train]]\nname = \"s\"\ntarget = \"A\"\ngravity = nan\n",
        "train[0].gravity",
        "finite",
    ),
    (
        "version = 1\n[[targets]]\nname = \"A\"\n[[train]]\nname = \"s\"\ntarget = \"A\"\nk_pas = inf\n",
        "train[0].k_pas",
        "finite",
    ),
    (
        "version = 1\n[[targets]]\nname = \"A\"\n[[train]]\nname = \"s\"\ntarget = \"A\"\nk_act = -5\n",
        "train[0].k_act",
        "> 0",
    ),
    (
        "version = 1\n[[targets]]\nname = \"A\"\n[[train]]\nname = \"s\"\ntarget = \"A\"\nfriction = -0.1\n",
        "train[0].friction",
        ">= 0",
    ),
    (
        "version = 1\n[[targets]]\nname = \"A\"\n[[train]]\nname = \"s\"\ntarget = \"A\"\n[[train]]\nname = \"t\"\ntarget = \"A\"\nafter = \"s\"\ngravity = 1.62\n",
        "train[1].gravity",
        "live robot",
    ),
    (
        "version = 1\n[[targets]]\nname = \"A\"\n[[train]]\nname = \"s\"\ntarget = \"A\"\nsteps = 1\n",
        "train[0].steps",
        "2..=",
    ),
    (
        "version = 1\n[[targets]]\nname = \"A\"\n[[train]]\nname = \"s\"\ntarget = \"A\"\nsteps = \"many\"\n",
        "train[0].steps",
        "whole number",
    ),
    (
        "version = 1\n[[targets]]\nname = \"A\"\n[[train]]\nname = \"s\"\ntarget = \"A\"\nsteps = 100\nwashout = 99\n",
        "train[0].washout",
        "at least 2",
    ),
    (
        "version = 1\n[[targets]]\nname = \"A\"\n[[train]]\nname = \"s\"\ntarget = \"A\"\n[[train]]\nname = \"s\"\ntarget = \"A\"\n",
        "train[1].name",
        "repeats",
    ),
    (
        "version = 1\n[[targets]]\nname = \"A\"\n[[targets]]\nname = \"B\"\n[[train]]\nname = \"s\"\ntarget = \"A\"\n",
        "targets[1]",
        "no training segment",
    ),
    (
        "version = 1\n[[targets]]\nname = \"A\"\n[[train]]\nname = \"s\"\ntarget = \"A\"\n",
        "closed_loop",
        "at least one",
    ),
    (
        "version = 1\n[[targets]]\nname = \"A\"\n[[train]]\nname = \"s\"\ntarget = \"A\"\n[[closed_loop]]\nname = \"c\"\nafter = \"s\"\n",
        "closed_loop",
        "expects a target",
    ),
    (
        "version = 1\n[[targets]]\nname = \"A\"\n[[train]]\nname = \"s\"\ntarget = \"A\"\n[[closed_loop]]\nname = \"c\"\nafter = \"s\"\nexpect = \"Q\"\n",
        "closed_loop[0].expect",
        "no target",
    ),
    (
        "version = 1\n[[targets]]\nname = \"A\"\n[[train]]\nname = \"s\"\ntarget = \"A\"\n[[closed_loop]]\nname = \"c\"\nafter = \"x\"\nexpect = \"A\"\n",
        "closed_loop[0].after",
        "no training segment",
    ),
    (
        "version = 1\n[[targets]]\nname = \"A\"\n[[train]]\nname = \"s\"\ntarget = \"A\"\n[[closed_loop]]\nname = \"c\"\nface = 30\nexpect = \"A\"\n",
        "closed_loop[0].face",
        "1..=20",
    ),
    (
        "version = 1\n[[targets]]\nname = \"A\"\n[[train]]\nname = \"s\"\ntarget = \"A\"\n[[closed_loop]]\nname = \"c\"\nexpect = \"A\"\nnoise = 1\n",
        "closed_loop[0].noise",
        "not a known key",
    ),
    (
        "version = 1\nlocomotion = [\"Z\"]\n[[targets]]\nname = \"A\"\n[[train]]\nname = \"s\"\ntarget = \"A\"\n[[closed_loop]]\nname = \"c\"\nexpect = \"A\"\n",
        "locomotion[0]",
        "no target",
    ),
    ("version = 1\ntargets = 3\n", "targets", "array of tables"),
    (
        "version = 1\n[[targets]]\nname = \"A\"\n[[train]]\nname = \"s\"\ntarget = \"A\"\ncommand_offset = [0.5, 0]\n[[closed_loop]]\nname = \"c\"\nexpect = \"A\"\n",
        "train[0].command_offset",
        "within -0.4..=0.4",
    ),
    (
        "version = 1\n[[targets]]\nname = \"A\"\n[[train]]\nname = \"s\"\ntarget = \"A\"\n[[closed_loop]]\nname = \"c\"\nexpect = \"A\"\ncommand_offset = [nan, 0]\n",
        "closed_loop[0].command_offset",
        "finite",
    ),
    (
        "version = 1\n[[targets]]\nname = \"A\"\n[[train]]\nname = \"s\"\ntarget = \"A\"\ncommand_offset = 0.1\n[[closed_loop]]\nname = \"c\"\nexpect = \"A\"\n",
        "train[0].command_offset",
        "two numbers",
    ),
    (
        "version = 1\n[[targets]]\nname = \"A\"\n[[train]]\nname = \"s\"\ntarget = \"A\"\nsteps = 9000000\n[[train]]\nname = \"t\"\ntarget = \"A\"\nsteps = 9000000\n[[train]]\nname = \"u\"\ntarget = \"A\"\nsteps = 9000000\n[[train]]\nname = \"v\"\ntarget = \"A\"\nsteps = 9000000\n[[train]]\nname = \"w\"\ntarget = \"A\"\nsteps = 9000000\n[[train]]\nname = \"x\"\ntarget = \"A\"\nsteps = 9000000\n[[closed_loop]]\nname = \"c\"\nexpect = \"A\"\n",
        "plan",
        "control steps in all",
    ),
];

#[test]
fn malformed_plans_are_refused_with_the_field_named() {
    assert!(MALFORMED.len() >= 20);
    for (text, field, word) in MALFORMED {
        let e = match TrainingPlan::from_toml_str(text)
            .and_then(|p| p.total_steps(20_000, 20_000).map(|_| p))
        {
            Ok(p) => panic!("accepted:\n{text}\nas {p:?}"),
            Err(e) => e,
        };
        assert_eq!(&e.field, field, "{text}\n-> {e}");
        assert!(e.reason.contains(word), "{text}\n-> {e}");
        // People read it: no Rust debug forms.
        assert!(!e.to_string().contains("Some("), "{e}");
    }
    // Inside a config, the error names the plan and its field.
    let config = EvalConfig {
        plan: Some(TrainingPlan::paper()),
        open_loop_steps: 50,
        ..EvalConfig::default()
    };
    assert!(config.validate().is_ok());
    let mut bad = config.clone();
    if let Some(p) = &mut bad.plan {
        p.train[1].washout = 49;
    }
    let e = bad.validate().unwrap_err();
    assert_eq!(e.field, "plan");
    assert!(e.reason.starts_with("train[1].washout"), "{e}");
}

#[test]
fn the_shipped_plans_parse() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../plans");
    let mut seen = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let text = std::fs::read_to_string(&path).unwrap();
            let plan = TrainingPlan::from_toml_str(&text)
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            assert_eq!(
                TrainingPlan::from_toml_str(&plan.to_toml_string()).unwrap(),
                plan
            );
            seen += 1;
        }
    }
    assert!(seen >= 1);
    let paper = std::fs::read_to_string(format!("{dir}/paper.toml")).unwrap();
    assert_eq!(
        TrainingPlan::from_toml_str(&paper).unwrap(),
        TrainingPlan::paper()
    );
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(2000))]

    /// Any text assembled from a plan's own keys and values, well or badly placed, parses or
    /// is refused with a field named; it never panics.
    #[test]
    fn plan_text_never_panics(pieces in proptest::collection::vec(0usize..PIECES.len(), 0..24)) {
        let text: String = pieces.iter().map(|&k| PIECES[k]).collect();
        match TrainingPlan::from_toml_str(&text) {
            Ok(plan) => {
                let again = TrainingPlan::from_toml_str(&plan.to_toml_string());
                proptest::prop_assert_eq!(again, Ok(plan));
            }
            Err(e) => proptest::prop_assert!(!e.field.is_empty()),
        }
    }
}

const PIECES: &[&str] = &[
    "version = 1\n",
    "version = 0\n",
    "locomotion = [\"A\"]\n",
    "locomotion = []\n",
    "[[targets]]\nname = \"A\"\n",
    "[[targets]]\nname = \"B\"\n",
    "a = [0.1, 0.2]\nomega = [10, 20]\nphi = [0, 1]\nb = [0.5, 0.6]\n",
    "a = [inf, 0.2]\n",
    "[[train]]\nname = \"s\"\ntarget = \"A\"\n",
    "[[train]]\nname = \"t\"\ntarget = \"B\"\nafter = \"s\"\n",
    "face = 3\n",
    "face = 99999999999\n",
    "steps = 10\n",
    "steps = -1\n",
    "washout = 9\n",
    "k_pas = 400\n",
    "gravity = 1.62\n",
    "friction = nan\n",
    "command_offset = [0.1, -0.1]\n",
    "command_offset = [9, 0]\n",
    "[[closed_loop]]\nname = \"c\"\nafter = \"s\"\nexpect = \"A\"\n",
    "[[closed_loop]]\nname = \"d\"\nface = 2\n",
    "expect = \"B\"\n",
    "[targets]\n",
    "x = {}\n",
    "name = 5\n",
    "\u{0}",
];
