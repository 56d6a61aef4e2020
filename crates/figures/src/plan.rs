//! The figures of `mfprc reproduce --plan`: each closed-loop check's output against its
//! expected target over its last 2 s, every check's output in the (y1, y2) plane over the
//! targets, and the centre of mass of every segment and check seen from above.

use std::path::Path;

use mfprc_reservoir::Target;

use crate::chart::{Chart, PALETTE, Series, save};
use crate::error::Result;
use crate::reproduce::{EvaluationTrace, flat_note, output_series};

/// One recorded check or segment of a plan.
#[derive(Debug)]
pub struct PlanTrace<'a> {
    /// Its name in the plan.
    pub name: &'a str,
    /// What it recorded.
    pub trace: &'a EvaluationTrace,
    /// The target it expects (a check) or is driven by (a segment), and its position in the
    /// plan (its colour).
    pub target: Option<(usize, &'a Target)>,
    /// The class it ended in (checks), e.g. `A`, `periodic`.
    pub class: Option<&'a str>,
}

/// Writes `check_NAME` per check, `phase_plane` and `com_path` (PNG + SVG) in `dir`.
pub fn plan_figures(
    dir: &Path,
    segments: &[PlanTrace],
    checks: &[PlanTrace],
    targets: &[(&str, Target)],
) -> Result<()> {
    let check_labels: Vec<String> = checks
        .iter()
        .map(|c| format!("closed loop {}", c.name))
        .collect();
    for check in checks {
        let trace = check.trace;
        if trace.step.is_empty() {
            continue;
        }
        let series = output_series(
            trace,
            check.target.map(|(_, t)| t),
            ["d1 (expected)", "d2 (expected)"],
        );
        let flat = check
            .target
            .map_or(String::new(), |(_, t)| flat_note(trace, t));
        let class = check
            .class
            .map_or(String::new(), |c| format!(", class {c}"));
        save(
            dir,
            &format!("check_{}", check.name),
            &Chart {
                title: format!(
                    "closed loop {}{class}: output y (last 2 s){flat}",
                    check.name
                ),
                x_label: "time (s)",
                y_label: "u",
                series,
                equal_axes: false,
            },
            (1000, 500),
        )?;
    }
    let target_labels: Vec<String> = targets
        .iter()
        .map(|(name, _)| format!("target {name}"))
        .collect();
    let mut series = Vec::new();
    for (k, (_, target)) in targets.iter().enumerate() {
        series.push(Series {
            label: &target_labels[k],
            points: (0..1000)
                .map(|t| {
                    let d = target.at_step(t);
                    (d[0], d[1])
                })
                .collect(),
            color: PALETTE[k % PALETTE.len()],
            dashed: true,
            mark_last: false,
        });
    }
    // Each line in its target's colour; a check expecting none in one after the targets'.
    let colour = |k: usize, t: &PlanTrace| {
        PALETTE[t.target.map_or(targets.len() + k, |(i, _)| i) % PALETTE.len()]
    };
    for (k, check) in checks.iter().enumerate() {
        let tail = check.trace.y.len().saturating_sub(1000);
        series.push(Series {
            label: &check_labels[k],
            points: check.trace.y[tail..].iter().map(|y| (y[0], y[1])).collect(),
            color: colour(k, check),
            dashed: false,
            mark_last: true,
        });
    }
    save(
        dir,
        "phase_plane",
        &Chart {
            title: "readout output in the (y1, y2) plane, final 1000 steps of each check".into(),
            x_label: "y1",
            y_label: "y2",
            series,
            equal_axes: false,
        },
        (700, 700),
    )?;
    let path_labels: Vec<String> = segments
        .iter()
        .map(|s| format!("training {}", s.name))
        .chain(check_labels.iter().cloned())
        .collect();
    let series = segments
        .iter()
        .chain(checks)
        .enumerate()
        .map(|(k, s)| Series {
            label: &path_labels[k],
            points: s
                .trace
                .com
                .iter()
                .step_by(5)
                .map(|c| (c[0], c[1]))
                .collect(),
            color: colour(k, s),
            dashed: k < segments.len(),
            mark_last: k >= segments.len(),
        })
        .collect();
    save(
        dir,
        "com_path",
        &Chart {
            title: "centre of mass from above".into(),
            x_label: "x (m)",
            y_label: "y (m)",
            series,
            equal_axes: true,
        },
        (800, 800),
    )?;
    Ok(())
}
