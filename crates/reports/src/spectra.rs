//! `mfprc study spectra --of DIR`: the ACF and power spectrum of each distinct attractor an
//! earlier study found (paper Fig. 10). One representative closed loop per attractor label
//! (the first job with it) is run again, exactly as the source ran it but keeping the final
//! `acf_window` outputs, as a study run of its own, so it has every guarantee of one
//! (deterministic, resumable, cached, on a cluster with `--coordinator`).

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use mfprc_attractor::{
    SpectraPlanError, StudySpec, Subject, SubjectId, attractor_label, output_spectra, spectra_study,
};
use mfprc_reservoir::MetricScratch;
use serde::Deserialize;

use crate::files::{StudyRow, read_study_toml};
use mfprc_figures::AttractorSpectra;

/// What a spectra study runs and where its cases come from.
#[derive(Debug)]
pub struct SpectraPlan {
    /// The trained system of the source study.
    pub subject: Subject,
    /// Its bytes (hash-checked against the source's `study.toml`).
    pub bytes: Vec<u8>,
    /// The `spectra` study: one case per distinct attractor.
    pub spec: StudySpec,
    /// Per case: the source job and its attractor label there.
    pub sources: Vec<(u64, String)>,
    /// Name of the source study.
    pub source_name: String,
}

#[derive(Deserialize)]
struct SourceToml {
    name: String,
    subject: String,
    study: StudySpec,
}

/// Reads a finished study's folder (`study.toml`, `study.json`, and `subject.subject` in it
/// or, for a zoom level, its parent) and plans one case per distinct attractor.
pub fn plan(dir: &Path, warn: &mut dyn Write) -> anyhow::Result<SpectraPlan> {
    let source: SourceToml = read_study_toml(dir)?;
    let candidates: Vec<PathBuf> = [Some(dir), dir.parent()]
        .into_iter()
        .flatten()
        .map(|d| d.join("subject.subject"))
        .collect();
    let subject_path = candidates
        .iter()
        .find(|p| p.is_file())
        .with_context(|| format!("no subject.subject in {} or its parent", dir.display()))?;
    let bytes = std::fs::read(subject_path)
        .with_context(|| format!("reading {}", subject_path.display()))?;
    let id = SubjectId::of(&bytes).to_hex();
    if id != source.subject {
        bail!(
            "{} is subject {id}, but {} names subject {}",
            subject_path.display(),
            dir.join("study.toml").display(),
            source.subject
        );
    }
    let subject =
        Subject::decode(&bytes).map_err(|e| anyhow::anyhow!("{}: {e}", subject_path.display()))?;
    let json_path = dir.join("study.json");
    let rows: Vec<StudyRow> = crate::files::read_study_json(
        &std::fs::read_to_string(&json_path)
            .with_context(|| format!("reading {}", json_path.display()))?,
    )
    .with_context(|| format!("in {}", json_path.display()))?;
    let labels: Vec<(u64, String)> = rows.iter().map(|r| (r.job, r.attractor.clone())).collect();
    let planned = spectra_study(
        &source.study,
        subject.resting_face(),
        &labels,
        subject.config.classifier.acf_window,
    )
    .map_err(|e| match e {
        SpectraPlanError::OpenLoopSource => anyhow::anyhow!("{} is {e}", dir.display()),
        SpectraPlanError::NothingToAnalyse => anyhow::anyhow!("{} has {e}", dir.display()),
        SpectraPlanError::UnknownJob { .. } => anyhow::anyhow!("{} {e}", json_path.display()),
        SpectraPlanError::Invalid(_) => anyhow::anyhow!("{e}"),
    })?;
    for (job, label, steps) in &planned.short {
        writeln!(
            warn,
            "note: job {job} ({label}) ran {steps} steps, fewer than the ACF window of {}",
            subject.config.classifier.acf_window
        )?;
    }
    let (spec, firsts) = (planned.spec, planned.sources);
    Ok(SpectraPlan {
        subject,
        bytes,
        spec,
        sources: firsts,
        source_name: source.name,
    })
}

/// Computes the spectra of a finished spectra study's rows and writes `spectra.csv` (one line
/// per attractor), `spectra-acf.csv`, `spectra-power.csv` and the figure; the table goes to
/// `say`, the rows left out and why to `warn`.
#[allow(clippy::too_many_arguments)] // the level, its catalogue numbers and the two writers
pub fn write_spectra(
    dir: &Path,
    subject: &Subject,
    sources: &[(u64, String)],
    rows: &[StudyRow],
    ids: &[Option<usize>],
    note: &str,
    say: &mut dyn Write,
    warn: &mut dyn Write,
) -> anyhow::Result<()> {
    let classifier = &subject.config.classifier;
    let mut scratch = MetricScratch::default();
    let mut cases = Vec::new();
    for (k, (row, (source_job, source_label))) in rows.iter().zip(sources).enumerate() {
        let Some(r) = &row.result else {
            writeln!(
                warn,
                "job {} has no result; its attractor is left out",
                row.job
            )?;
            continue;
        };
        let label = attractor_label(r);
        if label != *source_label {
            writeln!(
                warn,
                "warning: job {} ended in {label}, but its source job {source_job} in {source_label}",
                row.job
            )?;
        }
        let window = &r.tail[r.tail.len().saturating_sub(classifier.acf_window)..];
        if window.len() <= classifier.acf_min_lag {
            writeln!(
                warn,
                "job {}: only {} outputs, too few for the ACF",
                row.job,
                window.len()
            )?;
            continue;
        }
        // The classifier's lag range, so the peak is the number it compared.
        let spectra = output_spectra(
            window,
            classifier.acf_min_lag,
            classifier.acf_max_lag.min(window.len() / 2),
            subject.config.robot.control_period(),
            &mut scratch,
        )
        .map_err(|e| anyhow::anyhow!("spectra of job {}: {e}", row.job))?;
        // With a catalogue, the attractor by its number too: `periodic@16 #3`.
        let id = ids.get(k).copied().flatten();
        cases.push(AttractorSpectra {
            label: mfprc_figures::with_ids(source_label, id.as_slice()),
            job: *source_job,
            spectra,
        });
    }
    let create = |name: &str| crate::files::create_file(&dir.join(name));
    let mut f = create("spectra.csv")?;
    writeln!(
        f,
        "attractor,source_job,samples,acf_peak,acf_lag,periodic,dominant_hz"
    )?;
    for c in &cases {
        let s = &c.spectra;
        writeln!(
            f,
            "{},{},{},{},{},{},{}",
            c.label,
            c.job,
            s.samples,
            s.acf_peak.value,
            crate::files::opt(s.acf_peak.lag),
            s.acf_peak.value > classifier.acf_threshold,
            crate::files::opt(s.dominant_hz)
        )?;
    }
    f.flush()?;
    let mut f = create("spectra-acf.csv")?;
    writeln!(f, "attractor,lag,acf")?;
    for c in &cases {
        for (lag, v) in c.spectra.acf.iter().enumerate() {
            writeln!(f, "{},{lag},{v}", c.label)?;
        }
    }
    f.flush()?;
    let mut f = create("spectra-power.csv")?;
    writeln!(f, "attractor,frequency_hz,power_y1")?;
    for c in &cases {
        for (hz, p) in c.spectra.frequencies_hz.iter().zip(&c.spectra.power) {
            writeln!(f, "{},{hz},{p}", c.label)?;
        }
    }
    f.flush()?;
    for c in &cases {
        let s = &c.spectra;
        writeln!(
            say,
            "{:<28} job {:>5}: ACF peak {:.3}{} ({}); dominant frequency of y1 {}",
            c.label,
            c.job,
            s.acf_peak.value,
            s.acf_peak
                .lag
                .map_or_else(String::new, |l| format!(" at lag {l}")),
            if s.acf.is_empty() {
                "constant output, no ACF".to_string()
            } else if s.acf_peak.value > classifier.acf_threshold {
                format!("above delta_ACF {}", classifier.acf_threshold)
            } else {
                format!("below delta_ACF {}", classifier.acf_threshold)
            },
            s.dominant_hz
                .map_or_else(|| "none".to_string(), |f| format!("{f:.3} Hz"))
        )?;
    }
    mfprc_figures::spectra_figures(
        dir,
        &cases,
        classifier.acf_threshold,
        classifier.acf_min_lag,
        note,
    )?;
    Ok(())
}
