//! Validates early attractor identification on a study: runs each job its full length and
//! compares its attractor label with the one `--early-stop` gives from the same steps (the
//! early result is a function of the steps before it, so one full run shows both). Prints one
//! line per disagreement and a summary line per study; with `--csv FILE` writes every job.
//!
//! ```sh
//! cargo run --release -p mfprc-attractor --example early_stop_validation -- \
//!     SUBJECT KIND [grid=N] [k=LO,HI] [k_act=LO,HI,STEP] [--csv FILE]
//! ```
//!
//! With `DIAGNOSE_JOB=N` it runs job N alone and prints, every 2000 steps, its best integer
//! lag, the refined period and the worst position and output mismatch over the last period in
//! tolerances (how the tolerances of `EarlyStop` were chosen, docs/studies.md).
//!
//! SUBJECT is `table2` or a phenotype JSON file (trained with the paper's config); KIND is
//! `persistence`, `faces`, `basin`, `stiffness`, `bifurcation` or `region` at the study's defaults
//! (`grid` for basin, stiffness and region, 5 for the last two unless given; `k` for both
//! stiffness ranges of stiffness and region; `k_act` for bifurcation). A region job retrains at
//! its stiffness inside its run.

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use mfprc_attractor::{
    ClosedLoopResult, ClosedLoopScratch, StudyKind, StudySpec, Subject, attractor_label,
    run_closed_loop_shadowed,
};
use mfprc_reservoir::{EvalConfig, Evaluator, Phenotype};

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let csv = args.iter().position(|a| a == "--csv").map(|i| {
        let path = args.get(i + 1).cloned().expect("--csv FILE");
        args.drain(i..=i + 1);
        path
    });
    let source = args.first().cloned().expect("SUBJECT");
    let kind = match args.get(1).map(String::as_str) {
        Some("persistence") => StudyKind::Persistence,
        Some("faces") => StudyKind::Faces,
        Some("basin") => StudyKind::Basin,
        Some("stiffness") => StudyKind::Stiffness,
        Some("bifurcation") => StudyKind::Bifurcation,
        Some("region") => StudyKind::Region,
        other => panic!(
            "KIND: persistence, faces, basin, stiffness, bifurcation or region, got {other:?}"
        ),
    };
    let mut spec = StudySpec::new(kind);
    if matches!(kind, StudyKind::Stiffness | StudyKind::Region) {
        spec.grid = 5;
    }
    for a in &args[2..] {
        if let Some(g) = a.strip_prefix("grid=") {
            spec.grid = g.parse().expect("grid=N");
        } else if let Some(k) = a.strip_prefix("k=") {
            let v: Vec<f64> = k.split(',').map(|x| x.parse().expect("k")).collect();
            spec.k_pas = [v[0], v[1]];
            spec.k_act = [v[0], v[1]];
        } else if let Some(k) = a.strip_prefix("k_act=") {
            let v: Vec<f64> = k.split(',').map(|x| x.parse().expect("k_act")).collect();
            spec.k_act = [v[0], v[1]];
            spec.k_act_step = v[2];
        } else {
            panic!("unknown argument {a}");
        }
    }
    spec.validate().expect("a valid study");
    let phenotype = if source == "table2" {
        Phenotype::table2()
    } else {
        let text = std::fs::read_to_string(&source).expect("readable phenotype");
        serde_json::from_str(&text).expect("a phenotype")
    };
    let subject = Subject::train(
        source.clone(),
        &phenotype,
        &EvalConfig::default(),
        &mut Evaluator::new().with_parallel_targets(true),
        &mut (),
    )
    .expect("it trains");
    let jobs = spec.jobs(subject.config.robot.resting.face.label());
    if let Ok(job) = std::env::var("DIAGNOSE_JOB") {
        diagnose(
            &subject,
            &jobs[job.parse::<usize>().expect("DIAGNOSE_JOB=N")],
        );
        return;
    }
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let next = AtomicUsize::new(0);
    let out: Mutex<Vec<Option<(ClosedLoopResult, ClosedLoopResult)>>> =
        Mutex::new(vec![None; jobs.len()]);
    let started = std::time::Instant::now();
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| {
                let mut scratch = ClosedLoopScratch::default();
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(job) = jobs.get(i) else { break };
                    let pair =
                        run_closed_loop_shadowed(&subject, job, &mut scratch).expect("valid");
                    out.lock().unwrap()[i] = Some(pair);
                }
            });
        }
    });
    let wall = started.elapsed().as_secs_f64();
    let results = out.into_inner().unwrap();
    let (mut agree, mut identified, mut full_steps, mut early_steps) = (0, 0, 0usize, 0usize);
    let mut rows = vec![
        "job,full,early,identified,period,simulated_steps,steps,error_a_full,error_a_early,error_b_full,error_b_early,distance_full,distance_early".to_string(),
    ];
    for (i, pair) in results.iter().enumerate() {
        let (full, early) = pair.as_ref().expect("every job ran");
        let (lf, le) = (attractor_label(full), attractor_label(early));
        full_steps += full.steps;
        let simulated = early.early_stop.map_or(early.steps, |e| e.simulated_steps);
        early_steps += simulated;
        let kind = early.early_stop.map_or("", |e| match e.kind {
            mfprc_attractor::IdentifiedKind::FixedPoint => "fixed_point",
            mfprc_attractor::IdentifiedKind::Periodic => "periodic",
        });
        if early.early_stop.is_some() {
            identified += 1;
        }
        let err = |r: &ClosedLoopResult| {
            r.classification
                .map_or((f64::NAN, f64::NAN), |c| (c.error_a.error, c.error_b.error))
        };
        let (ef, ee) = (err(full), err(early));
        if lf == le {
            agree += 1;
        } else {
            println!(
                // The labels name the final face.
                "job {i}: full {lf} (E_A {:.4}, E_B {:.4}), early {le} (E_A {:.4}, E_B {:.4}) \
                 after {simulated} steps, {kind} period {:.2}",
                ef.0,
                ef.1,
                ee.0,
                ee.1,
                early.early_stop.map_or(0.0, |e| e.period)
            );
        }
        rows.push(format!(
            "{i},{lf},{le},{kind},{},{simulated},{},{},{},{},{},{},{}",
            early.early_stop.map_or(0.0, |e| e.period),
            full.steps,
            ef.0,
            ee.0,
            ef.1,
            ee.1,
            full.distance,
            early.distance
        ));
    }
    println!(
        "{source} {}: {agree}/{} labels agree ({:.1} %), {identified} identified early, closed-loop steps {full_steps} full vs {early_steps} early ({:.1}x fewer); {wall:.0} s for the full runs",
        kind.as_str(),
        jobs.len(),
        100.0 * agree as f64 / jobs.len() as f64,
        full_steps as f64 / early_steps.max(1) as f64
    );
    if let Some(path) = csv {
        std::fs::write(&path, rows.join("\n") + "\n").expect("writable csv");
    }
}

/// Prints the best recurrence of job `spec` every 2000 steps (`DIAGNOSE_JOB=N`).
fn diagnose(subject: &Subject, spec: &mfprc_attractor::ClosedLoopSpec) {
    struct Watch(mfprc_attractor::early_stop::Detector);
    impl mfprc_attractor::ClosedLoopObserver for Watch {
        fn closed_loop_step(
            &mut self,
            step: usize,
            observation: &mfprc_tensegrity::BodyObservation,
            y: [f64; 2],
            _u: [f64; 2],
        ) {
            self.0
                .record_nodes(&observation.nodes, observation.com, &observation.touch, y);
            if (step + 1).is_multiple_of(2000) {
                match self.0.best_recurrence() {
                    Some((lag, period, [pos, out])) => println!(
                        "step {}: best lag {lag}, period {period:.3}, worst mismatch over it \
                         {pos:.2} (positions) and {out:.2} (outputs) tolerances",
                        step + 1
                    ),
                    None => println!("step {}: too short for a recurrence", step + 1),
                }
            }
        }
    }
    let mut watch = Watch(mfprc_attractor::early_stop::Detector::new(
        mfprc_attractor::EarlyStop::default(),
    ));
    let r = mfprc_attractor::run_closed_loop_observed(
        subject,
        spec,
        &mut ClosedLoopScratch::default(),
        &mut watch,
    )
    .expect("valid");
    println!("{}", attractor_label(&r));
}
