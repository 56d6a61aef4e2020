//! Times one closed-loop job of the paper's Table 1 subject on one core (the issue's cost goal: an
//! 80 000-step closed loop in at most 7 s) and reports its peak memory.
//!
//! ```sh
//! cargo run --release -p mfprc-attractor --example closed_loop_cost -- [STEPS] [rest|trained]
//! ```

use std::time::Instant;

use mfprc_attractor::{
    ClosedLoopScratch, ClosedLoopSpec, InitialCondition, Subject, run_closed_loop,
};
use mfprc_reservoir::{EvalConfig, Evaluator, Phenotype, TargetId};

fn peak_rss_kib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

fn main() {
    let mut args = std::env::args().skip(1);
    let steps: usize = args
        .next()
        .map_or(80_000, |s| s.parse().expect("STEPS is a number"));
    let (initial, from) = match args.next().as_deref() {
        Some("rest") => (InitialCondition::Rest { face: 19 }, "rest on face 19"),
        _ => (
            InitialCondition::Trained {
                target: TargetId::A,
            },
            "s_A^I",
        ),
    };
    let t = Instant::now();
    let subject = Subject::train(
        "table2",
        &Phenotype::table2(),
        &EvalConfig::default(),
        &mut Evaluator::new(),
        &mut (),
    )
    .expect("Table 2 trains");
    println!("trained the subject in {:.2} s", t.elapsed().as_secs_f64());
    let spec = ClosedLoopSpec {
        initial,
        steps,
        ..ClosedLoopSpec::default()
    };
    let t = Instant::now();
    let result =
        run_closed_loop(&subject, &spec, &mut ClosedLoopScratch::default()).expect("a valid job");
    let wall = t.elapsed().as_secs_f64();
    println!(
        "{steps} closed-loop steps from {from}: {wall:.2} s wall, {} physics steps ({:.0} steps/s), attractor {}, clipped rerun {}",
        result.physics_steps,
        result.physics_steps as f64 / wall,
        mfprc_attractor::attractor_label(&result),
        if result.clip_triggered {
            "needed"
        } else {
            "not needed"
        }
    );
    if let Some(kib) = peak_rss_kib() {
        println!("peak RSS {:.1} MiB", kib as f64 / 1024.0);
    }
}
