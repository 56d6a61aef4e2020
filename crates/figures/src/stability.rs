//! Beyond the paper: a `stability` study (basin stability). Each attractor's basin fraction
//! with its 95 % interval against the number of samples (the interval should shrink as the
//! samples grow), and how soon the loops were identified on their attractor.

use std::path::Path;

use mfprc_attractor::BasinFraction;
use plotters::style::RGBColor;

use crate::error::Result;
use crate::panels::*;
use crate::style::*;

/// One attractor of a stability study, for its colour and legend.
#[derive(Debug, Clone)]
pub struct StabilityAttractor {
    /// Its label (`attractor_label`).
    pub label: String,
    /// The catalogue numbers of its loops (empty without a catalogue), named in the legend.
    pub catalog: Vec<usize>,
    /// Its class code (`mfprc_attractor::class_code`).
    pub class_code: i64,
    /// The closed-loop step at which each of its loops was identified by early
    /// identification (empty without it), sorted.
    pub identified_at: Vec<usize>,
}

/// A stability study's figures' data.
#[derive(Debug, Clone)]
pub struct StabilityChart {
    /// The attractors, in legend order.
    pub attractors: Vec<StabilityAttractor>,
    /// Fractions at each sample size (`basin_fractions`).
    pub fractions: Vec<BasinFraction>,
    /// Samples in all.
    pub samples: usize,
    /// Closed-loop steps of each loop.
    pub steps: usize,
}

/// A trained attractor keeps its class colour; the `k`-th untrained one takes colour `k` of
/// the 20-colour palette (attractors on one face, or of one class, stay apart).
fn color_of(a: &StabilityAttractor, k: usize) -> RGBColor {
    match a.class_code {
        0 | 1 | 7.. => class_color(a.class_code),
        _ => FACE_PALETTE[(k + 4) % FACE_PALETTE.len()],
    }
}

/// Writes `stability.png` / `stability.svg`.
pub fn stability_figures(dir: &Path, chart: &StabilityChart, note: &str) -> Result<()> {
    let mut fractions = Vec::new();
    let mut times = Vec::new();
    let mut untrained = 0;
    for a in &chart.attractors {
        let color = color_of(a, untrained);
        if !matches!(a.class_code, 0 | 1 | 7..) {
            untrained += 1;
        }
        let of = |f: fn(&BasinFraction) -> f64| -> Vec<(f64, f64)> {
            chart
                .fractions
                .iter()
                .filter(|b| b.attractor == a.label && b.samples > 0)
                .map(|b| ((b.samples as f64).log10(), f(b)))
                .collect()
        };
        let name = with_ids(&a.label, &a.catalog);
        let mut line = Curve::line(name.clone(), of(|b| b.fraction), color);
        line.width = 2;
        // Dots too: a study below 400 samples has one sample size, a line of one point.
        line.dots = true;
        fractions.push(line);
        for edge in [of(|b| b.low), of(|b| b.high)] {
            let mut c = Curve::line("", edge, color);
            c.alpha = 0.5;
            fractions.push(c);
        }
        if !a.identified_at.is_empty() {
            // The share of all samples that reached this attractor and were identified by t.
            let n = chart.samples.max(1) as f64;
            let points = a
                .identified_at
                .iter()
                .enumerate()
                .map(|(i, &t)| (t as f64, (i + 1) as f64 / n))
                .collect();
            let mut c = Curve::line(name.clone(), points, color);
            c.width = 2;
            times.push(c);
        }
    }
    let time_title = if times.is_empty() {
        "identification times: not measured (run with --early-stop)".to_string()
    } else {
        "samples identified on each attractor by closed-loop step t".to_string()
    };
    let panels = vec![
        Panel {
            title: "basin fraction, 95 % Wilson interval (thin lines)".into(),
            x_label: "log10 samples".into(),
            y_label: "fraction".into(),
            curves: fractions,
            y_range: Some((0.0, 1.0)),
            ..Panel::default()
        },
        Panel {
            title: time_title,
            x_label: "closed-loop step t".into(),
            y_label: "fraction of samples".into(),
            curves: times,
            x_range: Some((0.0, chart.steps as f64)),
            y_range: Some((0.0, 1.0)),
            integer_x_labels: true,
            ..Panel::default()
        },
    ];
    save(
        dir,
        "stability",
        &Grid {
            title: format!(
                "Basin stability: {} random drives from random faces\n{note}",
                chart.samples
            ),
            rows: vec![Row {
                title: None,
                panels,
            }],
            panel: (620, 460),
        },
    )
}
