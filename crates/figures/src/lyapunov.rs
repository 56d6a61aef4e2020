//! Beyond the paper: a `lyapunov` study. Each job's running finite-time exponent against the
//! time measured, one line per perturbation direction (their spread is the finite-time
//! uncertainty, their flattening the convergence): the closed loops on their attractors, and
//! the training drives' conditional exponents.

use std::path::Path;

use crate::error::Result;
use crate::panels::*;
use crate::style::*;

/// One job's running exponents.
#[derive(Debug, Clone)]
pub struct LyapunovCurve {
    /// Its legend name (start and attractor).
    pub label: String,
    /// Its class code (`mfprc_attractor::class_code`).
    pub class_code: i64,
    /// A drive's conditional exponent (else a closed loop's).
    pub drive: bool,
    /// Per direction, `[seconds, exponent so far]`.
    pub running: Vec<Vec<[f64; 2]>>,
}

/// A lyapunov study's figure data.
#[derive(Debug, Clone)]
pub struct LyapunovChart {
    /// The jobs.
    pub curves: Vec<LyapunovCurve>,
    /// The renormalisation distance.
    pub size: f64,
}

/// Writes `lyapunov.png` / `lyapunov.svg`.
pub fn lyapunov_figures(dir: &Path, chart: &LyapunovChart, note: &str) -> Result<()> {
    let panel = |drive: bool| {
        let mut curves = Vec::new();
        for (k, c) in chart.curves.iter().filter(|c| c.drive == drive).enumerate() {
            let color = match c.class_code {
                0 | 1 | 7.. => class_color(c.class_code),
                // Every other palette colour: its neighbours are light and dark of one hue.
                _ => FACE_PALETTE[(2 * k + 4) % FACE_PALETTE.len()],
            };
            for (i, run) in c.running.iter().enumerate() {
                let mut line = Curve::line(
                    if i == 0 {
                        c.label.clone()
                    } else {
                        String::new()
                    },
                    run.iter().map(|p| (p[0], p[1])).collect(),
                    color,
                );
                line.width = 2;
                curves.push(line);
            }
        }
        // The zero line: periodic orbits sit on it, fixed points and forgetting drives below.
        let end = chart
            .curves
            .iter()
            .flat_map(|c| c.running.iter().flatten())
            .map(|p| p[0])
            .fold(0.0, f64::max);
        let mut zero = Curve::line("", vec![(0.0, 0.0), (end, 0.0)], COLOR_GREY);
        zero.alpha = 0.6;
        curves.push(zero);
        Panel {
            title: if drive {
                "training drives: conditional exponent (negative: the body forgets its start)"
                    .into()
            } else {
                "closed loops on their attractors: largest exponent, one line per direction".into()
            },
            x_label: "time measured (s)".into(),
            y_label: "exponent so far (1/s)".into(),
            curves,
            ..Panel::default()
        }
    };
    save(
        dir,
        "lyapunov",
        &Grid {
            title: format!(
                "Finite-time Lyapunov exponents, renormalised to {} in r\n{note}",
                chart.size
            ),
            rows: vec![Row {
                title: None,
                panels: vec![panel(false), panel(true)],
            }],
            panel: (640, 440),
        },
    )
}
