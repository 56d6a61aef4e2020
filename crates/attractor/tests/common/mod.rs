//! What several of this crate's test files share: Table 1's pair trained quickly.

use mfprc_attractor::Subject;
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
