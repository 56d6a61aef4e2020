//! The catalogue of distinct attractors: a loop's features come from its own result, loops
//! within the tolerances are one attractor and others are not, numbers never change as
//! studies are added, and a loop added twice is filed once.

use mfprc_attractor::{
    AttractorFeatures, Catalog, CatalogTolerance, ClosedLoopScratch, ClosedLoopSpec,
    InitialCondition, Subject, run_closed_loop,
};
use mfprc_reservoir::{Clipping, EvalConfig, Evaluator, Phenotype, TargetId};

fn features(
    class: &str,
    face: u8,
    mean: f64,
    speed: f64,
    period: Option<f64>,
) -> AttractorFeatures {
    AttractorFeatures {
        class: class.into(),
        face: Some(face),
        mean: [mean, 0.8],
        range: [[mean - 0.2, mean + 0.2], [0.7, 0.9]],
        speed,
        period,
    }
}

#[test]
fn features_come_from_the_loop_itself() {
    let subject = Subject::train(
        "table2",
        &Phenotype::table2(),
        &EvalConfig::quick(600),
        &mut Evaluator::new(),
        &mut (),
    )
    .unwrap();
    let spec = ClosedLoopSpec {
        initial: InitialCondition::Trained {
            target: TargetId::A,
        },
        steps: 600,
        tail: 300,
        clipping: Clipping::Off,
        ..ClosedLoopSpec::default()
    };
    let r = run_closed_loop(&subject, &spec, &mut ClosedLoopScratch::default()).unwrap();
    let f = AttractorFeatures::of(&r).expect("a loop that ran has features");
    assert_eq!(f.face, r.final_bottom_face);
    assert_eq!(f.speed, r.speed);
    let y1: Vec<f64> = r.tail.iter().map(|y| y[0]).collect();
    let mean = y1.iter().sum::<f64>() / y1.len() as f64;
    assert!((f.mean[0] - mean).abs() < 1e-12);
    assert_eq!(
        f.range[0][0],
        y1.iter().copied().fold(f64::INFINITY, f64::min)
    );
    assert!(f.matches(&f, &CatalogTolerance::default()));
    // A loop that ran no closed-loop steps has nothing to be matched by.
    let none = mfprc_attractor::ClosedLoopResult {
        tail: Vec::new(),
        ..r
    };
    assert_eq!(AttractorFeatures::of(&none), None);
}

#[test]
fn loops_within_the_tolerances_are_one_attractor() {
    let t = CatalogTolerance::default();
    let a = features("periodic", 16, 0.5, 0.02, Some(40.0));
    assert!(a.matches(&features("periodic", 16, 0.53, 0.025, Some(42.0)), &t));
    // The ACF lag is recorded, not matched (module docs).
    assert!(a.matches(&features("periodic", 16, 0.5, 0.02, Some(2875.0)), &t));
    // Each feature apart, one at a time.
    for other in [
        features("other", 16, 0.5, 0.02, Some(40.0)),
        features("periodic", 15, 0.5, 0.02, Some(40.0)),
        features("periodic", 16, 0.6, 0.02, Some(40.0)),
        features("periodic", 16, 0.5, 0.05, Some(40.0)),
    ] {
        assert!(!a.matches(&other, &t), "{other:?}");
    }
    let mut wide = features("periodic", 16, 0.5, 0.02, Some(40.0));
    wide.range[1] = [0.4, 1.2];
    assert!(
        !a.matches(&wide, &t),
        "a wider y2 range is another attractor"
    );
}

#[test]
fn numbers_never_change_as_studies_are_added() {
    let mut c = Catalog::new(CatalogTolerance::default());
    let crawl = features("A", 5, 0.4, 0.5, Some(30.0));
    let spot = features("B", 19, 0.9, 0.0, Some(60.0));
    let fixed = features("fixed_point", 3, 0.7, 0.0, None);
    assert_eq!(c.add("faces", 0, &crawl), 1);
    assert_eq!(c.add("faces", 1, &spot), 2);
    assert_eq!(c.add("faces", 2, &crawl), 1);
    assert_eq!(c.add("basin", 0, &fixed), 3);
    assert_eq!(c.add("basin", 1, &spot), 2);
    // The same loop again is filed once.
    assert_eq!(c.add("faces", 0, &crawl), 1);
    assert_eq!(c.entry(1).unwrap().members.len(), 2);
    assert_eq!(c.entry(2).unwrap().members.len(), 2);
    assert_eq!(c.entry(3).unwrap().name(), "#3 fixed_point@3");
    assert_eq!(c.entry(1).unwrap().name(), "#1 A");
    assert!(c.entry(0).is_none() && c.entry(4).is_none());
    // Read back and extended, it keeps its numbers.
    let text = serde_json::to_string(&c).unwrap();
    let mut back: Catalog = serde_json::from_str(&text).unwrap();
    assert_eq!(back, c);
    assert_eq!(back.add("switch", 0, &spot), 2);
    // Its studies in order of first appearance, each once, however the loops interleave.
    assert_eq!(back.add("faces", 7, &spot), 2);
    assert_eq!(
        back.entry(2).unwrap().studies(),
        ["faces", "basin", "switch"]
    );
    // Looked up, an attractor is found without being filed; an unknown one is not found.
    let before = back.clone();
    assert_eq!(back.find(&features("B", 19, 0.93, 0.005, None)), Some(2));
    assert_eq!(back.find(&features("other", 7, 0.1, 0.3, None)), None);
    assert_eq!(back, before, "find files nothing");
    assert_eq!(
        back.add("switch", 1, &features("other", 7, 0.1, 0.3, None)),
        4
    );
}
