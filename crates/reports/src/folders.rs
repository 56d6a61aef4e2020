//! `mfprc study catalog --of DIR... [--out DIR]`: the distinct attractors of finished studies
//! of one subject (`mfprc_attractor::catalog`). It reads each folder's `study.toml` and
//! `study.json` (a zoomed basin's folder stands for its `level-K` folders), matches every loop,
//! and writes the catalogue folder (`crate::catalog_store`: `catalog.json`, read back and
//! extended by the next run into the same `--out`, so every number stays; `catalog.csv` and
//! `members.csv`).

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use serde::Deserialize;

use crate::catalog_store::CatalogStore;
use crate::files::{StudyRow, read_study_json, read_study_toml};

#[derive(Deserialize)]
struct StudyToml {
    subject: String,
}

/// One study folder's subject and rows.
fn read_study(dir: &Path) -> anyhow::Result<(String, Vec<StudyRow>)> {
    let toml: StudyToml = read_study_toml(dir)?;
    let json_path = dir.join("study.json");
    let rows = read_study_json(
        &std::fs::read_to_string(&json_path)
            .with_context(|| format!("reading {}", json_path.display()))?,
    )
    .with_context(|| format!("in {}", json_path.display()))?;
    Ok((toml.subject, rows))
}

/// The study folders `dir` stands for: itself, or a zoomed basin's `level-K` folders.
fn study_dirs(dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    if dir.join("study.toml").is_file() {
        return Ok(vec![dir.to_path_buf()]);
    }
    let mut levels: Vec<(usize, PathBuf)> = std::fs::read_dir(dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().to_string();
            let k = name.strip_prefix("level-")?.parse().ok()?;
            e.path().join("study.toml").is_file().then(|| (k, e.path()))
        })
        .collect();
    if levels.is_empty() {
        bail!(
            "{} is not a study folder: it has no study.toml (nor level-K folders with one)",
            dir.display()
        );
    }
    levels.sort();
    Ok(levels.into_iter().map(|(_, p)| p).collect())
}

/// Runs `mfprc study catalog`.
pub fn run(of: &[PathBuf], out: Option<&Path>, say: &mut dyn Write) -> anyhow::Result<()> {
    if of.is_empty() {
        bail!("`mfprc study catalog` needs --of DIR..., the folders of finished studies");
    }
    let out = out.map_or_else(|| PathBuf::from("study-out/catalog"), Path::to_path_buf);
    let mut store = CatalogStore::open(&out)?;
    let mut loops = 0;
    let mut unmatched = 0;
    for given in of {
        for dir in study_dirs(given)? {
            let (subject, rows) = read_study(&dir)?;
            // The folder as the user named it (a level folder under it by its own name).
            let name = dir.to_string_lossy().to_string();
            store.check_subject(&subject, &name)?;
            let ids = store.file_rows(&name, &rows);
            loops += ids.len();
            unmatched += ids.iter().filter(|id| id.is_none()).count();
        }
    }
    store.save()?;
    let catalog = &store.catalog;
    let subject = store.subject.as_deref().unwrap_or_default();
    writeln!(
        say,
        "catalogue of subject {}: {} distinct attractors ({} new) from {loops} loops{}",
        &subject[..12.min(subject.len())],
        catalog.entries.len(),
        catalog.entries.len() - store.opened_with,
        if unmatched > 0 {
            format!(", {unmatched} without an attractor (diverged or no closed loop)")
        } else {
            String::new()
        }
    )?;
    for e in &catalog.entries {
        let studies = e.studies();
        writeln!(
            say,
            "  {:<20} {:>5} loops, speed {:.3} m/s, in {}",
            e.name(),
            e.members.len(),
            e.features.speed,
            studies.join(", ")
        )?;
    }
    writeln!(say, "wrote {}", out.display())?;
    Ok(())
}
