//! What `mfprc reproduce` prints about one evaluation, for people, whatever the body.

use crate::run_output::face;
use mfprc_reservoir::Evaluation;
use std::path::Path;

/// The fitness, the open and closed loops' diagnostics, the failures and the speed.
pub(crate) fn print_evaluation(evaluation: &Evaluation, wall: f64, threads: usize, dir: &Path) {
    let f = &evaluation.fitness;
    println!("results in {}", dir.display());
    println!(
        "F1 = {:.4} m   F2 = {:.4}   F3 = {:.4}",
        f.locomotion, f.behavior_difference, f.reconstruction
    );
    for (i, name) in ["A", "B"].iter().enumerate() {
        if let Some(o) = &evaluation.open_loop[i] {
            println!(
                "open loop {name}:   distance {:.3} m, speed {:.4} m/s, path {:.2} m, bottom face {}",
                o.distance,
                o.speed,
                o.path_length,
                face(o.bottom_face)
            );
        }
    }
    for (i, name) in ["A", "B"].iter().enumerate() {
        if let Some(c) = &evaluation.closed_loop[i] {
            let error = c
                .reconstruction
                .map_or("not measured".to_string(), |e| format!("{:.4}", e.error));
            let class = c
                .classification
                .map_or("not classified".to_string(), |c| c.class.to_string());
            println!(
                "closed loop {name}: F3{name} {error}, class {class}, distance {:.3} m, bottom face {}",
                c.distance,
                face(c.bottom_face)
            );
            if let Some(e) = &c.reconstruction {
                println!("  {}", channels_line(e));
            }
            if let Some(strict) = c.classification.and_then(|c| c.strict_class) {
                println!("  strict class (each channel under the threshold): {strict}");
            }
        }
    }
    for failure in &evaluation.failures {
        println!("failure: {failure}");
    }
    let side_by_side = if threads >= 2 {
        ", A and B side by side on 2 threads"
    } else {
        ""
    };
    println!(
        "{} physics steps in {wall:.2} s ({:.0} steps/s{side_by_side})",
        evaluation.physics_steps,
        evaluation.physics_steps as f64 / wall
    );
}

/// Each output channel's error against its target at the best shift of their mean, at its
/// own best shift, and its range against the target's, with the flat ones named.
pub(crate) fn channels_line(e: &mfprc_reservoir::metrics::ShiftedNrmse) -> String {
    let number = |v: Option<f64>, digits: usize| v.map_or("-".into(), |v| format!("{v:.digits$}"));
    mfprc_reservoir::judged_channels(e)
        .iter()
        .enumerate()
        .map(|(i, c)| {
            format!(
                "E{n} {:.4} (own shift {}), y{n} range {} against {}{}",
                c.error,
                number(c.own_error, 4),
                number(c.output_range, 3),
                number(c.target_range, 3),
                if c.flat { ", FLAT" } else { "" },
                n = i + 1
            )
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// Whether a candidate's stored objectives came back, for people (`mfprc reproduce --from`).
pub(crate) fn print_from(from: &crate::evaluation_report::FromJson, overridden: bool, got: &[f64]) {
    let shown = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    match (&from.stored_objectives, from.reproduced_bit_for_bit) {
        (Some(stored), Some(true)) => println!(
            "candidate {} of {}: stored objectives [{}] reproduced bit for bit",
            from.candidate_id,
            from.source,
            shown(stored)
        ),
        (Some(stored), _) => {
            let note = if overridden {
                " (expected: --config, --robot, --steps or --closed-loop-steps changed the procedure)"
            } else {
                ""
            };
            println!(
                "candidate {} of {}: stored objectives [{}] differ from these [{}]{note}",
                from.candidate_id,
                from.source,
                shown(stored),
                shown(got)
            );
        }
        (None, _) => println!(
            "candidate {} of {}: its stored evaluation failed; nothing to compare",
            from.candidate_id, from.source
        ),
    }
}

/// The candidate a reproduction came from, its stored objectives and whether they came back
/// bit for bit (`mfprc reproduce --from`, with or without a plan).
#[derive(serde::Serialize)]
pub(crate) struct FromJson {
    pub(crate) source: String,
    pub(crate) candidate_id: u64,
    pub(crate) stored_objectives: Option<Vec<f64>>,
    pub(crate) reproduced_bit_for_bit: Option<bool>,
}

impl FromJson {
    /// Compares `stored` with the objectives just computed.
    pub(crate) fn new(
        source: String,
        candidate_id: u64,
        stored: Option<Vec<f64>>,
        got: &[f64],
    ) -> FromJson {
        FromJson {
            reproduced_bit_for_bit: stored.as_ref().map(|s| {
                s.len() == got.len() && s.iter().zip(got).all(|(a, b)| a.to_bits() == b.to_bits())
            }),
            source,
            candidate_id,
            stored_objectives: stored,
        }
    }
}
