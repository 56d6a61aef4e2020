//! Fig. 10: the ACF of y and the power spectrum of y1 of each distinct attractor of a study,
//! with the classifier's threshold `delta_ACF` drawn in red, and the example attractors of a
//! bifurcation slice (Fig. 8d) in the (y1, y2) plane.

use std::path::Path;

use mfprc_attractor::{ClosedLoopResult, OutputSpectra};

use crate::error::Result;
use crate::panels::*;
use crate::style::*;

/// One attractor's spectra with what names it.
#[derive(Debug, Clone)]
pub struct AttractorSpectra {
    /// `mfprc_attractor::attractor_label` in the source study.
    pub label: String,
    /// The source study's job it was taken from.
    pub job: u64,
    pub spectra: OutputSpectra,
}

/// Highest frequency drawn, Hz (the phenotype bounds' 20 Hz and some room).
const MAX_DRAWN_HZ: f64 = 25.0;

/// Writes `spectra.png` / `spectra.svg`: one row per attractor, its ACF against the lag with
/// the threshold and its y1 power spectrum (log10) up to 25 Hz.
pub fn spectra_figures(
    dir: &Path,
    cases: &[AttractorSpectra],
    threshold: f64,
    min_lag: usize,
    note: &str,
) -> Result<()> {
    let mut rows = Vec::new();
    for case in cases {
        let s = &case.spectra;
        let acf: Vec<(f64, f64)> = s
            .acf
            .iter()
            .enumerate()
            .map(|(lag, &v)| (lag as f64, v))
            .collect();
        let max_lag = s.acf.len().saturating_sub(1).max(1) as f64;
        let mut acf_curves = vec![
            Curve::line("ACF", acf, COLOR_A),
            Curve::line(
                format!("delta_ACF = {threshold}"),
                vec![(0.0, threshold), (max_lag, threshold)],
                COLOR_PERIODIC,
            ),
        ];
        acf_curves[1].width = 2;
        let power: Vec<(f64, f64)> = s
            .frequencies_hz
            .iter()
            .zip(&s.power)
            .skip(1)
            .filter(|(f, p)| **f <= MAX_DRAWN_HZ && **p > 0.0)
            .map(|(&f, &p)| (f, p.log10()))
            .collect();
        let periodic = s.acf_peak.value > threshold;
        let title = format!(
            "{} (job {}): ACF peak {:.3}{} over lag > {}, {}",
            label_name(&case.label),
            case.job,
            s.acf_peak.value,
            s.acf_peak
                .lag
                .map_or_else(String::new, |l| format!(" at {l} steps")),
            min_lag.saturating_sub(1),
            if s.acf.is_empty() {
                "constant (no ACF)".to_string()
            } else if periodic {
                format!("above delta_ACF {threshold}")
            } else {
                format!("below delta_ACF {threshold}")
            }
        );
        rows.push(Row {
            title: Some(title),
            panels: vec![
                Panel {
                    title: format!("ACF of y over the final {} steps", s.samples),
                    x_label: "lag (steps)".into(),
                    y_label: "ACF".into(),
                    curves: acf_curves,
                    y_range: Some((-1.05, 1.05)),
                    x_range: Some((0.0, max_lag)),
                    integer_x_labels: true,
                    ..Panel::default()
                },
                Panel {
                    title: format!(
                        "power spectrum of y1 (dominant {})",
                        s.dominant_hz
                            .map_or_else(|| "none".to_string(), |f| format!("{f:.2} Hz"))
                    ),
                    x_label: "frequency (Hz)".into(),
                    y_label: "log10 power".into(),
                    curves: vec![Curve::line("", power, COLOR_B)],
                    x_range: Some((0.0, MAX_DRAWN_HZ)),
                    ..Panel::default()
                },
            ],
        });
    }
    save(
        dir,
        "spectra",
        &Grid {
            title: format!(
                "ACF and power spectrum of the {} distinct attractors\n{note}",
                cases.len()
            ),
            rows,
            panel: (620, 300),
        },
    )
}

/// One example attractor of a bifurcation slice: `k_act` and the two closed loops there.
#[derive(Debug, Clone)]
pub struct BifurcationExample {
    pub k_act: f64,
    /// From s_A^I and s_B^I (None: no result).
    pub results: [Option<ClosedLoopResult>; 2],
}

/// Writes `bifurcation-examples.png` / `.svg`: for each chosen `k_act`, the final outputs
/// from s_A^I and s_B^I in the (y1, y2) plane, coloured by class (Fig. 8d).
pub fn bifurcation_example_figures(
    dir: &Path,
    k_pas: f64,
    examples: &[BifurcationExample],
    note: &str,
) -> Result<()> {
    let mut rows = Vec::new();
    for e in examples {
        let panels = e
            .results
            .iter()
            .zip(["s_A^I", "s_B^I"])
            .map(|(r, ic)| match r {
                Some(r) => Panel {
                    title: format!("from {ic}: {}", short_outcome(r)),
                    x_label: "y1".into(),
                    y_label: "y2".into(),
                    curves: vec![Curve::line(
                        "",
                        r.tail.iter().map(|y| (y[0], y[1])).collect(),
                        result_color(r),
                    )],
                    ..Panel::default()
                },
                None => Panel {
                    title: format!("from {ic}: no result"),
                    ..Panel::default()
                },
            })
            .collect();
        rows.push(Row {
            title: Some(format!("k_act = {} N/m", e.k_act)),
            panels,
        });
    }
    save(
        dir,
        "bifurcation-examples",
        &Grid {
            title: format!(
                "Example attractors along the bifurcation slice at k_pas = {k_pas} N/m (final outputs)\n{note}"
            ),
            rows,
            panel: (420, 380),
        },
    )
}
