//! The study kind on the command line: `mfprc_attractor::StudyKind` as a clap value, its
//! names and one-line help taken from the kind itself (no second list to keep in step).

use mfprc_attractor::StudyKind;

/// A [`StudyKind`] parsed from the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StudyKindArg(pub StudyKind);

const VARIANTS: [StudyKindArg; StudyKind::ALL.len()] = {
    let mut out = [StudyKindArg(StudyKind::ALL[0]); StudyKind::ALL.len()];
    let mut i = 0;
    while i < out.len() {
        out[i] = StudyKindArg(StudyKind::ALL[i]);
        i += 1;
    }
    out
};

impl clap::ValueEnum for StudyKindArg {
    fn value_variants<'a>() -> &'a [Self] {
        &VARIANTS
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(clap::builder::PossibleValue::new(self.0.as_str()).help(self.0.about()))
    }
}
