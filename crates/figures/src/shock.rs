//! Beyond the paper: a `shock` search (minimal critical shock). Each ray's bracket of the
//! smallest push that leaves the trained attractor, by node and direction, coloured by the
//! attractor it leads to; and where on the grid of nodes and directions each destination lies.

use std::path::Path;

use plotters::style::RGBColor;

use crate::error::Result;
use crate::panels::*;
use crate::style::*;

/// One ray's result.
#[derive(Debug, Clone)]
pub struct ShockRayResult {
    /// The node pushed.
    pub node: u8,
    /// The direction's azimuth, degrees.
    pub azimuth: f64,
    /// Largest magnitude that stayed, N s.
    pub stays: f64,
    /// Smallest magnitude that left, N s (None: none up to the maximum).
    pub leaves: Option<f64>,
    /// Index into [`ShockChart::destinations`] of the attractor `leaves` led to.
    pub destination: Option<usize>,
}

/// One attractor a shock led to.
#[derive(Debug, Clone)]
pub struct ShockDestination {
    /// Its name (`#2 A`, with its catalogue number; `diverged`).
    pub label: String,
    /// Its class code (`mfprc_attractor::class_code`).
    pub class_code: i64,
}

/// A shock search's figure data.
#[derive(Debug, Clone)]
pub struct ShockChart {
    /// The source attractor's name (`#1 B`) and where it starts (`s_B^I`).
    pub source: String,
    /// The rays, nodes outer.
    pub rays: Vec<ShockRayResult>,
    /// The destinations, in legend order.
    pub destinations: Vec<ShockDestination>,
    /// The largest magnitude tried, N s.
    pub max_impulse: f64,
}

/// A trained attractor keeps its class colour, a divergence is grey, the `k`-th other
/// destination takes colour `k` of the 20-colour palette.
fn color_of(d: &ShockDestination, k: usize) -> RGBColor {
    match d.class_code {
        0 | 1 | 7.. => class_color(d.class_code),
        5 => COLOR_GREY,
        _ => FACE_PALETTE[(k + 4) % FACE_PALETTE.len()],
    }
}

/// Writes `shock.png` / `shock.svg`.
pub fn shock_figures(dir: &Path, chart: &ShockChart, note: &str) -> Result<()> {
    let mut colors = Vec::with_capacity(chart.destinations.len());
    let mut untrained = 0;
    for d in &chart.destinations {
        colors.push(color_of(d, untrained));
        if !matches!(d.class_code, 0 | 1 | 5 | 7..) {
            untrained += 1;
        }
    }
    // Ray x: the node, with its azimuths spread over the unit after it.
    let x_of = |r: &ShockRayResult| f64::from(r.node) + r.azimuth / 360.0 * 0.9;
    let mut brackets = Vec::new();
    let mut grid_marks = Vec::new();
    for (k, d) in chart.destinations.iter().enumerate() {
        let mine: Vec<&ShockRayResult> = chart
            .rays
            .iter()
            .filter(|r| r.destination == Some(k))
            .collect();
        let mut first = true;
        for r in &mine {
            let Some(leaves) = r.leaves else { continue };
            let x = x_of(r);
            let mut c = Curve::line(
                if first {
                    d.label.clone()
                } else {
                    String::new()
                },
                vec![(x, r.stays), (x, leaves)],
                colors[k],
            );
            c.width = 3;
            first = false;
            brackets.push(c);
            grid_marks.push(Mark {
                at: (r.azimuth, f64::from(r.node)),
                color: colors[k],
                shape: MarkShape::Dot,
            });
        }
    }
    for r in chart.rays.iter().filter(|r| r.leaves.is_none()) {
        grid_marks.push(Mark {
            at: (r.azimuth, f64::from(r.node)),
            color: COLOR_GREY,
            shape: MarkShape::Cross,
        });
    }
    let left = chart.rays.iter().filter(|r| r.leaves.is_some()).count();
    let rows = vec![Row {
        title: None,
        panels: vec![
            Panel {
                title: format!(
                    "bracket (stays, leaves] of the smallest push that leaves {}, per ray",
                    chart.source
                ),
                x_label: "node (azimuths 0-315 degrees within each)".into(),
                y_label: "impulse (N s)".into(),
                curves: brackets,
                y_range: Some((0.0, chart.max_impulse * 1.05)),
                x_range: Some((-0.5, 12.0)),
                integer_x_labels: true,
                ..Panel::default()
            },
            Panel {
                title: format!(
                    "destination at the threshold ({left} of {} rays leave; x: stays up to {} N s)",
                    chart.rays.len(),
                    chart.max_impulse
                ),
                x_label: "azimuth (degrees from +x)".into(),
                y_label: "node".into(),
                marks: grid_marks,
                y_range: Some((-0.5, 11.5)),
                x_range: Some((-20.0, 340.0)),
                integer_y_labels: Some(12),
                ..Panel::default()
            },
        ],
    }];
    save(
        dir,
        "shock",
        &Grid {
            title: format!("Minimal critical shock from {}\n{note}", chart.source),
            rows,
            panel: (640, 440),
        },
    )
}
