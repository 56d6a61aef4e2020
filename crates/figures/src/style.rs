//! What every figure shares: the paper's colours (A blue, B orange, fixed point green, periodic
//! red, other purple), the bottom faces' palette, class and label names, and what a closed loop's
//! result is called and drawn from.

use mfprc_attractor::{ClosedLoopResult, InitialCondition, attractor_label, class_code};
use mfprc_reservoir::TargetId;
use mfprc_tensegrity::{Face, NODE_COUNT};
use plotters::prelude::*;

use crate::chart::PALETTE;
use crate::error::FigureError;

/// One level of a basin map (`classes[q_index][p_index]` are class codes of
/// `mfprc_attractor::class_code`, `faces` the bottom face at each initial condition).
#[derive(Debug, Clone)]
pub struct BasinLevel {
    /// The p coordinates of the columns.
    pub ps: Vec<f64>,
    /// The q coordinates of the rows.
    pub qs: Vec<f64>,
    /// Class code per point.
    pub classes: Vec<Vec<i64>>,
    /// Bottom face at the initial condition per point.
    pub faces: Vec<Vec<Option<u8>>>,
    /// The region of the next zoom level (p range, q range), drawn as a black box.
    pub next_box: Option<([f64; 2], [f64; 2])>,
    /// A training plan's target names, for the legend (empty: A and B).
    pub targets: Vec<String>,
    /// The subject's catalogue numbers of the attractors of each class, for the legend
    /// (empty without a catalogue).
    pub catalog: ClassIds,
}

/// The catalogue numbers (`mfprc_attractor::Catalog`) of a study's attractors by class code,
/// named in the legends of the figures coloured by class: `periodic #3 #5 +2`.
pub type ClassIds = std::collections::BTreeMap<i64, Vec<usize>>;

/// Catalogue numbers shown in a legend entry before the rest are counted (`+2`).
const LEGEND_IDS: usize = 3;

/// `name` with its catalogue numbers: `periodic #3 #5 +2` (just `name` without any).
pub fn with_ids(name: &str, ids: &[usize]) -> String {
    let mut out = name.to_string();
    for id in ids.iter().take(LEGEND_IDS) {
        out.push_str(&format!(" #{id}"));
    }
    if ids.len() > LEGEND_IDS {
        out.push_str(&format!(" +{}", ids.len() - LEGEND_IDS));
    }
    out
}

/// Delay of the delay embeddings of Fig. 5, steps.
pub(crate) const DELAY: usize = 10;

pub(crate) const COLOR_A: RGBColor = RGBColor(31, 119, 180);
pub(crate) const COLOR_B: RGBColor = RGBColor(255, 127, 14);
pub(crate) const COLOR_FIXED: RGBColor = RGBColor(44, 160, 44);
pub(crate) const COLOR_PERIODIC: RGBColor = RGBColor(214, 39, 40);
pub(crate) const COLOR_OTHER: RGBColor = RGBColor(148, 103, 189);
pub(crate) const COLOR_GREY: RGBColor = RGBColor(127, 127, 127);

/// The class codes of `mfprc_attractor::class_code` with their legend names.
pub(crate) use mfprc_attractor::CLASS_NAMES;

/// The legend of class codes for a subject with these targets (empty: A and B): a plan's
/// targets by name (codes 0, 1, then 7 onwards: `mfprc_attractor::target_class_code`), then
/// the untrained classes; each with its catalogue numbers from `catalog`.
pub(crate) fn class_names(targets: &[String], catalog: &ClassIds) -> Vec<(i64, String)> {
    let mut names: Vec<(i64, String)> = if targets.is_empty() {
        CLASS_NAMES
            .iter()
            .map(|&(c, n)| (c, n.to_string()))
            .collect()
    } else {
        let mut names: Vec<(i64, String)> = targets
            .iter()
            .enumerate()
            .map(|(k, name)| (mfprc_attractor::target_class_code(k) as i64, name.clone()))
            .collect();
        names.extend(CLASS_NAMES[2..].iter().map(|&(c, n)| (c, n.to_string())));
        names
    };
    for (code, name) in &mut names {
        if let Some(ids) = catalog.get(code) {
            *name = with_ids(name, ids);
        }
    }
    names
}

/// Colours of a plan's targets after the first two (class codes 7 onwards).
const TARGET_COLORS: [RGBColor; 6] = [
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
    RGBColor(0, 0, 128),
    RGBColor(128, 64, 0),
];

/// A 20-colour categorical palette (matplotlib's tab20) for the bottom faces 1..=20.
pub(crate) const FACE_PALETTE: [RGBColor; 20] = [
    RGBColor(31, 119, 180),
    RGBColor(174, 199, 232),
    RGBColor(255, 127, 14),
    RGBColor(255, 187, 120),
    RGBColor(44, 160, 44),
    RGBColor(152, 223, 138),
    RGBColor(214, 39, 40),
    RGBColor(255, 152, 150),
    RGBColor(148, 103, 189),
    RGBColor(197, 176, 213),
    RGBColor(140, 86, 75),
    RGBColor(196, 156, 148),
    RGBColor(227, 119, 194),
    RGBColor(247, 182, 210),
    RGBColor(127, 127, 127),
    RGBColor(199, 199, 199),
    RGBColor(188, 189, 34),
    RGBColor(219, 219, 141),
    RGBColor(23, 190, 207),
    RGBColor(158, 218, 229),
];

/// Smallest basin cell, pixels, that gets its face number written inside.
pub(crate) const MIN_LABELLED_CELL_PX: i32 = 18;

pub(crate) fn err<E: std::fmt::Debug>(e: E) -> FigureError {
    FigureError::Draw(format!("{e:?}"))
}

/// The colour of a class code (white for codes it does not know).
pub(crate) fn class_color(code: i64) -> RGBColor {
    match code {
        0 => COLOR_A,
        1 => COLOR_B,
        2 => COLOR_FIXED,
        3 => COLOR_PERIODIC,
        4 => COLOR_OTHER,
        5 | 6 => COLOR_GREY,
        k @ 7.. => TARGET_COLORS[(k as usize - 7) % TARGET_COLORS.len()],
        _ => WHITE,
    }
}

pub(crate) fn result_color(r: &ClosedLoopResult) -> RGBColor {
    class_color(class_code(r) as i64)
}

/// The colour of a face label: the palette's for the six-bar's 1..=20; beyond them (a
/// structure's hull, up to 44 faces for the 12-bar) hues a golden angle apart, so that
/// neighbouring labels differ; white for no face.
pub(crate) fn face_color(face: Option<u8>) -> RGBColor {
    match face {
        Some(f @ 1..=20) => FACE_PALETTE[usize::from(f) - 1],
        Some(f @ 21..) => hue_color((f64::from(f) * 137.507_764) % 360.0, 0.55, 0.85),
        _ => WHITE,
    }
}

/// An RGB colour of hue `h` (degrees), saturation `s` and value `v` (0..=1).
fn hue_color(h: f64, s: f64, v: f64) -> RGBColor {
    let c = v * s;
    let x = c * (1.0 - ((h / 60.0) % 2.0 - 1.0).abs());
    let (r, g, b) = match (h / 60.0) as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = v - c;
    let byte = |u: f64| (255.0 * (u + m)).round().clamp(0.0, 255.0) as u8;
    RGBColor(byte(r), byte(g), byte(b))
}

/// Black or white, whichever reads on `c`.
pub(crate) fn text_color_on(c: RGBColor) -> RGBColor {
    let luma = 0.299 * f64::from(c.0) + 0.587 * f64::from(c.1) + 0.114 * f64::from(c.2);
    if luma < 110.0 { WHITE } else { BLACK }
}

/// A readable name of an `attractor_label`: "Attractor A", "Fixed point @ face 5", ...
pub(crate) fn label_name(label: &str) -> String {
    match label {
        "A" => "Attractor A".into(),
        "B" => "Attractor B".into(),
        "diverged" => "Diverged".into(),
        "unclassified" => "Unclassified".into(),
        other => match other.split_once('@') {
            Some(("fixed_point", f)) => format!("Fixed point @ face {f}"),
            Some(("periodic", f)) => format!("Periodic attractor @ face {f}"),
            Some(("other", f)) => format!("Other attractor @ face {f}"),
            Some(("open_loop", f)) => format!("Open loop, bottom face {f}"),
            // A training plan's target by its name.
            None => format!("Attractor {other}"),
            _ => other.to_string(),
        },
    }
}

/// What a closed loop ended in, with the numbers that decided it.
pub(crate) fn outcome(r: &ClosedLoopResult) -> String {
    if let Some(d) = &r.diverged {
        return format!("diverged at step {}", d.step);
    }
    let name = label_name(&attractor_label(r));
    if let Some(among) = &r.among {
        // A plan's subject: the error against each of its targets.
        let errors: Vec<String> = among
            .names
            .iter()
            .zip(&among.classification.errors)
            .map(|(n, e)| format!("E_{n} {:.3}", e.error))
            .collect();
        return format!(
            "{name} ({}, ACF {:.2})",
            errors.join(", "),
            among.classification.acf.value
        );
    }
    match &r.classification {
        Some(c) => format!(
            "{name} (E_A {:.3}, E_B {:.3}, ACF {:.2})",
            c.error_a.error, c.error_b.error, c.acf.value
        ),
        None => name,
    }
}

/// Short outcome for legends.
pub(crate) fn short_outcome(r: &ClosedLoopResult) -> String {
    if r.diverged.is_some() {
        return "diverged".into();
    }
    label_name(&attractor_label(r))
}

/// Where a closed loop started, in words.
pub(crate) fn start_name(r: &ClosedLoopResult) -> String {
    match r.initial {
        InitialCondition::Trained { target } => match target {
            TargetId::A => "s_A^I".into(),
            TargetId::B => "s_B^I".into(),
        },
        InitialCondition::Segment { index } => format!("end of training segment {index}"),
        InitialCondition::Rest { face } => format!("rest on face {face}"),
        InitialCondition::Drive { p, q, face, .. } => {
            format!("drive p = {p:.3}, q = {q:.3} from face {face}")
        }
    }
}

/// A blue for runs from `s_A^I`, orange from `s_B^I`, a plan's segment end in the colour of
/// the class it reaches; otherwise by position.
pub(crate) fn start_color(r: &ClosedLoopResult, index: usize) -> RGBColor {
    match r.initial {
        InitialCondition::Segment { .. } => result_color(r),
        InitialCondition::Trained {
            target: TargetId::A,
        } => COLOR_A,
        InitialCondition::Trained {
            target: TargetId::B,
        } => COLOR_B,
        _ => PALETTE[index % PALETTE.len()],
    }
}

/// `y1` and `y2` over closed-loop step: from the trace, else from the tail (its final steps).
pub(crate) fn output_series(r: &ClosedLoopResult) -> [Vec<(f64, f64)>; 2] {
    if !r.trace.is_empty() {
        return [0, 1].map(|c| r.trace.iter().map(|t| (t.step as f64, t.y[c])).collect());
    }
    let first = r.steps.saturating_sub(r.tail.len());
    [0, 1].map(|c| {
        r.tail
            .iter()
            .enumerate()
            .map(|(i, y)| ((first + i) as f64, y[c]))
            .collect()
    })
}

/// The COM xy path of the trace.
pub(crate) fn com_path(r: &ClosedLoopResult) -> Vec<(f64, f64)> {
    r.trace.iter().map(|t| (t.com[0], t.com[1])).collect()
}

/// The bottom face of a touch mask: the face of exactly three touching nodes, else None.
pub(crate) fn touch_face(touch: u64) -> Option<u8> {
    if touch.count_ones() != 3 {
        return None;
    }
    let mut nodes = [0usize; 3];
    let mut k = 0;
    for i in 0..64 {
        if touch & (1 << i) != 0 {
            if i >= NODE_COUNT {
                return None;
            }
            nodes[k] = i;
            k += 1;
        }
    }
    Face::from_nodes(nodes).map(Face::label)
}
