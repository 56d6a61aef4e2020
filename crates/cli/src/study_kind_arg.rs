//! The study kind on the command line: `mfprc_attractor::StudyKind` as a clap value, its
//! names and one-line help taken from the kind itself (no second list to keep in step), and
//! `catalog`, which runs no jobs but matches the attractors of finished studies.

use mfprc_attractor::StudyKind;

/// A [`StudyKind`], or `catalog`, parsed from the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StudyKindArg {
    /// A study that runs closed loops.
    Study(StudyKind),
    /// `mfprc study catalog --of DIR...` (`mfprc_reports::folders`).
    Catalog,
}

const VARIANTS: [StudyKindArg; StudyKind::ALL.len() + 1] = {
    let mut out = [StudyKindArg::Catalog; StudyKind::ALL.len() + 1];
    let mut i = 0;
    while i < StudyKind::ALL.len() {
        out[i] = StudyKindArg::Study(StudyKind::ALL[i]);
        i += 1;
    }
    out
};

impl clap::ValueEnum for StudyKindArg {
    fn value_variants<'a>() -> &'a [Self] {
        &VARIANTS
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(match self {
            StudyKindArg::Study(kind) => {
                clap::builder::PossibleValue::new(kind.as_str()).help(kind.about())
            }
            StudyKindArg::Catalog => clap::builder::PossibleValue::new("catalog").help(
                "Beyond the paper: the distinct attractors of finished studies of one subject (`--of DIR...`), matched by class, bottom face and features, each with a stable number",
            ),
        })
    }
}
