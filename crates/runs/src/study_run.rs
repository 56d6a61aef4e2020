//! Study runs: a trained subject and a study (`mfprc_attractor::StudySpec`), submitted, leased,
//! cached, resumed and exported like evolution runs, without NSGA-II.
//!
//! A study spec is TOML with a `[study]` table and the subject's SHA-256; the subject's bytes
//! travel beside it (`SubmitRunRequest.subject`) and must hash to that id (the parsing of a
//! submission is `RunPlan::from_submission`):
//!
//! ```toml
//! name = "faces of table2"
//! subject = "3f1c...64 hex digits"
//!
//! [study]
//! kind = "faces"           # any `mfprc_attractor::StudyKind`
//! steps = 80000
//! clipping = { mode = "after_divergence", min = 0.2, max = 2.0 }
//! ```

use std::sync::Arc;

use mfprc_attractor::{ClosedLoopResult, StudySpec, Subject};
use serde::{Deserialize, Serialize};

use crate::encoded_subject::EncodedSubject;
use crate::job::Job;
use crate::spec::{SpecError, validate_name};

/// Most closed loops one study may hold (a 300 x 300 basin).
pub const MAX_STUDY_JOBS: usize = 90_000;

/// A whole study run.
#[derive(Clone, Debug, PartialEq)]
pub struct StudyRun {
    /// Free-form label.
    pub name: String,
    /// The study.
    pub study: StudySpec,
    /// The subject.
    pub subject: Arc<EncodedSubject>,
    /// The subject robot's resting face label (the default start of basin drives).
    pub resting_face: u8,
    /// Where the subject came from (`Subject::source`).
    pub source: String,
}

/// The TOML a client submits.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct StudyToml {
    #[serde(default)]
    pub(crate) name: String,
    pub(crate) subject: String,
    pub(crate) study: StudySpec,
}

impl StudyRun {
    /// A checked study run: the subject must decode and the study be valid.
    pub fn new(
        name: String,
        study: StudySpec,
        subject: Arc<EncodedSubject>,
    ) -> Result<StudyRun, SpecError> {
        let decoded = Subject::decode(&subject.bytes)
            .map_err(|e| SpecError::new("subject", e.to_string()))?;
        let run = StudyRun {
            name,
            study,
            subject,
            resting_face: decoded.resting_face(),
            source: decoded.source.clone(),
        };
        // The study is checked against the subject's own body: its faces and nodes (a
        // structure's may be more than the six-bar's 20 and 12), and what it cannot run.
        run.validate(&decoded)?;
        Ok(run)
    }

    /// The names of the objective vector a closed-loop job returns.
    pub fn objective_names() -> Vec<String> {
        ClosedLoopResult::OBJECTIVE_NAMES.map(String::from).to_vec()
    }

    /// The jobs, in candidate order.
    pub fn jobs(&self) -> Vec<Job> {
        self.study
            .jobs(self.resting_face)
            .into_iter()
            .map(|spec| Job::ClosedLoop {
                subject: self.subject.clone(),
                spec_json: serde_json::to_string(&spec)
                    .expect("a closed-loop spec serialises")
                    .into(),
            })
            .collect()
    }

    /// The study as TOML for people (`mfprc show`), naming the subject by its id.
    pub fn to_toml_string(&self) -> String {
        toml::to_string(&StudyToml {
            name: self.name.clone(),
            subject: self.subject.id.to_hex(),
            study: self.study.clone(),
        })
        .expect("a study serialises to toml")
    }

    fn validate(&self, subject: &Subject) -> Result<(), SpecError> {
        validate_name(&self.name)?;
        self.study
            .check_body(subject)
            .map_err(|e| SpecError::new(e.field, e.reason))?;
        let n = self.study.job_count();
        if n > MAX_STUDY_JOBS {
            return Err(SpecError::new(
                if self.study.kind == mfprc_attractor::StudyKind::Basin {
                    "study.grid"
                } else {
                    "study"
                },
                format!("{n} closed loops exceed the {MAX_STUDY_JOBS} a study may hold"),
            ));
        }
        Ok(())
    }
}
