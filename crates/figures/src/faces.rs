//! Fig. 5 (attractors grouped with the faces that reach them) and Fig. 3 (persistence).

use std::path::Path;

use mfprc_attractor::{ClosedLoopResult, attractor_label};
use plotters::prelude::*;

use crate::error::{Result, ensure};
use crate::panels::*;
use crate::style::*;

/// A dot where a curve ends (a fixed point is otherwise one pixel).
fn end_mark(points: &[(f64, f64)], color: RGBColor) -> Vec<Mark> {
    points
        .last()
        .map(|&at| Mark {
            at,
            color,
            shape: MarkShape::Dot,
        })
        .into_iter()
        .collect()
}

/// The three panels of one attractor: (y1, y2) plane and the two delay embeddings.
pub(crate) fn attractor_panels(
    r: &ClosedLoopResult,
    color: RGBColor,
    face: Option<u8>,
) -> Vec<Panel> {
    let names = [
        "y1-y2 plane".to_string(),
        format!("y1 delay embedding (tau = {DELAY})"),
        format!("y2 delay embedding (tau = {DELAY})"),
    ];
    let axes = [
        ("y1", "y2".to_string()),
        ("y1(t)", format!("y1(t + {DELAY})")),
        ("y2(t)", format!("y2(t + {DELAY})")),
    ];
    let status = match (&r.diverged, r.tail.is_empty()) {
        (Some(d), _) => Some(format!("diverged at step {}", d.step)),
        (None, true) => Some("no outputs".to_string()),
        (None, false) => None,
    };
    let from = face.map_or_else(String::new, |f| format!(" (face {f})"));
    let tail = &r.tail;
    let delayed = |c: usize| -> Vec<(f64, f64)> {
        tail.iter()
            .zip(tail.iter().skip(DELAY))
            .map(|(a, b)| (a[c], b[c]))
            .collect()
    };
    let data = [
        tail.iter().map(|y| (y[0], y[1])).collect::<Vec<_>>(),
        delayed(0),
        delayed(1),
    ];
    names
        .into_iter()
        .zip(axes)
        .zip(data)
        .map(|((name, (x_label, y_label)), points)| {
            let (title, curves, marks) = match &status {
                Some(s) => (format!("{name}: {s}"), Vec::new(), Vec::new()),
                None => {
                    // A fixed point is one pixel; mark where the output ended.
                    let marks = end_mark(&points, color);
                    let mut curve = Curve::line("", points, color);
                    // Thick polylines get miter spikes at the sharp turns of noisy data.
                    curve.width = 1;
                    (format!("{name}{from}"), vec![curve], marks)
                }
            };
            Panel {
                title,
                x_label: x_label.to_string(),
                y_label,
                curves,
                marks,
                ..Panel::default()
            }
        })
        .collect()
}

/// Fig. 5: one row per distinct attractor (grouped by `mfprc_attractor::attractor_label`),
/// with the (y1, y2) plane and delay embeddings of y1 and y2 from each result's `tail`, the
/// faces that reach it named in the row title, with the catalogue numbers of its loops when
/// `catalog` (one per result, or empty) has them. `note` (e.g. the clipping policy) goes in
/// the figure title. Writes `attractors.png` / `attractors.svg`.
pub fn faces_figures(
    dir: &Path,
    faces: &[u8],
    results: &[ClosedLoopResult],
    catalog: &[Option<usize>],
    note: &str,
) -> Result<()> {
    ensure!(
        faces.len() == results.len(),
        "faces figures: {} faces for {} results",
        faces.len(),
        results.len()
    );
    ensure!(
        catalog.is_empty() || catalog.len() == results.len(),
        "faces figures: {} catalogue numbers for {} results",
        catalog.len(),
        results.len()
    );
    let mut groups: Vec<(String, Vec<usize>)> = Vec::new();
    for (i, r) in results.iter().enumerate() {
        let label = attractor_label(r);
        match groups.iter_mut().find(|(l, _)| *l == label) {
            Some((_, members)) => members.push(i),
            None => groups.push((label, vec![i])),
        }
    }
    groups.sort_by_cached_key(|(label, _)| mfprc_attractor::label_order(label));
    let rows = groups
        .iter()
        .map(|(label, members)| {
            let first = &results[members[0]];
            let list = members
                .iter()
                .map(|&i| faces[i].to_string())
                .collect::<Vec<_>>()
                .join(", ");
            let noun = if members.len() == 1 { "face" } else { "faces" };
            let mut ids: Vec<usize> = members
                .iter()
                .filter_map(|&i| catalog.get(i).copied().flatten())
                .collect();
            ids.sort_unstable();
            ids.dedup();
            let numbers = first.classification.as_ref().map_or_else(String::new, |c| {
                format!(
                    "  (E_A {:.3}, E_B {:.3}, ACF {:.2})",
                    c.error_a.error, c.error_b.error, c.acf.value
                )
            });
            Row {
                title: Some(format!(
                    "{}: {noun} {list}{numbers}",
                    with_ids(&label_name(label), &ids)
                )),
                panels: attractor_panels(first, result_color(first), Some(faces[members[0]])),
            }
        })
        .collect();
    let grid = Grid {
        title: format!(
            "Closed loops from rest on {} bottom faces\n{note}",
            results.len()
        ),
        rows,
        panel: (360, 320),
    };
    save(dir, "attractors", &grid)
}

// ---------------------------------------------------------------------------------------
// Fig. 6: persistence of the trained attractors
// ---------------------------------------------------------------------------------------

/// Persistence (paper Fig. 6): the closed loops from `s_A^I` (`results[0]`) and `s_B^I`
/// (`results[1]`). Writes `persistence_outputs` (y1 and y2 over closed-loop step, from each
/// trace or else the tail), `persistence_plane` (the (y1, y2) plane of each tail) and, when
/// a trace was recorded, `persistence_com` (the COM xy paths), each `.png` / `.svg`. A row
/// names its loop's catalogue number when `catalog` (one per result, or empty) has it.
pub fn persistence_figures(
    dir: &Path,
    results: &[ClosedLoopResult],
    catalog: &[Option<usize>],
    note: &str,
) -> Result<()> {
    let heading = |i: usize, r: &ClosedLoopResult| {
        let id = catalog.get(i).copied().flatten();
        with_ids(
            &format!("from {}: {}", start_name(r), outcome(r)),
            id.as_slice(),
        )
    };

    let rows = results
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let color = start_color(r, i);
            let panels = output_series(r)
                .into_iter()
                .zip(["y1", "y2"])
                .map(|(points, name)| {
                    let title = if points.is_empty() {
                        format!("{name}: no outputs")
                    } else {
                        name.to_string()
                    };
                    Panel {
                        title,
                        x_label: "closed-loop step".into(),
                        y_label: name.into(),
                        integer_x_labels: true,
                        curves: vec![Curve::line("", points, color)],
                        ..Panel::default()
                    }
                })
                .collect();
            Row {
                title: Some(heading(i, r)),
                panels,
            }
        })
        .collect();
    save(
        dir,
        "persistence_outputs",
        &Grid {
            title: format!("Persistence of the trained attractors: outputs\n{note}"),
            rows,
            panel: (620, 280),
        },
    )?;

    let planes = results
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let color = start_color(r, i);
            let points: Vec<(f64, f64)> = r.tail.iter().map(|y| (y[0], y[1])).collect();
            let marks = end_mark(&points, color);
            let title = if points.is_empty() {
                format!("from {}: no outputs", start_name(r))
            } else {
                format!("from {}: {}", start_name(r), short_outcome(r))
            };
            let mut curve = Curve::line("", points, color);
            curve.width = 1;
            Panel {
                title,
                x_label: "y1".into(),
                y_label: "y2".into(),
                curves: vec![curve],
                marks,
                ..Panel::default()
            }
        })
        .collect();
    save(
        dir,
        "persistence_plane",
        &Grid {
            title: format!("Persistence: (y1, y2) over the final outputs\n{note}"),
            rows: vec![Row {
                title: None,
                panels: planes,
            }],
            panel: (420, 400),
        },
    )?;

    if results.iter().any(|r| !r.trace.is_empty()) {
        let panel = com_panel(
            "COM path (xy)",
            results
                .iter()
                .enumerate()
                .map(|(i, r)| {
                    (
                        format!("from {}: {}", start_name(r), short_outcome(r)),
                        com_path(r),
                        start_color(r, i),
                    )
                })
                .collect(),
        );
        save_panel(
            dir,
            "persistence_com",
            format!("Persistence: centre of mass seen from above\n{note}"),
            panel,
            (640, 600),
        )?;
    }
    Ok(())
}

/// A legend label, a path and its colour.
pub(crate) type LabelledPath = (String, Vec<(f64, f64)>, RGBColor);

/// COM xy paths, each with its start (ring) and end (dot) marked.
pub(crate) fn com_panel(title: &str, paths: Vec<LabelledPath>) -> Panel {
    let mut panel = Panel {
        title: title.into(),
        x_label: "x (m)".into(),
        y_label: "y (m)".into(),
        equal_axes: true,
        ..Panel::default()
    };
    for (label, points, color) in paths {
        if let (Some(&start), Some(&end)) = (points.first(), points.last()) {
            panel.marks.push(Mark {
                at: start,
                color,
                shape: MarkShape::Ring,
            });
            panel.marks.push(Mark {
                at: end,
                color,
                shape: MarkShape::Dot,
            });
        }
        let mut curve = Curve::line(label, points, color);
        curve.width = 2;
        panel.curves.push(curve);
    }
    panel
}

// ---------------------------------------------------------------------------------------
// Figs. 7 and 11: basins of attraction
// ---------------------------------------------------------------------------------------
