//! Searches scripted pushes that switch a trained system from one attractor to another: from
//! `s_X^I`, one push at closed-loop step 1000 on each node, in 8 horizontal directions and
//! 3 magnitudes, then a short closed loop; prints the pushes whose class is the wanted one.
//! This is how the switch script in docs/studies.md was found.
//!
//! ```sh
//! cargo run --release -p mfprc-attractor --example switch_search -- PHENOTYPE.json [from=b] [want=a] [steps=10000]
//! ```

use mfprc_attractor::{
    ClosedLoopScratch, ClosedLoopSpec, InitialCondition, Push, Subject, run_closed_loop,
};
use mfprc_reservoir::{AttractorClass, EvalConfig, Evaluator, Phenotype, TargetId};

fn main() {
    let mut args = std::env::args().skip(1);
    let path = args.next().expect("a phenotype JSON file");
    let from = match args.next().as_deref() {
        Some("a") => TargetId::A,
        _ => TargetId::B,
    };
    let want = match args.next().as_deref() {
        Some("b") => AttractorClass::B,
        _ => AttractorClass::A,
    };
    let steps: usize = args.next().map_or(10_000, |s| s.parse().expect("steps"));
    let text = std::fs::read_to_string(&path).expect("readable phenotype");
    let phenotype: Phenotype = serde_json::from_str(&text).expect("a phenotype");
    let subject = Subject::train(
        path,
        &phenotype,
        &EvalConfig::default(),
        &mut Evaluator::new(),
        &mut (),
    )
    .expect("it trains");
    let mut scratch = ClosedLoopScratch::default();
    let mut found = 0;
    for magnitude in [3.0, 6.0, 12.0] {
        for node in 0..12u8 {
            for k in 0..8 {
                let angle = std::f64::consts::FRAC_PI_4 * f64::from(k);
                let impulse = [magnitude * angle.cos(), magnitude * angle.sin(), 0.0];
                let spec = ClosedLoopSpec {
                    initial: InitialCondition::Trained { target: from },
                    steps,
                    pushes: vec![Push {
                        step: 1000,
                        node,
                        impulse,
                    }],
                    ..ClosedLoopSpec::default()
                };
                let r = run_closed_loop(&subject, &spec, &mut scratch).expect("valid");
                let class = r.classification.map(|c| c.class);
                if class == Some(want) {
                    found += 1;
                    println!(
                        "--push 1000:{node}:{:.4},{:.4},0  -> {}, final face {}",
                        impulse[0],
                        impulse[1],
                        mfprc_attractor::attractor_label(&r),
                        r.final_bottom_face.map_or("none".into(), |f| f.to_string())
                    );
                }
            }
        }
    }
    println!(
        "{found} of 288 pushes end in {}",
        if want == AttractorClass::A { "A" } else { "B" }
    );
}
