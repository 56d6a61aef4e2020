//! What any submission is: an evolution ([`RunSpec`]) or a study ([`StudyRun`]), parsed from
//! the TOML a client sends and stored as lossless JSON.

use std::sync::Arc;

use mfprc_attractor::{StudySpec, SubjectId};
use serde::{Deserialize, Serialize};

use crate::encoded_subject::EncodedSubject;
use crate::spec::{RunSpec, SpecError, check_finite, parse_error, text_error, unknown_key};
use crate::study_run::{StudyRun, StudyToml};

/// How a study run is stored (spec_json): the TOML fields and the subject's bytes in hex.
#[derive(Serialize, Deserialize)]
struct StoredStudy {
    name: String,
    study: StudySpec,
    subject_hex: String,
}

#[derive(Serialize, Deserialize)]
struct StoredStudyRun {
    study_run: StoredStudy,
}

fn hex(bytes: &[u8]) -> String {
    let mut s = String::with_capacity(2 * bytes.len());
    for b in bytes {
        s.push_str(&format!("{b:02x}"));
    }
    s
}

fn unhex(text: &str) -> Option<Vec<u8>> {
    if !text.len().is_multiple_of(2) || !text.is_ascii() {
        return None;
    }
    (0..text.len() / 2)
        .map(|i| u8::from_str_radix(&text[2 * i..2 * i + 2], 16).ok())
        .collect()
}

/// What a run is.
// One per run and never held in bulk, so the study's larger spec is not worth a box.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq)]
pub enum RunPlan {
    /// NSGA-II over evaluations.
    Evolution(RunSpec),
    /// A list of closed loops of one subject.
    Study(StudyRun),
}

impl From<RunSpec> for RunPlan {
    fn from(spec: RunSpec) -> RunPlan {
        RunPlan::Evolution(spec)
    }
}

impl From<StudyRun> for RunPlan {
    fn from(run: StudyRun) -> RunPlan {
        RunPlan::Study(run)
    }
}

impl RunPlan {
    /// Parses and validates a submission: a study when the TOML has a `[study]` table (then
    /// `subject` must hold the bytes named by its `subject` key), else an evolution (then
    /// `subject` must be empty). Errors name the field.
    pub fn from_submission(text: &str, subject: &[u8]) -> Result<RunPlan, SpecError> {
        let table: toml::Table = toml::from_str(text).map_err(|e| {
            SpecError::new(
                "spec",
                format!("is not valid TOML: {}", e.to_string().trim()),
            )
        })?;
        check_finite(&table)?;
        if !table.contains_key("study") {
            if !subject.is_empty() {
                return Err(SpecError::new(
                    "subject",
                    "is only taken by a study (a spec with a [study] table)",
                ));
            }
            return RunSpec::from_toml_str(text).map(RunPlan::Evolution);
        }
        let parsed: StudyToml = match toml::from_str(text) {
            Ok(p) => p,
            Err(e) => {
                let mut err = parse_error(&e, Some(&table));
                if err.field == "spec" {
                    err = text_error(&e, text);
                }
                return Err(err);
            }
        };
        // Nested settings types that do not refuse unknown keys themselves (clipping).
        let canonical = toml::Table::try_from(&parsed)
            .map_err(|e| SpecError::new("spec", format!("does not serialise: {e}")))?;
        if let Some(path) = unknown_key(&table, &canonical, "") {
            return Err(SpecError::new(path, "is not a known key"));
        }
        let Some(id) = SubjectId::from_hex(&parsed.subject) else {
            return Err(SpecError::new(
                "subject",
                format!(
                    "must be the subject's SHA-256 as 64 hex digits, got `{}`",
                    parsed.subject
                ),
            ));
        };
        if subject.is_empty() {
            return Err(SpecError::new(
                "subject",
                "names a subject whose bytes were not sent (SubmitRunRequest.subject)",
            ));
        }
        let encoded = EncodedSubject::new(subject.to_vec());
        if encoded.id != id {
            return Err(SpecError::new(
                "subject",
                format!(
                    "is {} but the bytes sent hash to {}",
                    id.to_hex(),
                    encoded.id.to_hex()
                ),
            ));
        }
        StudyRun::new(parsed.name, parsed.study, Arc::new(encoded)).map(RunPlan::Study)
    }

    /// The stored form (lossless JSON; an evolution's is [`RunSpec::to_json`]'s).
    pub fn to_json(&self) -> String {
        match self {
            RunPlan::Evolution(spec) => spec.to_json(),
            RunPlan::Study(run) => serde_json::to_string(&StoredStudyRun {
                study_run: StoredStudy {
                    name: run.name.clone(),
                    study: run.study.clone(),
                    subject_hex: hex(&run.subject.bytes),
                },
            })
            .expect("a study serialises"),
        }
    }

    /// Reads [`RunPlan::to_json`]'s form and validates it.
    pub fn from_json(json: &str) -> Result<RunPlan, SpecError> {
        if !json.trim_start().starts_with("{\"study_run\"") {
            return RunSpec::from_json(json).map(RunPlan::Evolution);
        }
        let stored: StoredStudyRun =
            serde_json::from_str(json).map_err(|e| SpecError::new("spec", e.to_string()))?;
        let bytes = unhex(&stored.study_run.subject_hex)
            .ok_or_else(|| SpecError::new("subject", "stored bytes are not hex"))?;
        StudyRun::new(
            stored.study_run.name,
            stored.study_run.study,
            Arc::new(EncodedSubject::new(bytes)),
        )
        .map(RunPlan::Study)
    }

    /// The run's name.
    pub fn name(&self) -> &str {
        match self {
            RunPlan::Evolution(s) => &s.name,
            RunPlan::Study(s) => &s.name,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mfprc_attractor::Subject;
    use mfprc_reservoir::{EvalConfig, Evaluator, Phenotype};

    fn subject_bytes() -> Vec<u8> {
        Subject::train(
            "table2",
            &Phenotype::table2(),
            &EvalConfig::quick(50),
            &mut Evaluator::new(),
            &mut (),
        )
        .unwrap()
        .encode()
    }

    #[test]
    fn study_specs_round_trip_and_errors_name_the_field() {
        let bytes = subject_bytes();
        let id = SubjectId::of(&bytes).to_hex();
        let text =
            format!("name = \"b\"\nsubject = \"{id}\"\n[study]\nkind = \"basin\"\ngrid = 3\n");
        let plan = RunPlan::from_submission(&text, &bytes).unwrap();
        let RunPlan::Study(run) = &plan else {
            panic!("a study")
        };
        assert_eq!(run.jobs().len(), 9);
        assert_eq!(RunPlan::from_json(&plan.to_json()).unwrap(), plan);
        let again = RunPlan::from_submission(&run.to_toml_string(), &bytes).unwrap();
        assert_eq!(again, plan);

        let field =
            |text: &str, bytes: &[u8]| RunPlan::from_submission(text, bytes).unwrap_err().field;
        let with =
            |extra: &str| format!("subject = \"{id}\"\n[study]\nkind = \"basin\"\n{extra}\n");
        assert_eq!(field(&with("grid = 0"), &bytes), "study.grid");
        assert_eq!(field(&with("grid = 1000"), &bytes), "study.grid");
        assert_eq!(field(&with("p = [1.0, 0.5]"), &bytes), "study.p");
        assert_eq!(field(&with("colour = 3"), &bytes), "study.colour");
        assert_eq!(field(&with("steps = \"many\""), &bytes), "study.steps");
        assert_eq!(
            field(
                &with("clipping = { mode = \"always\", min = 0.2, max = 2.0, x = 1 }"),
                &bytes
            ),
            "study.clipping.x"
        );
        assert_eq!(field(&with(""), &[]), "subject");
        assert_eq!(field(&with(""), b"garbage"), "subject");
        let other = format!(
            "subject = \"{}\"\n[study]\nkind = \"faces\"\n",
            "0".repeat(64)
        );
        assert_eq!(field(&other, &bytes), "subject");
        assert_eq!(field("[evolution]\ngenerations = 2\n", &bytes), "subject");
    }
}
