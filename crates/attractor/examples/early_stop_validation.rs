//! Validates early attractor identification on a study: runs each job its full length and
//! compares its attractor label with the one `--early-stop` gives from the same steps (the
//! early result is a function of the steps before it, so one full run shows both). Prints one
//! line per disagreement and a summary line per study; with `--csv FILE` writes every job
//! (the full result, the early one, and the first rules' alone) and, beside it, `*.checks`:
//! the statistical rule's statistics at every check of every job to the end.
//!
//! ```sh
//! cargo run --release -p mfprc-attractor --example early_stop_validation -- \
//!     SUBJECT KIND [grid=N] [k=LO,HI] [k_act=LO,HI,STEP] [--csv FILE]
//! cargo run --release -p mfprc-attractor --example early_stop_validation -- \
//!     --replay DIR [checks=N] [error_tolerance=X] [acf_tolerance=X] [range_tolerance=X] \
//!     [speed_tolerance=X]
//! ```
//!
//! `--replay` applies the statistical rule with other parameters to the checks of every
//! study in DIR, combined with the first rules' stops as a loop combines them (the same
//! function a loop calls), and prints the validation table of docs/studies.md.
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
    ClosedLoopResult, ClosedLoopScratch, EarlyStop, ShadowRun, Stationary, StudyKind, StudySpec,
    Subject, WindowStatistics, attractor_label, label_among, run_closed_loop_shadowed,
};
use mfprc_reservoir::{ClassAmong, EvalConfig, Evaluator, Phenotype};

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let csv = args.iter().position(|a| a == "--csv").map(|i| {
        let path = args.get(i + 1).cloned().expect("--csv FILE");
        args.drain(i..=i + 1);
        path
    });
    if args.first().map(String::as_str) == Some("--replay") {
        replay(args.get(1).expect("--replay DIR"), &args[2..]);
        return;
    }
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
    let out: Mutex<Vec<Option<ShadowRun>>> = Mutex::new(vec![None; jobs.len()]);
    let started = std::time::Instant::now();
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| {
                let mut scratch = ClosedLoopScratch::default();
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(job) = jobs.get(i) else { break };
                    let run = run_closed_loop_shadowed(&subject, job, &mut scratch).expect("valid");
                    out.lock().unwrap()[i] = Some(run);
                }
            });
        }
    });
    let wall = started.elapsed().as_secs_f64();
    let runs: Vec<ShadowRun> = out
        .into_inner()
        .unwrap()
        .into_iter()
        .map(|r| r.expect("every job ran"))
        .collect();
    let names = subject.target_names();
    let rows: Vec<JobRow> = runs.iter().map(JobRow::of).collect();
    for (i, row) in rows.iter().enumerate() {
        if row.full != row.early {
            println!(
                "job {i}: full {} (E_A {:.4}, E_B {:.4}), early {} (E_A {:.4}, E_B {:.4}) after {} \
                 steps, {} period {:.2}",
                row.full,
                row.full_values[0],
                row.full_values[1],
                row.early,
                row.early_values[0],
                row.early_values[1],
                row.simulated_steps,
                row.kind,
                row.period
            );
        }
    }
    println!(
        "{source} {}: {}; {wall:.0} s for the full runs",
        kind.as_str(),
        summary(&rows)
    );
    if let Some(path) = csv {
        let mut text = JobRow::HEADER.to_string() + "\n";
        for (i, row) in rows.iter().enumerate() {
            text += &row.line(i);
        }
        std::fs::write(&path, text).expect("writable csv");
        let mut checks =
            "job,step,label,class,strict_class,face,errors,output_range,acf,speed\n".to_string();
        for (i, r) in runs.iter().enumerate() {
            for c in &r.checks {
                checks += &check_line(i, c, &names);
            }
        }
        std::fs::write(checks_path(&path), checks).expect("writable checks csv");
    }
}

/// The checks file beside a study's CSV.
fn checks_path(csv: &str) -> String {
    let stem = csv.strip_suffix(".tmp").unwrap_or(csv);
    let stem = stem.strip_suffix(".csv").unwrap_or(stem);
    format!("{stem}.checks")
}

/// One job of the validation: the full run, early identification with both rules, and the
/// first rules alone.
struct JobRow {
    full: String,
    early: String,
    first_rules: String,
    /// How the early result stopped: `fixed_point`, `periodic`, `stationary` or empty.
    kind: &'static str,
    period: f64,
    simulated_steps: usize,
    first_rules_steps: usize,
    steps: usize,
    /// E_A, E_B, speed.
    full_values: [f64; 3],
    early_values: [f64; 3],
    first_rules_values: [f64; 3],
    /// The first rules' largest normalised mismatch (0 when they did not stop the loop).
    first_rules_mismatch: f64,
}

impl JobRow {
    const HEADER: &str = "job,full,early,identified,period,simulated_steps,steps,error_a_full,\
error_a_early,error_b_full,error_b_early,speed_full,speed_early,first_rules,first_rules_steps,\
error_a_first_rules,error_b_first_rules,speed_first_rules,mismatch_first_rules";

    fn of(run: &ShadowRun) -> JobRow {
        let values = |r: &ClosedLoopResult| {
            let (a, b) = r
                .classification
                .map_or((f64::NAN, f64::NAN), |c| (c.error_a.error, c.error_b.error));
            [a, b, r.speed]
        };
        let simulated = |r: &ClosedLoopResult| r.early_stop.map_or(r.steps, |e| e.simulated_steps);
        JobRow {
            full: attractor_label(&run.full),
            early: attractor_label(&run.early),
            first_rules: attractor_label(&run.first_rules),
            kind: run.early.early_stop.map_or("", |e| e.kind.name()),
            period: run.early.early_stop.map_or(0.0, |e| e.period),
            simulated_steps: simulated(&run.early),
            first_rules_steps: simulated(&run.first_rules),
            steps: run.full.steps,
            full_values: values(&run.full),
            early_values: values(&run.early),
            first_rules_values: values(&run.first_rules),
            first_rules_mismatch: run.first_rules.early_stop.map_or(0.0, |e| e.mismatch),
        }
    }

    fn line(&self, i: usize) -> String {
        let [fa, fb, fs] = self.full_values;
        let [ea, eb, es] = self.early_values;
        let [ra, rb, rs] = self.first_rules_values;
        format!(
            "{i},{},{},{},{},{},{},{fa},{ea},{fb},{eb},{fs},{es},{},{},{ra},{rb},{rs},{}\n",
            self.full,
            self.early,
            self.kind,
            self.period,
            self.simulated_steps,
            self.steps,
            self.first_rules,
            self.first_rules_steps,
            self.first_rules_mismatch
        )
    }
}

/// The largest differences of E_A, E_B and the speed between the early and the full result
/// of a job with the same label.
fn largest_differences(rows: &[JobRow]) -> [f64; 3] {
    let mut largest = [0.0f64; 3];
    for r in rows.iter().filter(|r| r.full == r.early) {
        for k in 0..3 {
            let d = (r.full_values[k] - r.early_values[k]).abs();
            if d.is_finite() {
                largest[k] = largest[k].max(d);
            }
        }
    }
    largest
}

/// What a study's rows add up to.
struct Totals {
    /// Jobs whose early label is the full one.
    agree: usize,
    /// Jobs stopped early.
    identified: usize,
    /// Closed-loop steps at full length, and simulated with early identification.
    full: usize,
    early: usize,
    /// `largest_differences`.
    largest: [f64; 3],
}

impl Totals {
    fn of(rows: &[JobRow]) -> Totals {
        Totals {
            agree: rows.iter().filter(|r| r.full == r.early).count(),
            identified: rows.iter().filter(|r| !r.kind.is_empty()).count(),
            full: rows.iter().map(|r| r.steps).sum(),
            early: rows.iter().map(|r| r.simulated_steps).sum(),
            largest: largest_differences(rows),
        }
    }
}

/// The summary line of a study's rows.
fn summary(rows: &[JobRow]) -> String {
    let Totals {
        agree,
        identified,
        full,
        early,
        largest,
    } = Totals::of(rows);
    format!(
        "{agree}/{} labels agree ({:.1} %), {identified} identified early, closed-loop steps \
         {full} full vs {early} early ({:.1}x fewer); largest difference of an agreeing job: \
         E_A {:.3}, E_B {:.3}, speed {:.4} m/s",
        rows.len(),
        100.0 * agree as f64 / rows.len().max(1) as f64,
        full as f64 / early.max(1) as f64,
        largest[0],
        largest[1],
        largest[2]
    )
}

fn class_text(c: ClassAmong) -> String {
    match c {
        ClassAmong::Target { index } => format!("t{index}"),
        ClassAmong::FixedPoint => "fixed_point".into(),
        ClassAmong::Periodic => "periodic".into(),
        ClassAmong::Other => "other".into(),
    }
}

fn parse_class(s: &str) -> Option<ClassAmong> {
    Some(match s {
        "fixed_point" => ClassAmong::FixedPoint,
        "periodic" => ClassAmong::Periodic,
        "other" => ClassAmong::Other,
        "" => return None,
        t => ClassAmong::Target {
            index: t.strip_prefix('t')?.parse().ok()?,
        },
    })
}

fn check_line(job: usize, c: &WindowStatistics, names: &[String]) -> String {
    let errors: Vec<String> = c.errors.iter().map(f64::to_string).collect();
    format!(
        "{job},{},{},{},{},{},{},{},{},{}\n",
        c.step,
        label_among(c.class, names, c.face),
        class_text(c.class),
        c.strict_class.map_or(String::new(), class_text),
        c.face.map_or(String::new(), |f| f.to_string()),
        errors.join(";"),
        c.output_range,
        c.acf,
        c.speed
    )
}

/// `--replay DIR [field=value ...]`: the statistical rule with other parameters, from the
/// checks a validation wrote (every check to the end of every job), combined with the first
/// rules' stops as a loop combines them: one summary line per study.
fn replay(dir: &str, settings: &[String]) {
    let mut rule = Stationary::default();
    let mut check_every = EarlyStop::default().check_every;
    for s in settings {
        let (k, v) = s.split_once('=').expect("field=value");
        let x: f64 = v.parse().expect("a number");
        match k {
            "checks" => rule.checks = x as usize,
            "error_tolerance" => rule.error_tolerance = x,
            "acf_tolerance" => rule.acf_tolerance = x,
            "range_tolerance" => rule.range_tolerance = x,
            "speed_tolerance" => rule.speed_tolerance = x,
            "check_every" => check_every = x as usize,
            other => panic!("unknown field {other}"),
        }
    }
    let classifier = mfprc_reservoir::ClassifierConfig::default();
    let mut paths: Vec<_> = std::fs::read_dir(dir)
        .expect("a directory")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "csv"))
        .collect();
    paths.sort();
    let mut table = vec![
        "| subject | study | jobs | same label | stopped early (first rules + statistical) | closed-loop steps, full -> early | largest difference E_A / E_B / speed (m/s) | full run's label at 70 000 / 79 000 steps the same |".to_string(),
        "| --- | --- | --- | --- | --- | --- | --- | --- |".to_string(),
    ];
    let mut replayed =
        "study\tjob\tkind\tfull\tearly\tsimulated_steps\terror_a_full\terror_a_early\t\
error_b_full\terror_b_early\tspeed_full\tspeed_early\n"
            .to_string();
    let mut stationary_differences: Vec<[f64; 3]> = Vec::new();
    for path in paths {
        let text = std::fs::read_to_string(&path).expect("readable");
        let checks_text = std::fs::read_to_string(checks_path(path.to_str().expect("utf-8")))
            .expect("its checks file");
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
        let col = |name: &str| header.iter().position(|h| *h == name).expect(name);
        let mut rows = Vec::new();
        for line in lines {
            let f: Vec<&str> = line.split(',').collect();
            let num = |name: &str| f[col(name)].parse::<f64>().unwrap_or(f64::NAN);
            let first_steps = num("first_rules_steps") as usize;
            let steps = num("steps") as usize;
            rows.push(JobRow {
                full: f[col("full")].to_string(),
                early: f[col("first_rules")].to_string(),
                first_rules: f[col("first_rules")].to_string(),
                kind: if first_steps < steps { "first" } else { "" },
                period: 0.0,
                simulated_steps: first_steps,
                first_rules_steps: first_steps,
                steps,
                full_values: [num("error_a_full"), num("error_b_full"), num("speed_full")],
                early_values: [
                    num("error_a_first_rules"),
                    num("error_b_first_rules"),
                    num("speed_first_rules"),
                ],
                first_rules_values: [0.0; 3],
                first_rules_mismatch: 0.0,
            });
        }
        let mut recent: Vec<Vec<WindowStatistics>> = vec![Vec::new(); rows.len()];
        // The full run's own label at 70 000 and 79 000 steps (what a shorter run would say).
        let mut shorter = vec![[None, None]; rows.len()];
        // Loops the first rules stopped later and the statistical rule stopped first.
        let mut pre_empted = 0;
        for line in checks_text.lines().skip(1) {
            let f: Vec<&str> = line.split(',').collect();
            let job: usize = f[0].parse().expect("job");
            let step: usize = f[1].parse().expect("step");
            let row = &mut rows[job];
            for (k, at) in [70_000, 79_000].into_iter().enumerate() {
                if step == at && row.steps == 80_000 {
                    shorter[job][k] = Some(f[2] == row.full);
                }
            }
            if step >= row.simulated_steps || !step.is_multiple_of(check_every) {
                continue;
            }
            let stats = WindowStatistics {
                step,
                class: parse_class(f[3]).expect("a class"),
                strict_class: parse_class(f[4]),
                face: f[5].parse().ok(),
                errors: f[6]
                    .split(';')
                    .map(|e| e.parse().expect("an error"))
                    .collect(),
                output_range: f[7].parse().expect("range"),
                acf: f[8].parse().expect("acf"),
                speed: f[9].parse().expect("speed"),
            };
            let r = &mut recent[job];
            if r.len() == rule.checks {
                r.remove(0);
            }
            r.push(stats.clone());
            if rule.holds(r, &classifier).is_some() {
                if row.first_rules_steps < row.steps {
                    pre_empted += 1;
                    if row.first_rules != f[2] {
                        println!(
                            "  {} job {i}: the statistical rule says {} after {step} steps, the \
                             first rules {} after {}",
                            path.display(),
                            f[2],
                            row.first_rules,
                            row.first_rules_steps,
                            i = job
                        );
                    }
                }
                row.early = f[2].to_string();
                row.kind = "stationary";
                row.simulated_steps = step;
                row.early_values = [
                    stats.errors[0],
                    stats.errors.get(1).copied().unwrap_or(f64::NAN),
                    stats.speed,
                ];
            }
        }
        let mut by_label: std::collections::BTreeMap<&str, (usize, usize)> = Default::default();
        for row in rows.iter().filter(|r| r.kind == "stationary") {
            let e = by_label.entry(row.early.as_str()).or_default();
            e.0 += 1;
            e.1 += usize::from(row.full != row.early);
            if row.full == row.early {
                let d = |k: usize| {
                    let x = (row.full_values[k] - row.early_values[k]).abs();
                    if x.is_finite() { x } else { 0.0 }
                };
                stationary_differences.push([d(0), d(1), d(2)]);
            }
        }
        for (label, (n, otherwise)) in &by_label {
            if *otherwise > 0 {
                println!(
                    "  {}: {n} loops stopped on {label} by the statistical rule, {otherwise} of \
                     them end otherwise at full length",
                    path.display()
                );
            }
        }
        for (i, row) in rows.iter().enumerate() {
            let [fa, fb, fs] = row.full_values;
            let [ea, eb, es] = row.early_values;
            replayed += &format!(
                "{}\t{i}\t{}\t{}\t{}\t{}\t{fa}\t{ea}\t{fb}\t{eb}\t{fs}\t{es}\n",
                path.display(),
                row.kind,
                row.full,
                row.early,
                row.simulated_steps
            );
            if row.full != row.early {
                println!(
                    "  {} job {i}: full {}, early {} after {} steps ({})",
                    path.display(),
                    row.full,
                    row.early,
                    row.simulated_steps,
                    row.kind
                );
            }
        }
        let same_at = |k: usize| shorter.iter().filter(|s| s[k] == Some(true)).count();
        let name = path
            .file_stem()
            .map_or(String::new(), |n| n.to_string_lossy().into());
        let (subject, kind) = name.rsplit_once('-').unwrap_or((&name, ""));
        let count = |kind: &str| rows.iter().filter(|r| r.kind == kind).count();
        let Totals {
            agree,
            full,
            early,
            largest,
            ..
        } = Totals::of(&rows);
        table.push(format!(
            "| {subject} | {kind} | {} | {agree} ({:.1} %) | {} + {} | {:.2} M -> {:.2} M ({:.1}x fewer) | {:.3} / {:.3} / {:.3} | {} / {} |",
            rows.len(),
            100.0 * agree as f64 / rows.len().max(1) as f64,
            count("first"),
            count("stationary"),
            full as f64 / 1e6,
            early as f64 / 1e6,
            full as f64 / early.max(1) as f64,
            largest[0],
            largest[1],
            largest[2],
            same_at(0),
            same_at(1),
        ));
        println!(
            "{}: {}; {pre_empted} first-rule stops came after a statistical one",
            path.display(),
            summary(&rows)
        );
    }
    println!("{}", table.join("\n"));
    // The agreeing statistical stops' differences from the full run: median, 95th percentile
    // and largest of E_A, E_B and speed.
    for (k, name) in ["E_A", "E_B", "speed (m/s)"].into_iter().enumerate() {
        let mut d: Vec<f64> = stationary_differences.iter().map(|v| v[k]).collect();
        d.sort_by(f64::total_cmp);
        let at = |q: f64| d.get(((d.len() as f64 * q) as usize).min(d.len().saturating_sub(1)));
        println!(
            "statistical stops with the full run's label ({}): {name} differs by a median of \
             {:.4}, 95 % within {:.4}, at most {:.4}",
            d.len(),
            at(0.5).copied().unwrap_or(f64::NAN),
            at(0.95).copied().unwrap_or(f64::NAN),
            d.last().copied().unwrap_or(f64::NAN)
        );
    }
    // Every job as replayed, for a closer look (not a `.csv`, so a later replay skips it).
    std::fs::write(std::path::Path::new(dir).join("replayed.tsv"), replayed)
        .expect("writable replayed.tsv");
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
