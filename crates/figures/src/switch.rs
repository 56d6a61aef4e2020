//! Fig. 6: behaviour switching by a scripted push.

use std::path::Path;

use mfprc_attractor::ClosedLoopResult;
use plotters::prelude::*;

use crate::error::Result;
use crate::faces::*;
use crate::panels::*;
use crate::style::*;

/// Switching (paper Sec. IV D): `results[0]` unperturbed, `results[1]` perturbed by pushes at
/// the closed-loop steps `push_steps`. Writes `switch` (y1, y2 and the bottom face over step,
/// dashed lines at the pushes) and, when a trace was recorded, `switch_com` (the COM xy
/// paths, pushes crossed), each `.png` / `.svg`.
pub fn switch_figures(
    dir: &Path,
    results: &[ClosedLoopResult],
    push_steps: &[usize],
    note: &str,
) -> Result<()> {
    let name = |i: usize| match i {
        0 => "unperturbed".to_string(),
        1 => "perturbed".to_string(),
        i => format!("run {i}"),
    };
    // The class colour tells where each run ended; the unperturbed reference is lighter.
    let style = |i: usize, r: &ClosedLoopResult| {
        let (alpha, width) = if i == 0 { (0.55, 1) } else { (1.0, 2) };
        (result_color(r), alpha, width)
    };
    let vlines: Vec<f64> = push_steps.iter().map(|&s| s as f64).collect();
    let series: Vec<[Vec<(f64, f64)>; 2]> = results.iter().map(output_series).collect();
    // One step axis for all three panels: the outputs and the pushes.
    let steps = series
        .iter()
        .flat_map(|s| s[0].iter().map(|p| p.0))
        .chain(vlines.iter().copied())
        .filter(|v| v.is_finite())
        .fold(None, |r: Option<(f64, f64)>, v| {
            Some(r.map_or((v, v), |(lo, hi)| (lo.min(v), hi.max(v))))
        })
        .map(pad);

    let mut outputs = [0, 1].map(|c| Panel {
        title: format!("y{}", c + 1),
        x_label: "closed-loop step".into(),
        y_label: format!("y{}", c + 1),
        vlines: vlines.clone(),
        x_range: steps,
        integer_x_labels: true,
        ..Panel::default()
    });
    let mut faces = Panel {
        title: "bottom face (three touching nodes)".into(),
        x_label: "closed-loop step".into(),
        y_label: "face".into(),
        vlines: vlines.clone(),
        x_range: steps,
        integer_x_labels: true,
        y_range: Some((0.5, 20.5)),
        integer_y_labels: Some(20),
        ..Panel::default()
    };
    for (i, (r, series)) in results.iter().zip(series).enumerate() {
        let (color, alpha, width) = style(i, r);
        let label = format!("{}: {}", name(i), short_outcome(r));
        for (panel, points) in outputs.iter_mut().zip(series) {
            panel.curves.push(Curve {
                label: label.clone(),
                points,
                color,
                alpha,
                width,
                dots: false,
            });
        }
        // Runs side by side: shift each a little so coinciding faces stay visible.
        let offset = if results.len() > 1 {
            0.3 * (i as f64 / (results.len() - 1) as f64 - 0.5)
        } else {
            0.0
        };
        let points = r
            .trace
            .iter()
            .filter_map(|t| touch_face(t.touch).map(|f| (t.step as f64, f64::from(f) + offset)))
            .collect();
        // No legend here: it would hide faces; the output panels above name the runs.
        faces.curves.push(Curve {
            label: String::new(),
            points,
            color,
            alpha,
            width: 2,
            dots: true,
        });
    }
    let [y1, y2] = outputs;
    let rows = [y1, y2, faces]
        .into_iter()
        .map(|p| Row {
            title: None,
            panels: vec![p],
        })
        .collect();
    save(
        dir,
        "switch",
        &Grid {
            title: format!("Switching attractors by pushes\n{note}"),
            rows,
            panel: (1100, 300),
        },
    )?;

    if results.iter().any(|r| !r.trace.is_empty()) {
        let mut panel = com_panel(
            "COM path (xy); pushes crossed",
            results
                .iter()
                .enumerate()
                .map(|(i, r)| {
                    (
                        format!("{}: {}", name(i), short_outcome(r)),
                        com_path(r),
                        style(i, r).0,
                    )
                })
                .collect(),
        );
        if let Some(perturbed) = results.get(1) {
            for &s in push_steps {
                if let Some(t) = perturbed.trace.iter().find(|t| t.step >= s) {
                    panel.marks.push(Mark {
                        at: (t.com[0], t.com[1]),
                        color: BLACK,
                        shape: MarkShape::Cross,
                    });
                }
            }
        }
        save_panel(
            dir,
            "switch_com",
            format!("Switching: centre of mass seen from above\n{note}"),
            panel,
            (640, 600),
        )?;
    }
    Ok(())
}
