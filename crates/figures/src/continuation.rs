//! Beyond the paper: a `continuation` study. Each branch's basin fraction against the
//! parameter, the `y1` extrema of every independent start coloured by branch (the paper's
//! Fig. 8(b) as branches, untrained attractors included), and the sweeps up and down from each
//! trained state, whose disagreement is hysteresis.

use std::path::Path;

use plotters::style::{BLACK, RGBColor};

use crate::error::Result;
use crate::panels::*;
use crate::style::*;

/// One branch of a continuation study.
#[derive(Debug, Clone)]
pub struct ContinuationBranch {
    /// Its legend: `#2 B`.
    pub label: String,
    /// The class code of its first point (`mfprc_attractor::class_code`), for its colour.
    pub class_code: i64,
    /// `(value, fraction, low, high)` at each value it exists at.
    pub fractions: Vec<(f64, f64, f64, f64)>,
    /// `(value, y1 extremum)` of its independent starts.
    pub extrema: Vec<(f64, f64)>,
}

/// One chain (a sweep up or down from a trained state).
#[derive(Debug, Clone)]
pub struct ContinuationChain {
    /// `up from s_B^I`.
    pub label: String,
    /// 0 for `s_A^I`, 1 for `s_B^I`.
    pub target: usize,
    /// Whether it sweeps up.
    pub up: bool,
    /// `(value, y1 extremum)` of its loops.
    pub extrema: Vec<(f64, f64)>,
}

/// A continuation study's figures' data.
#[derive(Debug, Clone)]
pub struct ContinuationChart {
    /// The parameter's name (`k_act`).
    pub param: String,
    /// Its unit (`N/m`; empty for none).
    pub unit: String,
    /// Draws per value.
    pub samples: usize,
    /// The branches, by id.
    pub branches: Vec<ContinuationBranch>,
    /// The four chains.
    pub chains: Vec<ContinuationChain>,
}

/// A trained branch keeps its class colour; the `k`-th untrained one takes colour `k` of the
/// 20-colour palette.
fn branch_color(code: i64, k: usize) -> RGBColor {
    match code {
        0 | 1 | 7.. => class_color(code),
        _ => FACE_PALETTE[(k + 4) % FACE_PALETTE.len()],
    }
}

/// Writes `continuation.png` / `continuation.svg`.
pub fn continuation_figures(dir: &Path, chart: &ContinuationChart, note: &str) -> Result<()> {
    let x_label = if chart.unit.is_empty() {
        chart.param.clone()
    } else {
        format!("{} ({})", chart.param, chart.unit)
    };
    let mut fractions = Vec::new();
    let mut extrema = Vec::new();
    let mut untrained = 0;
    for b in &chart.branches {
        let color = branch_color(b.class_code, untrained);
        if !matches!(b.class_code, 0 | 1 | 7..) {
            untrained += 1;
        }
        if chart.samples > 0 && b.fractions.iter().any(|f| f.1 > 0.0) {
            let of = |pick: fn(&(f64, f64, f64, f64)) -> f64| -> Vec<(f64, f64)> {
                b.fractions.iter().map(|f| (f.0, pick(f))).collect()
            };
            let mut line = Curve::line(b.label.clone(), of(|f| f.1), color);
            line.width = 2;
            // Dots too: a branch that lives at one value has no line.
            let mut dots = Curve::line("", of(|f| f.1), color);
            dots.dots = true;
            dots.width = 3;
            fractions.extend([line, dots]);
            for edge in [of(|f| f.2), of(|f| f.3)] {
                let mut c = Curve::line("", edge, color);
                c.alpha = 0.4;
                fractions.push(c);
            }
        }
        if !b.extrema.is_empty() {
            let mut c = Curve::line(b.label.clone(), b.extrema.clone(), color);
            c.dots = true;
            c.width = 3;
            extrema.push(c);
        }
    }
    let chain_panel = |target: usize| {
        let mut curves = Vec::new();
        for c in chart.chains.iter().filter(|c| c.target == target) {
            let mut curve = Curve::line(
                c.label.clone(),
                c.extrema.clone(),
                if c.up {
                    class_color(target as i64)
                } else {
                    BLACK
                },
            );
            curve.dots = true;
            curve.width = if c.up { 5 } else { 2 };
            curves.push(curve);
        }
        let name = if target == 0 { "A" } else { "B" };
        Panel {
            title: format!(
                "from s_{name}^I, each value from the one before: y1 extrema (up: large, down: small)"
            ),
            x_label: x_label.clone(),
            y_label: "y1".into(),
            curves,
            ..Panel::default()
        }
    };
    let fraction_title = if chart.samples == 0 {
        "basin fractions: no draws (samples 0)".to_string()
    } else {
        format!(
            "basin fraction of {} draws per value, 95 % Wilson interval (thin)",
            chart.samples
        )
    };
    let rows = vec![
        Row {
            title: None,
            panels: vec![
                Panel {
                    title: fraction_title,
                    x_label: x_label.clone(),
                    y_label: "fraction".into(),
                    curves: fractions,
                    y_range: Some((0.0, 1.0)),
                    ..Panel::default()
                },
                Panel {
                    title: "y1 extrema of each independent start, by branch".into(),
                    x_label: x_label.clone(),
                    y_label: "y1".into(),
                    curves: extrema,
                    ..Panel::default()
                },
            ],
        },
        Row {
            title: None,
            panels: vec![chain_panel(0), chain_panel(1)],
        },
    ];
    save(
        dir,
        "continuation",
        &Grid {
            title: format!(
                "Continuation over {}: attractors as branches, sweeps up and down\n{note}",
                chart.param
            ),
            rows,
            panel: (640, 440),
        },
    )
}
