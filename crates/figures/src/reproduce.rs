//! The figures of `mfprc reproduce` (in the spirit of the paper's Fig. 3): each closed loop's
//! output against its target and four reservoir channels over its last 2 s, the readout's
//! output in the (y1, y2) plane over the targets, and the centre of mass seen from above.

use std::path::Path;

use mfprc_reservoir::{RESERVOIR_STEP_SECONDS, Target};

use crate::chart::{Chart, PALETTE, Series, save};
use crate::error::Result;

/// What one open or closed loop recorded, per control step.
#[derive(Debug, Default)]
pub struct EvaluationTrace {
    /// The control step.
    pub step: Vec<u64>,
    /// The motor command.
    pub u: Vec<[f64; 2]>,
    /// The readout's output (NaN in the open loop, which has none).
    pub y: Vec<[f64; 2]>,
    /// The centre of mass.
    pub com: Vec<[f64; 3]>,
    /// The reservoir channels, [`EvaluationTrace::dim`] per step one step after the other:
    /// every cable's length, then every cable's rate.
    pub r: Vec<f64>,
    /// Reservoir channels per step (48 on the six-bar; 0 before the first step).
    pub dim: usize,
}

impl EvaluationTrace {
    /// Appends one control step: its centre of mass `com` and reservoir `r` (the body's
    /// channels; every step has as many).
    pub fn push(&mut self, step: u64, com: [f64; 3], r: &[f64], u: [f64; 2], y: [f64; 2]) {
        self.step.push(step);
        self.u.push(u);
        self.y.push(y);
        self.com.push(com);
        self.dim = r.len();
        self.r.extend_from_slice(r);
    }

    /// Channel `channel` (0-based) of step `n`.
    pub fn channel(&self, n: usize, channel: usize) -> f64 {
        self.r[n * self.dim + channel]
    }
}

/// The reservoir channels the figures show: the first and sixth cable's lengths and their
/// rates (r1, r6, r25, r30 on the six-bar's 24 cables), clamped to a body's cables.
fn shown_channels(dim: usize) -> Vec<(usize, String, &'static str)> {
    let cables = dim / 2;
    let second = 5.min(cables.saturating_sub(1));
    let mut channels = vec![(0, "length"), (second, "length")];
    channels.dedup();
    let rates: Vec<_> = channels
        .iter()
        .map(|&(c, _)| (cables + c, "velocity"))
        .collect();
    channels.extend(rates);
    channels
        .into_iter()
        .map(|(c, kind)| (c, format!("r{} ({kind})", c + 1), kind))
        .collect()
}

/// The last 2 s of a closed loop's outputs, each followed by its target's channel (dashed,
/// labelled `target_labels`) when it has one.
pub(crate) fn output_series<'a>(
    trace: &EvaluationTrace,
    target: Option<&Target>,
    target_labels: [&'a str; 2],
) -> Vec<Series<'a>> {
    let tail = trace.step.len().saturating_sub(200);
    let time = |n: usize| trace.step[n] as f64 * RESERVOIR_STEP_SECONDS;
    let mut series = Vec::new();
    for ch in 0..2 {
        series.push(Series {
            label: ["y1", "y2"][ch],
            points: (tail..trace.step.len())
                .map(|n| (time(n), trace.y[n][ch]))
                .collect(),
            color: PALETTE[ch],
            dashed: false,
            mark_last: false,
        });
        if let Some(target) = target {
            series.push(Series {
                label: target_labels[ch],
                points: (tail..trace.step.len())
                    .map(|n| (time(n), target.at_step(trace.step[n] as i64)[ch]))
                    .collect(),
                color: PALETTE[ch],
                dashed: true,
                mark_last: false,
            });
        }
    }
    series
}

/// Samples over which [`flat_note`] compares ranges: F3's window.
const FLAT_WINDOW: usize = 5000;

/// A title's note naming each output channel whose range over the loop's final 5000 steps is
/// below half its target's (`mfprc_reservoir::metrics::FLAT_CHANNEL_FRACTION`): a channel the
/// mean error can hide. Empty when both move.
pub(crate) fn flat_note(trace: &EvaluationTrace, target: &Target) -> String {
    let from = trace.step.len().saturating_sub(FLAT_WINDOW);
    let range = |values: &mut dyn Iterator<Item = f64>| {
        let (low, high) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(v), h.max(v))
        });
        high - low
    };
    let mut notes = Vec::new();
    for ch in 0..2 {
        let output = range(&mut trace.y[from..].iter().map(|y| y[ch]));
        let wanted = range(
            &mut trace.step[from..]
                .iter()
                .map(|&step| target.at_step(step as i64)[ch]),
        );
        if output < mfprc_reservoir::metrics::FLAT_CHANNEL_FRACTION * wanted {
            notes.push(format!(
                "y{} flat: range {output:.3} against {wanted:.3}",
                ch + 1
            ));
        }
    }
    if notes.is_empty() {
        String::new()
    } else {
        format!(" ({})", notes.join(", "))
    }
}

/// Writes `output_a`, `output_b`, `reservoir_a`, `reservoir_b` (closed loops that ran),
/// `phase_plane` and `com_path`, PNG + SVG, in `dir`.
pub fn reproduce_figures(
    dir: &Path,
    open: &[EvaluationTrace; 2],
    closed: &[EvaluationTrace; 2],
    targets: &[Target; 2],
) -> Result<()> {
    let names = ["A", "B"];
    for i in 0..2 {
        let trace = &closed[i];
        if trace.step.is_empty() {
            continue;
        }
        // Output against target over the last 2 s of the closed loop.
        let series = output_series(trace, Some(&targets[i]), ["d1 (target)", "d2 (target)"]);
        save(
            dir,
            &format!("output_{}", names[i].to_lowercase()),
            &Chart {
                title: format!(
                    "closed loop {}: output y and target d (last 2 s){}",
                    names[i],
                    flat_note(trace, &targets[i])
                ),
                x_label: "time (s)",
                y_label: "u",
                series,
                equal_axes: false,
            },
            (1000, 500),
        )?;
        // A few reservoir channels, over the same 2 s.
        let tail = trace.step.len().saturating_sub(200);
        let time = |n: usize| trace.step[n] as f64 * RESERVOIR_STEP_SECONDS;
        let shown = shown_channels(trace.dim);
        let series = shown
            .iter()
            .enumerate()
            .map(|(c, (ch, label, _))| Series {
                label,
                points: (tail..trace.step.len())
                    .map(|n| (time(n), trace.channel(n, *ch)))
                    .collect(),
                color: PALETTE[c + 2],
                dashed: false,
                mark_last: false,
            })
            .collect();
        save(
            dir,
            &format!("reservoir_{}", names[i].to_lowercase()),
            &Chart {
                title: format!("closed loop {}: reservoir channels (last 2 s)", names[i]),
                x_label: "time (s)",
                y_label: "m, m/s",
                series,
                equal_axes: false,
            },
            (1000, 500),
        )?;
    }
    // (y1, y2) plane over the final 1000 closed-loop steps, drawn over the targets.
    let mut series = Vec::new();
    for i in 0..2 {
        series.push(Series {
            label: ["target A", "target B"][i],
            points: (0..1000)
                .map(|t| {
                    let d = targets[i].at_step(t);
                    (d[0], d[1])
                })
                .collect(),
            color: PALETTE[i + 2],
            dashed: true,
            mark_last: false,
        });
    }
    for i in 0..2 {
        let trace = &closed[i];
        let tail = trace.step.len().saturating_sub(1000);
        series.push(Series {
            label: [
                "closed loop A (final 1000 steps)",
                "closed loop B (final 1000 steps)",
            ][i],
            points: trace.y[tail..].iter().map(|y| (y[0], y[1])).collect(),
            color: PALETTE[i],
            dashed: false,
            mark_last: true,
        });
    }
    save(
        dir,
        "phase_plane",
        &Chart {
            title: "readout output in the (y1, y2) plane".into(),
            x_label: "y1",
            y_label: "y2",
            series,
            equal_axes: false,
        },
        (700, 700),
    )?;
    // Centre of mass seen from above, open then closed loop.
    let mut series = Vec::new();
    for i in 0..2 {
        for (loop_name, trace, shade) in [("open", &open[i], 0), ("closed", &closed[i], 2)] {
            series.push(Series {
                label: match (i, loop_name) {
                    (0, "open") => "A open loop",
                    (0, _) => "A closed loop",
                    (_, "open") => "B open loop",
                    _ => "B closed loop",
                },
                points: trace.com.iter().step_by(5).map(|c| (c[0], c[1])).collect(),
                color: PALETTE[i + shade],
                dashed: false,
                mark_last: false,
            });
        }
    }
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
