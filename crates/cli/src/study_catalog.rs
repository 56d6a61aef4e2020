//! `mfprc study catalog --of DIR... [--out DIR]`: the distinct attractors of finished studies
//! of one subject (`mfprc_attractor::catalog`). It reads each folder's `study.toml` and
//! `study.json` (a zoomed basin's folder stands for its `level-K` folders), matches every loop,
//! and writes `catalog.json` (the subject's id and the catalogue, read back and extended by the
//! next run into the same `--out`, so every number stays), `catalog.csv` (one row per
//! attractor) and `members.csv` (each study's loops with their attractor's number).

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use mfprc_attractor::{AttractorFeatures, Catalog, CatalogTolerance};
use serde::{Deserialize, Serialize};

use crate::study_files::{StudyRow, read_study_json};

/// What `catalog.json` holds.
#[derive(Serialize, Deserialize)]
struct CatalogFile {
    /// The SHA-256 of the subject every catalogued study ran.
    subject: String,
    catalog: Catalog,
}

#[derive(Deserialize)]
struct StudyToml {
    subject: String,
}

/// One study folder's subject and rows.
fn read_study(dir: &Path) -> anyhow::Result<(String, Vec<StudyRow>)> {
    let toml_path = dir.join("study.toml");
    let text = std::fs::read_to_string(&toml_path).with_context(|| {
        format!(
            "reading {} (written by `mfprc study` into every study folder)",
            toml_path.display()
        )
    })?;
    let toml: StudyToml =
        toml::from_str(&text).with_context(|| format!("in {}", toml_path.display()))?;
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
pub fn run(of: &[PathBuf], out: Option<&Path>) -> anyhow::Result<()> {
    if of.is_empty() {
        bail!("`mfprc study catalog` needs --of DIR..., the folders of finished studies");
    }
    let out = out.map_or_else(|| PathBuf::from("study-out/catalog"), Path::to_path_buf);
    let stored = out.join("catalog.json");
    let (mut subject, mut catalog) = if stored.is_file() {
        let file: CatalogFile = serde_json::from_str(
            &std::fs::read_to_string(&stored)
                .with_context(|| format!("reading {}", stored.display()))?,
        )
        .with_context(|| format!("in {}", stored.display()))?;
        (Some(file.subject), file.catalog)
    } else {
        (None, Catalog::new(CatalogTolerance::default()))
    };
    let before = catalog.entries.len();
    let mut members: Vec<(String, u64, String, Option<usize>)> = Vec::new();
    for given in of {
        for dir in study_dirs(given)? {
            let (id, rows) = read_study(&dir)?;
            match &subject {
                None => subject = Some(id),
                Some(s) if *s != id => bail!(
                    "{} studies subject {id}, but the catalogue is of subject {s}: a catalogue is one subject's",
                    dir.display()
                ),
                Some(_) => {}
            }
            // The folder as the user named it (a level folder under it by its own name).
            let name = dir.to_string_lossy().to_string();
            for row in &rows {
                let number = row
                    .result
                    .as_ref()
                    .and_then(AttractorFeatures::of)
                    .map(|f| catalog.add(&name, row.job, &f));
                members.push((name.clone(), row.job, row.attractor.clone(), number));
            }
        }
    }
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let subject = subject.expect("at least one study read");
    std::fs::write(
        &stored,
        serde_json::to_string_pretty(&CatalogFile {
            subject: subject.clone(),
            catalog: catalog.clone(),
        })?,
    )
    .with_context(|| format!("writing {}", stored.display()))?;

    let path = out.join("catalog.csv");
    let mut f = std::io::BufWriter::new(
        std::fs::File::create(&path).with_context(|| format!("creating {}", path.display()))?,
    );
    writeln!(
        f,
        "id,name,class,face,mean_y1,mean_y2,y1_min,y1_max,y2_min,y2_max,speed,period,loops,studies"
    )?;
    let opt = |x: Option<String>| x.unwrap_or_default();
    for e in &catalog.entries {
        let x = &e.features;
        let studies = e.studies();
        writeln!(
            f,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            e.id,
            e.name(),
            x.class,
            opt(x.face.map(|f| f.to_string())),
            x.mean[0],
            x.mean[1],
            x.range[0][0],
            x.range[0][1],
            x.range[1][0],
            x.range[1][1],
            x.speed,
            opt(x.period.map(|p| p.to_string())),
            e.members.len(),
            studies.join(";")
        )?;
    }
    f.flush()?;

    let path = out.join("members.csv");
    let mut f = std::io::BufWriter::new(
        std::fs::File::create(&path).with_context(|| format!("creating {}", path.display()))?,
    );
    writeln!(f, "study,job,attractor,id")?;
    for (study, job, label, number) in &members {
        writeln!(
            f,
            "{study},{job},{label},{}",
            opt(number.map(|n| n.to_string()))
        )?;
    }
    f.flush()?;

    let unmatched = members.iter().filter(|m| m.3.is_none()).count();
    println!(
        "catalogue of subject {}: {} distinct attractors ({} new) from {} loops{}",
        &subject[..12.min(subject.len())],
        catalog.entries.len(),
        catalog.entries.len() - before,
        members.len(),
        if unmatched > 0 {
            format!(", {unmatched} without an attractor (diverged or no closed loop)")
        } else {
            String::new()
        }
    );
    for e in &catalog.entries {
        let studies = e.studies();
        println!(
            "  {:<20} {:>5} loops, speed {:.3} m/s, in {}",
            e.name(),
            e.members.len(),
            e.features.speed,
            studies.join(", ")
        );
    }
    println!("wrote {}", out.display());
    Ok(())
}
