//! What several of this crate's test files share: Table 1's pair trained quickly, and a short
//! Lyapunov measurement with the checks every drive's record must pass.

// Each test file that includes this module uses only part of it.
#![allow(dead_code)]

use mfprc_attractor::{Lyapunov, LyapunovOf, LyapunovRecord, Subject};
use mfprc_reservoir::{EvalConfig, Evaluator, Phenotype};

/// Table 1's phenotype trained with 600-step open loops: the tests are about the plumbing
/// and the rules, not the paper's numbers.
pub fn quick_table2() -> Subject {
    Subject::train(
        "table2",
        &Phenotype::table2(),
        &EvalConfig::quick(600),
        &mut Evaluator::new(),
        &mut (),
    )
    .unwrap()
}

/// A short measurement: 400 steps (4 s), renormalised every 50, two directions.
pub const SHORT_LYAPUNOV: Lyapunov = Lyapunov {
    steps: 400,
    every: 50,
    directions: 2,
    size: 1e-2,
};

/// A drive's record under [`SHORT_LYAPUNOV`]: both directions came out, each running value
/// ends at its exponent at 4 s.
pub fn assert_short_drive_record(record: &LyapunovRecord) {
    assert_eq!(record.of, LyapunovOf::Drive);
    assert_eq!(record.directions.len(), 2);
    assert!((record.dt - 0.01).abs() < 1e-15);
    assert!(record.failure.is_none(), "{record:?}");
    for d in &record.directions {
        let e = d.exponent.expect("no failure");
        assert!(e.is_finite());
        let last = d.running.last().unwrap();
        assert!((last[0] - 4.0).abs() < 1e-9, "{last:?}");
        assert_eq!(last[1], e);
    }
}
