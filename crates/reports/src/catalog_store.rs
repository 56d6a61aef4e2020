//! A subject's catalogue folder (`catalog.json`, `catalog.csv`, `members.csv`), read, extended
//! and written back by `mfprc study catalog` and by any study run with `--catalog DIR`, so
//! every study of one subject names its attractors by the same numbers
//! (`mfprc_attractor::catalog`).

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use mfprc_attractor::{AttractorFeatures, Catalog, CatalogTolerance, class_code};
use serde::{Deserialize, Serialize};

use crate::files::{StudyRow, create_file, opt};

/// What `catalog.json` holds.
#[derive(Serialize, Deserialize)]
struct CatalogFile {
    /// The SHA-256 of the subject every catalogued study ran.
    subject: String,
    catalog: Catalog,
}

/// A catalogue folder, open for filing loops.
#[derive(Debug)]
pub struct CatalogStore {
    /// The folder, as the user named it.
    pub dir: PathBuf,
    /// The subject's SHA-256 (none until the first study is filed into a new catalogue).
    pub subject: Option<String>,
    /// The attractors.
    pub catalog: Catalog,
    /// Attractors it held when opened (what is new is numbered after them).
    pub opened_with: usize,
}

impl CatalogStore {
    /// Opens `dir`'s catalogue, or a new empty one when it has none yet.
    pub fn open(dir: &Path) -> anyhow::Result<CatalogStore> {
        let stored = dir.join("catalog.json");
        let (subject, catalog) = if stored.is_file() {
            let file: CatalogFile = serde_json::from_str(
                &std::fs::read_to_string(&stored)
                    .with_context(|| format!("reading {}", stored.display()))?,
            )
            .with_context(|| {
                format!(
                    "in {} (a catalogue as `mfprc study catalog` writes it)",
                    stored.display()
                )
            })?;
            (Some(file.subject), file.catalog)
        } else if dir.is_file() {
            bail!(
                "--catalog {} is a file: it names a catalogue folder (its catalog.json is written there)",
                dir.display()
            );
        } else {
            (None, Catalog::new(CatalogTolerance::default()))
        };
        let opened_with = catalog.entries.len();
        Ok(CatalogStore {
            dir: dir.to_path_buf(),
            subject,
            catalog,
            opened_with,
        })
    }

    /// Refuses a study of another subject than the catalogue's; a new catalogue takes it.
    pub fn check_subject(&mut self, subject: &str, study: &str) -> anyhow::Result<()> {
        match &self.subject {
            None => self.subject = Some(subject.to_string()),
            Some(s) if s != subject => bail!(
                "{study} studies subject {}, but the catalogue {} is of subject {}: a catalogue is one subject's",
                short(subject),
                self.dir.display(),
                short(s)
            ),
            Some(_) => {}
        }
        Ok(())
    }

    /// Files every loop of `rows` as study `study` and gives each row's attractor number
    /// (none for a row without an attractor: diverged, failed, or no closed loop).
    pub fn file_rows(&mut self, study: &str, rows: &[StudyRow]) -> Vec<Option<usize>> {
        rows.iter()
            .map(|row| {
                row.result
                    .as_ref()
                    .and_then(AttractorFeatures::of)
                    .map(|f| self.catalog.add(study, row.job, &f))
            })
            .collect()
    }

    /// The name of attractor `id` (`#3 periodic@16`).
    pub fn name(&self, id: usize) -> String {
        self.catalog
            .entry(id)
            .map_or_else(|| format!("#{id}"), |e| e.name())
    }

    /// Writes the folder: `catalog.json`, `catalog.csv` (an attractor a row) and
    /// `members.csv` (every filed loop with its attractor).
    pub fn save(&self) -> anyhow::Result<()> {
        let subject = self
            .subject
            .clone()
            .context("a catalogue is written once a study is filed")?;
        std::fs::create_dir_all(&self.dir)
            .with_context(|| format!("creating {}", self.dir.display()))?;
        let stored = self.dir.join("catalog.json");
        // Written whole to a neighbour first, so an interrupted write leaves the old one.
        let partial = self.dir.join("catalog.json.partial");
        std::fs::write(
            &partial,
            serde_json::to_string_pretty(&CatalogFile {
                subject,
                catalog: self.catalog.clone(),
            })?,
        )
        .with_context(|| format!("writing {}", partial.display()))?;
        std::fs::rename(&partial, &stored)
            .with_context(|| format!("writing {}", stored.display()))?;

        let mut f = create_file(&self.dir.join("catalog.csv"))?;
        writeln!(
            f,
            "id,name,class,face,mean_y1,mean_y2,y1_min,y1_max,y2_min,y2_max,speed,period,loops,studies"
        )?;
        for e in &self.catalog.entries {
            let x = &e.features;
            writeln!(
                f,
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                e.id,
                e.name(),
                x.class,
                opt(x.face),
                x.mean[0],
                x.mean[1],
                x.range[0][0],
                x.range[0][1],
                x.range[1][0],
                x.range[1][1],
                x.speed,
                opt(x.period),
                e.members.len(),
                e.studies().join(";")
            )?;
        }
        f.flush()?;

        // Members by study (in order of first appearance), then job.
        let mut studies: Vec<&str> = Vec::new();
        let mut members: Vec<(usize, u64, usize)> = Vec::new();
        for e in &self.catalog.entries {
            for m in &e.members {
                let k = match studies.iter().position(|s| *s == m.study) {
                    Some(k) => k,
                    None => {
                        studies.push(&m.study);
                        studies.len() - 1
                    }
                };
                members.push((k, m.job, e.id));
            }
        }
        members.sort_unstable();
        let mut f = create_file(&self.dir.join("members.csv"))?;
        writeln!(f, "study,job,id,name")?;
        for (k, job, id) in members {
            writeln!(f, "{},{job},{id},{}", studies[k], self.name(id))?;
        }
        f.flush()?;
        Ok(())
    }

    /// Files a study level's loops as study `dir` (as the user named it), writes the level's
    /// `catalog-ids.csv` and the catalogue folder, and prints what the level reached.
    pub fn file_level(
        &mut self,
        dir: &Path,
        rows: &[StudyRow],
        say: &mut dyn Write,
    ) -> anyhow::Result<Vec<Option<usize>>> {
        let before = self.catalog.entries.len();
        let ids = self.file_rows(&dir.to_string_lossy(), rows);
        write_ids(dir, self, rows, &ids)?;
        self.save()?;
        writeln!(
            say,
            "catalogue {}: {}",
            self.dir.display(),
            self.summary(&ids, before)
        )?;
        Ok(ids)
    }

    /// What a study's loops reached, for people: `3 attractors of the catalogue (#1 A, #2 B,
    /// #5 periodic@16), 1 new to it` (new: numbered after `before`).
    pub fn summary(&self, ids: &[Option<usize>], before: usize) -> String {
        let mut seen: Vec<usize> = ids.iter().flatten().copied().collect();
        seen.sort_unstable();
        seen.dedup();
        let new = seen.iter().filter(|&&id| id > before).count();
        let names: Vec<String> = seen.iter().map(|&id| self.name(id)).collect();
        let shown = if names.len() > 12 {
            format!("{}, ...", names[..12].join(", "))
        } else {
            names.join(", ")
        };
        format!(
            "{} attractor{} of the catalogue ({shown}), {new} new to it",
            seen.len(),
            if seen.len() == 1 { "" } else { "s" }
        )
    }
}

/// The attractor numbers of `rows` by class code (`mfprc_attractor::class_code`), for the
/// legends of the figures coloured by class.
pub fn ids_by_class(rows: &[StudyRow], ids: &[Option<usize>]) -> BTreeMap<i64, Vec<usize>> {
    ids_by(rows, ids, |row| {
        row.result.as_ref().map(|r| class_code(r) as i64)
    })
}

/// The attractor numbers of `rows` by label (`StudyRow::attractor`).
pub fn ids_by_label(rows: &[StudyRow], ids: &[Option<usize>]) -> BTreeMap<String, Vec<usize>> {
    ids_by(rows, ids, |row| Some(row.attractor.clone()))
}

/// The distinct attractor numbers of `rows` (`ids[i]` is row `i`'s) grouped by `key`, each
/// group sorted.
fn ids_by<K: Ord>(
    rows: &[StudyRow],
    ids: &[Option<usize>],
    key: impl Fn(&StudyRow) -> Option<K>,
) -> BTreeMap<K, Vec<usize>> {
    let mut out: BTreeMap<K, Vec<usize>> = BTreeMap::new();
    for (row, id) in rows.iter().zip(ids) {
        if let (Some(k), Some(id)) = (key(row), id) {
            out.entry(k).or_default().push(*id);
        }
    }
    for v in out.values_mut() {
        v.sort_unstable();
        v.dedup();
    }
    out
}

/// Numbers as a CSV cell: `1;4;7`.
pub fn ids_cell(ids: &[usize]) -> String {
    ids.iter()
        .map(usize::to_string)
        .collect::<Vec<_>>()
        .join(";")
}

/// Writes a study folder's `catalog-ids.csv`: each job's attractor number and name.
pub fn write_ids(
    dir: &Path,
    store: &CatalogStore,
    rows: &[StudyRow],
    ids: &[Option<usize>],
) -> anyhow::Result<()> {
    let mut f = create_file(&dir.join("catalog-ids.csv"))?;
    writeln!(f, "job,attractor,id,name")?;
    for (row, id) in rows.iter().zip(ids) {
        writeln!(
            f,
            "{},{},{},{}",
            row.job,
            row.attractor,
            opt(*id),
            id.map_or_else(String::new, |id| store.name(id))
        )?;
    }
    f.flush()?;
    Ok(())
}

/// The first 12 hex digits of a subject's SHA-256.
fn short(subject: &str) -> &str {
    &subject[..12.min(subject.len())]
}
