//! The report of a `continuation` study (`mfprc_attractor::continuation`): `branches.csv`
//! (each branch's birth, end and parent), `continuation.csv` (every branch at every value:
//! label, basin fraction with its 95 % interval, the starts that reached it), `chains.csv`
//! (the sweeps up and down, value by value), `hysteresis.csv`, `continuation.json` (all of
//! it), the printed summary, and `continuation.png`.

use std::io::Write;
use std::path::Path;

use anyhow::Context;
use mfprc_attractor::{
    CHAINS, CONTINUATION_TOLERANCE, ClosedLoopResult, ContinuationStart, Continued, Direction,
    StudySpec, class_code, continuation_branches, continuation_loops,
};
use mfprc_figures::{ContinuationBranch, ContinuationChain, ContinuationChart};

use crate::catalog_store::{CatalogStore, ids_cell};
use crate::files::{StudyRow, opt};

/// `y1`'s extrema of a loop, or its tail's last `y1` for a fixed point (which has none).
fn y1_extrema(r: &ClosedLoopResult) -> Vec<f64> {
    if r.diverged.is_some() {
        return Vec::new();
    }
    let mut out: Vec<f64> = r.y1_maxima.iter().chain(&r.y1_minima).copied().collect();
    if out.is_empty() {
        out.extend(r.tail.last().map(|y| y[0]));
    }
    out
}

/// `min..max` of `values`, empty for none.
fn span(values: &[f64]) -> (String, String) {
    if values.is_empty() {
        return (String::new(), String::new());
    }
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (lo.to_string(), hi.to_string())
}

/// The starts of a branch point, for people: `up from s_B^I; s_B^I; 3 of 16 draws`.
fn describe_starts(starts: &[ContinuationStart], samples: usize) -> String {
    let mut parts: Vec<String> = starts
        .iter()
        .filter(|s| !matches!(s, ContinuationStart::Draw { .. }))
        .map(|s| s.describe())
        .collect();
    let draws = starts.len() - parts.len();
    if draws > 0 {
        parts.push(format!("{draws} of {samples} draws"));
    }
    parts.join("; ")
}

/// Branches named in the figure's legends (all are in `branches.csv`).
const LEGEND: usize = 12;

fn create(dir: &Path, name: &str) -> anyhow::Result<std::io::BufWriter<std::fs::File>> {
    crate::files::create_file(&dir.join(name))
}

/// Writes the files and figure of a `continuation` study and prints its branches. With the
/// subject's `catalog`, `continuation.csv` and `branches.csv` gain a `catalog` column: the
/// attractor each branch point's representative loop is in (looked up, not filed: a chain's
/// later loops are not jobs of their own), and a branch's numbers over its points.
pub fn report_continuation(
    dir: &Path,
    spec: &StudySpec,
    rows: &[StudyRow],
    catalog: Option<&CatalogStore>,
    note: &str,
    say: &mut dyn Write,
) -> anyhow::Result<()> {
    let mut results: Vec<Option<&ClosedLoopResult>> = vec![None; spec.job_count()];
    for r in rows {
        if let Some(slot) = results.get_mut(r.job as usize) {
            *slot = r.result.as_ref();
        }
    }
    let loops = continuation_loops(spec, &results);
    let c = continuation_branches(spec, &loops, &CONTINUATION_TOLERANCE);
    let param = spec.sweep_param;
    // Each point's catalogue number (None without a catalogue or a match).
    let point_ids: Vec<Option<usize>> = c
        .points
        .iter()
        .map(|p| catalog.and_then(|k| k.catalog.find(p.features.as_ref()?)))
        .collect();
    let column = if catalog.is_some() { ",catalog" } else { "" };

    let mut f = create(dir, "branches.csv")?;
    writeln!(
        f,
        "branch,label,parent,first_{0},last_{0}{column}",
        param.as_str()
    )?;
    for b in &c.branches {
        write!(
            f,
            "{},{},{},{},{}",
            b.id,
            b.label,
            b.parent.map_or_else(String::new, |p| p.to_string()),
            c.values[b.first],
            c.values[b.last]
        )?;
        if catalog.is_some() {
            let mut ids: Vec<usize> = c
                .points
                .iter()
                .zip(&point_ids)
                .filter(|(p, _)| p.branch == b.id)
                .filter_map(|(_, id)| *id)
                .collect();
            ids.sort_unstable();
            ids.dedup();
            write!(f, ",{}", ids_cell(&ids))?;
        }
        writeln!(f)?;
    }
    f.flush()?;

    let mut f = create(dir, "continuation.csv")?;
    writeln!(
        f,
        "{},branch,label,draws,fraction,ci_low,ci_high,y1_min,y1_max,speed,starts{column}",
        param.as_str()
    )?;
    for (p, id) in c.points.iter().zip(&point_ids) {
        let (lo, hi) = p
            .features
            .as_ref()
            .map_or((String::new(), String::new()), |f| {
                (f.range[0][0].to_string(), f.range[0][1].to_string())
            });
        let speed = p
            .features
            .as_ref()
            .map_or_else(String::new, |f| f.speed.to_string());
        write!(
            f,
            "{},{},{},{},{},{},{},{lo},{hi},{speed},{}",
            p.value,
            p.branch,
            p.label,
            p.draws,
            p.fraction,
            p.low,
            p.high,
            describe_starts(&p.starts, c.samples)
        )?;
        if catalog.is_some() {
            write!(f, ",{}", opt(*id))?;
        }
        writeln!(f)?;
    }
    f.flush()?;

    let mut f = create(dir, "chains.csv")?;
    writeln!(
        f,
        "chain,step,{},branch,attractor,y1_min,y1_max,final_bottom_face",
        param.as_str()
    )?;
    let mut chain_series = Vec::new();
    for (index, &(target, direction)) in CHAINS.iter().enumerate() {
        let name = ContinuationStart::Chain { index }.describe();
        let mut extrema = Vec::new();
        let mut step = 0;
        for l in loops
            .iter()
            .filter(|l| l.start == ContinuationStart::Chain { index })
        {
            let Some(r) = l.result else { continue };
            let ext = y1_extrema(r);
            let (lo, hi) = span(&ext);
            let value = c.values[l.value];
            extrema.extend(ext.iter().map(|&y| (value, y)));
            writeln!(
                f,
                "{name},{step},{value},{},{},{lo},{hi},{}",
                c.chains[index][l.value].map_or_else(String::new, |b| b.to_string()),
                mfprc_attractor::attractor_label(r),
                r.final_bottom_face
                    .map_or_else(String::new, |x| x.to_string())
            )?;
            step += 1;
        }
        chain_series.push(ContinuationChain {
            label: name,
            target: usize::from(target == mfprc_reservoir::TargetId::B),
            up: direction == Direction::Up,
            extrema,
        });
    }
    f.flush()?;

    let mut f = create(dir, "hysteresis.csv")?;
    writeln!(
        f,
        "from,{0}_low,{0}_high,up_branch,up_label,down_branch,down_label",
        param.as_str()
    )?;
    for w in &c.hysteresis {
        writeln!(
            f,
            "s_{}^I,{},{},{},{},{},{}",
            w.target, w.values[0], w.values[1], w.up.0, w.up.1, w.down.0, w.down.1
        )?;
    }
    f.flush()?;
    let json = serde_json::to_string_pretty(&c).context("encoding continuation.json")?;
    std::fs::write(dir.join("continuation.json"), json + "\n")
        .with_context(|| format!("writing {}", dir.join("continuation.json").display()))?;

    print_summary(spec, &c, say)?;

    // The legend names the branches that matter most: the longest-lived, then the largest.
    let mut rank: Vec<(usize, usize, u64)> = c
        .branches
        .iter()
        .map(|b| {
            let peak = c
                .points
                .iter()
                .filter(|p| p.branch == b.id)
                .map(|p| p.draws)
                .max()
                .unwrap_or(0);
            (b.id, b.last - b.first, peak as u64)
        })
        .collect();
    rank.sort_by_key(|&(id, span, peak)| (std::cmp::Reverse((span, peak)), id));
    let named: Vec<usize> = rank.iter().take(LEGEND).map(|r| r.0).collect();
    let branches = c
        .branches
        .iter()
        .map(|b| {
            let mine = || c.points.iter().filter(|p| p.branch == b.id);
            let first = loops.iter().find_map(|l| {
                let r = l.result?;
                mine()
                    .any(|p| p.value_index == l.value && p.starts.contains(&l.start))
                    .then_some(r)
            });
            let extrema = loops
                .iter()
                .filter(|l| !matches!(l.start, ContinuationStart::Chain { .. }))
                .filter(|l| mine().any(|p| p.value_index == l.value && p.starts.contains(&l.start)))
                .filter_map(|l| l.result.map(|r| (c.values[l.value], y1_extrema(r))))
                .flat_map(|(v, ext)| ext.into_iter().map(move |y| (v, y)))
                .collect();
            ContinuationBranch {
                label: if named.contains(&b.id) {
                    format!("#{} {}", b.id, b.label)
                } else {
                    String::new()
                },
                class_code: first.map_or(6, |r| class_code(r) as i64),
                fractions: mine()
                    .map(|p| (p.value, p.fraction, p.low, p.high))
                    .collect(),
                extrema,
            }
        })
        .collect();
    let note = if c.branches.len() > LEGEND {
        format!(
            "{note}; {} branches, the {LEGEND} longest named (all in branches.csv)",
            c.branches.len()
        )
    } else {
        note.to_string()
    };
    mfprc_figures::continuation_figures(
        dir,
        &ContinuationChart {
            param: param.as_str().to_string(),
            unit: param.unit().to_string(),
            samples: c.samples,
            branches,
            chains: chain_series,
        },
        &note,
    )?;
    Ok(())
}

fn print_summary(spec: &StudySpec, c: &Continued, say: &mut dyn Write) -> anyhow::Result<()> {
    let param = spec.sweep_param;
    let unit = param.unit();
    let (lo, hi) = (c.values[0], c.values[c.values.len() - 1]);
    writeln!(
        say,
        "continuation over {} {lo}..{hi} {unit} ({} values, {} draws each, seed {}): {} branches",
        param.as_str(),
        c.values.len(),
        c.samples,
        spec.seed,
        c.branches.len()
    )?;
    for b in &c.branches {
        let mine: Vec<_> = c.points.iter().filter(|p| p.branch == b.id).collect();
        let peak = mine.iter().map(|p| p.fraction).fold(0.0, f64::max);
        let born = match b.parent {
            Some(p) => format!("split from #{p} at"),
            None if b.first == 0 => "from".to_string(),
            None => "born at".to_string(),
        };
        let end = if b.last + 1 == c.values.len() {
            format!("to {}", c.values[b.last])
        } else {
            format!("ends at {}", c.values[b.last])
        };
        let labels: Vec<&str> = {
            let mut l: Vec<&str> = Vec::new();
            for p in &mine {
                if !l.contains(&p.label.as_str()) {
                    l.push(&p.label);
                }
            }
            l
        };
        writeln!(
            say,
            "  #{:<3} {born} {} {end}: {}; largest basin fraction {peak:.3}",
            b.id,
            c.values[b.first],
            labels.join(", ")
        )?;
    }
    if c.hysteresis.is_empty() {
        writeln!(
            say,
            "  hysteresis: none (the sweeps up and down from each trained state agree)"
        )?;
    }
    for w in &c.hysteresis {
        writeln!(
            say,
            "  hysteresis from s_{}^I over {}..{} {unit}: up on #{} {}, down on #{} {}",
            w.target, w.values[0], w.values[1], w.up.0, w.up.1, w.down.0, w.down.1
        )?;
    }
    Ok(())
}
