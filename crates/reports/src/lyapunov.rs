//! The report of a `lyapunov` study (`mfprc_attractor::lyapunov`): `lyapunov.csv` (each
//! job's exponent, the directions' mean and spread), `lyapunov-running.csv` (each direction's
//! running value over time, its convergence), the printed table and `lyapunov.png`.

use std::io::Write;
use std::path::Path;

use mfprc_attractor::{
    AttractorFeatures, Catalog, CatalogTolerance, InitialCondition, LyapunovOf, StudySpec,
    class_code,
};
use mfprc_figures::{LyapunovChart, LyapunovCurve};

use crate::catalog_store::CatalogStore;
use crate::files::{StudyRow, create_file};

/// What a job started from, for people.
fn start_name(row: &StudyRow, sources: &[(u64, String)]) -> String {
    let Some(r) = &row.result else {
        return "failed".into();
    };
    match r.initial {
        InitialCondition::Trained { target } => format!("s_{target}^I"),
        InitialCondition::Drive { p, .. } if r.steps == 0 => {
            if p == 0.0 { "drive d_A" } else { "drive d_B" }.to_string()
        }
        _ => sources.get(row.job as usize).map_or_else(
            || format!("job {}", row.job),
            |(job, label)| format!("{label} (source job {job})"),
        ),
    }
}

/// Writes the files and figure of a `lyapunov` study and prints its exponents; `sources` are
/// the source jobs and labels of `--of`'s cases (empty for the trained states). The loops'
/// `catalog` names are the subject's catalogue's with `--catalog` (its store and the rows'
/// numbers), else those of a catalogue of this study alone.
pub fn report_lyapunov(
    dir: &Path,
    spec: &StudySpec,
    rows: &[StudyRow],
    sources: &[(u64, String)],
    subject_catalog: Option<(&CatalogStore, &[Option<usize>])>,
    note: &str,
    say: &mut dyn Write,
) -> anyhow::Result<()> {
    let mut catalog = Catalog::new(CatalogTolerance::default());
    let path = dir.join("lyapunov.csv");
    let mut f = create_file(&path)?;
    writeln!(
        f,
        "job,start,of,attractor,catalog,exponent_per_s,min_per_s,max_per_s,directions,failed_directions,failure"
    )?;
    let path = dir.join("lyapunov-running.csv");
    let mut running = create_file(&path)?;
    writeln!(running, "job,direction,seconds,exponent_per_s")?;
    let l = spec.lyapunov;
    writeln!(
        say,
        "largest finite-time Lyapunov exponents: {} steps, {} directions renormalised every {} steps to a distance of {} in r",
        l.steps, l.directions, l.every, l.size
    )?;
    let mut curves = Vec::new();
    for (k, row) in rows.iter().enumerate() {
        let start = start_name(row, sources);
        let record = row.result.as_ref().and_then(|r| r.lyapunov.as_ref());
        let name = match row.result.as_ref().and_then(AttractorFeatures::of) {
            Some(features) if record.is_some_and(|r| r.of == LyapunovOf::ClosedLoop) => {
                match subject_catalog {
                    Some((store, ids)) => ids
                        .get(k)
                        .copied()
                        .flatten()
                        .map_or_else(String::new, |id| store.name(id)),
                    None => {
                        let id = catalog.add("lyapunov", row.job, &features);
                        catalog.entry(id).map(|e| e.name()).unwrap_or_default()
                    }
                }
            }
            _ => String::new(),
        };
        let Some(record) = record else {
            writeln!(f, "{},{start},,{},,,,,,,no result", row.job, row.attractor)?;
            writeln!(say, "  {start:<28} {:<18} no result", row.attractor)?;
            continue;
        };
        let failed = record
            .directions
            .iter()
            .filter(|d| d.exponent.is_none())
            .count();
        let failure = record
            .failure
            .clone()
            .or_else(|| record.directions.iter().find_map(|d| d.failure.clone()))
            .unwrap_or_default()
            .replace([',', '"'], ";");
        let opt = |v: Option<f64>| v.map_or_else(String::new, |v| v.to_string());
        let spread = record.spread();
        writeln!(
            f,
            "{},{start},{},{},{name},{},{},{},{},{failed},{failure}",
            row.job,
            record.of.as_str(),
            row.attractor,
            opt(record.mean()),
            opt(spread.map(|s| s[0])),
            opt(spread.map(|s| s[1])),
            record.directions.len(),
        )?;
        for (k, d) in record.directions.iter().enumerate() {
            for p in &d.running {
                writeln!(running, "{},{k},{},{}", row.job, p[0], p[1])?;
            }
        }
        let shown = if name.is_empty() {
            row.attractor.clone()
        } else {
            name
        };
        match (record.mean(), spread) {
            (Some(m), Some([lo, hi])) => writeln!(
                say,
                "  {start:<28} {shown:<18} {m:+.3} /s  (directions {lo:+.3} .. {hi:+.3}){}",
                if failed > 0 {
                    format!(", {failed} failed")
                } else {
                    String::new()
                }
            )?,
            _ => writeln!(say, "  {start:<28} {shown:<18} no exponent: {failure}")?,
        }
        curves.push(LyapunovCurve {
            label: format!("{start}: {shown}"),
            class_code: row.result.as_ref().map_or(6, |r| class_code(r) as i64),
            drive: record.of == LyapunovOf::Drive,
            running: record
                .directions
                .iter()
                .map(|d| d.running.clone())
                .collect(),
        });
    }
    f.flush()?;
    running.flush()?;
    mfprc_figures::lyapunov_figures(
        dir,
        &LyapunovChart {
            curves,
            size: l.size,
        },
        note,
    )?;
    Ok(())
}
