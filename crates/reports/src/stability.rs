//! The report of a `stability` study (basin stability, `mfprc_attractor::study_stability`):
//! `stability.csv` (each attractor's basin fraction and 95 % Wilson interval at 100, 400,
//! 1 600, ... samples and at all of them), `convergence.csv` (when its loops were identified),
//! the printed table, and `stability.png`.

use std::io::Write;
use std::path::Path;

use mfprc_attractor::{
    IdentifiedKind, StudySpec, basin_fractions, class_code, label_order, stability_prefixes,
};
use mfprc_figures::{StabilityAttractor, StabilityChart};

use crate::catalog_store::{ids_by_label, ids_cell};
use crate::files::StudyRow;

/// Writes the files and figure of a `stability` study and prints its fractions; `ids` are
/// the rows' catalogue numbers (empty without a catalogue; with one, `stability.csv` gains a
/// `catalog` column and the legend names them).
pub fn report_stability(
    dir: &Path,
    spec: &StudySpec,
    rows: &[StudyRow],
    ids: &[Option<usize>],
    note: &str,
    say: &mut dyn Write,
) -> anyhow::Result<()> {
    let labels: Vec<String> = rows.iter().map(|r| r.attractor.clone()).collect();
    let mut order = labels.clone();
    order.sort_by_key(|l| label_order(l));
    order.dedup();
    let prefixes = stability_prefixes(labels.len());
    let fractions = basin_fractions(&labels, &prefixes, &order);
    let label_ids = ids_by_label(rows, ids);
    let numbers = |label: &str| label_ids.get(label).cloned().unwrap_or_default();

    let path = dir.join("stability.csv");
    let mut f = crate::files::create_file(&path)?;
    let catalogued = !ids.is_empty();
    writeln!(
        f,
        "samples,attractor,count,fraction,ci_low,ci_high{}",
        if catalogued { ",catalog" } else { "" }
    )?;
    for b in &fractions {
        write!(
            f,
            "{},{},{},{},{},{}",
            b.samples, b.attractor, b.count, b.fraction, b.low, b.high
        )?;
        if catalogued {
            write!(f, ",{}", ids_cell(&numbers(&b.attractor)))?;
        }
        writeln!(f)?;
    }
    f.flush()?;

    let attractors: Vec<StabilityAttractor> = order
        .iter()
        .map(|label| {
            let mine: Vec<&StudyRow> = rows.iter().filter(|r| &r.attractor == label).collect();
            let first = mine.iter().find_map(|r| r.result.as_ref());
            let mut identified_at: Vec<usize> = mine
                .iter()
                .filter_map(|r| r.result.as_ref()?.early_stop)
                // A statistical stop is no convergence time: it comes a whole classifier
                // window (10 000 steps) and its checks after the loop settled, whenever that was.
                .filter(|e| e.kind != IdentifiedKind::Stationary)
                .map(|e| e.simulated_steps)
                .collect();
            identified_at.sort_unstable();
            StabilityAttractor {
                label: label.clone(),
                catalog: numbers(label),
                class_code: first.map_or(6, |r| class_code(r) as i64),
                identified_at,
            }
        })
        .collect();

    let path = dir.join("convergence.csv");
    let mut f = crate::files::create_file(&path)?;
    writeln!(
        f,
        "attractor,samples,identified,median_step,p90_step,max_step"
    )?;
    for a in &attractors {
        let n = labels.iter().filter(|l| **l == a.label).count();
        let at = &a.identified_at;
        let quantile = |q: f64| -> String {
            if at.is_empty() {
                return String::new();
            }
            let i = ((at.len() - 1) as f64 * q).round() as usize;
            at[i].to_string()
        };
        writeln!(
            f,
            "{},{n},{},{},{},{}",
            a.label,
            at.len(),
            quantile(0.5),
            quantile(0.9),
            quantile(1.0)
        )?;
    }
    f.flush()?;

    let n = labels.len();
    writeln!(
        say,
        "basin stability over {n} samples (seed {}): drives of {} steps from a random face, (p, q) uniform in [{}, {}] x [{}, {}]",
        spec.seed, spec.drive_steps, spec.p[0], spec.p[1], spec.q[0], spec.q[1]
    )?;
    for b in fractions.iter().filter(|b| b.samples == n) {
        writeln!(
            say,
            "  {:<18} {:>5} of {n}  {:.3}  95 % interval [{:.3}, {:.3}]{}",
            b.attractor,
            b.count,
            b.fraction,
            b.low,
            b.high,
            if catalogued {
                format!(
                    "  {}",
                    mfprc_figures::with_ids("catalogue", &numbers(&b.attractor))
                )
            } else {
                String::new()
            }
        )?;
    }
    if prefixes.len() > 1 {
        let widths: Vec<String> = prefixes
            .iter()
            .map(|&m| {
                let widest = fractions
                    .iter()
                    .filter(|b| b.samples == m)
                    .map(|b| b.high - b.low)
                    .fold(0.0, f64::max);
                format!("{m}: {widest:.3}")
            })
            .collect();
        writeln!(say, "  widest interval by samples: {}", widths.join(", "))?;
    }
    if spec.early_stop.is_none() {
        writeln!(
            say,
            "  identification times: not measured (run with --early-stop)"
        )?;
    }
    mfprc_figures::stability_figures(
        dir,
        &StabilityChart {
            attractors,
            fractions,
            samples: n,
            steps: spec.steps,
        },
        note,
    )?;
    Ok(())
}
