//! Figures of the attractor studies (paper Figs. 3, 5, 6, 7, 11), PNG + SVG, in the paper's
//! colours: A blue, B orange, fixed point green, periodic red, other purple.

use std::path::Path;

use anyhow::Context;
use mfprc_attractor::{ClosedLoopResult, InitialCondition, attractor_label, class_code};
use mfprc_reservoir::TargetId;
use mfprc_tensegrity::{Face, NODE_COUNT};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::plots;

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
}

/// Delay of the delay embeddings of Fig. 5, steps.
const DELAY: usize = 10;

const COLOR_A: RGBColor = RGBColor(31, 119, 180);
const COLOR_B: RGBColor = RGBColor(255, 127, 14);
const COLOR_FIXED: RGBColor = RGBColor(44, 160, 44);
const COLOR_PERIODIC: RGBColor = RGBColor(214, 39, 40);
const COLOR_OTHER: RGBColor = RGBColor(148, 103, 189);
const COLOR_GREY: RGBColor = RGBColor(127, 127, 127);

/// The class codes of `mfprc_attractor::class_code` with their legend names.
const CLASS_NAMES: [(i64, &str); 7] = [
    (0, "A"),
    (1, "B"),
    (2, "fixed point"),
    (3, "periodic"),
    (4, "other"),
    (5, "diverged"),
    (6, "unclassified"),
];

/// A 20-colour categorical palette (matplotlib's tab20) for the bottom faces 1..=20.
const FACE_PALETTE: [RGBColor; 20] = [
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
const MIN_LABELLED_CELL_PX: i32 = 18;

fn err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow::anyhow!("{e:?}")
}

/// The colour of a class code (white for codes it does not know).
fn class_color(code: i64) -> RGBColor {
    match code {
        0 => COLOR_A,
        1 => COLOR_B,
        2 => COLOR_FIXED,
        3 => COLOR_PERIODIC,
        4 => COLOR_OTHER,
        5 | 6 => COLOR_GREY,
        _ => WHITE,
    }
}

fn result_color(r: &ClosedLoopResult) -> RGBColor {
    class_color(class_code(r) as i64)
}

/// The colour of face label 1..=20 (white for anything else).
fn face_color(face: Option<u8>) -> RGBColor {
    match face {
        Some(f @ 1..=20) => FACE_PALETTE[usize::from(f) - 1],
        _ => WHITE,
    }
}

/// Black or white, whichever reads on `c`.
fn text_color_on(c: RGBColor) -> RGBColor {
    let luma = 0.299 * f64::from(c.0) + 0.587 * f64::from(c.1) + 0.114 * f64::from(c.2);
    if luma < 110.0 { WHITE } else { BLACK }
}

/// A readable name of an `attractor_label`: "Attractor A", "Fixed point @ face 5", ...
fn label_name(label: &str) -> String {
    match label {
        "A" => "Attractor A".into(),
        "B" => "Attractor B".into(),
        "diverged" => "Diverged".into(),
        "unclassified" => "Unclassified".into(),
        other => match other.split_once('@') {
            Some(("fixed_point", f)) => format!("Fixed point @ face {f}"),
            Some(("periodic", f)) => format!("Periodic attractor @ face {f}"),
            Some(("other", f)) => format!("Other attractor @ face {f}"),
            _ => other.to_string(),
        },
    }
}

/// Row order of the attractor figure: A, B, then by class code, face number and label.
fn label_order(label: &str) -> (u8, u8, String) {
    let rank = match label.split_once('@').map_or(label, |(kind, _)| kind) {
        "A" => 0,
        "B" => 1,
        "fixed_point" => 2,
        "periodic" => 3,
        "other" => 4,
        "diverged" => 5,
        "unclassified" => 6,
        _ => 7,
    };
    let face = label
        .split_once('@')
        .and_then(|(_, f)| f.parse::<u8>().ok())
        .unwrap_or(u8::MAX);
    (rank, face, label.to_string())
}

/// What a closed loop ended in, with the numbers that decided it.
fn outcome(r: &ClosedLoopResult) -> String {
    if let Some(d) = &r.diverged {
        return format!("diverged at step {}", d.step);
    }
    let name = label_name(&attractor_label(r));
    match &r.classification {
        Some(c) => format!(
            "{name} (E_A {:.3}, E_B {:.3}, ACF {:.2})",
            c.error_a.error, c.error_b.error, c.acf.value
        ),
        None => name,
    }
}

/// Short outcome for legends.
fn short_outcome(r: &ClosedLoopResult) -> String {
    if r.diverged.is_some() {
        return "diverged".into();
    }
    label_name(&attractor_label(r))
}

/// Where a closed loop started, in words.
fn start_name(r: &ClosedLoopResult) -> String {
    match r.initial {
        InitialCondition::Trained { target } => match target {
            TargetId::A => "s_A^I".into(),
            TargetId::B => "s_B^I".into(),
        },
        InitialCondition::Rest { face } => format!("rest on face {face}"),
        InitialCondition::Drive { p, q, face, .. } => {
            format!("drive p = {p:.3}, q = {q:.3} from face {face}")
        }
    }
}

/// A blue for runs from `s_A^I`, orange from `s_B^I`; otherwise by position.
fn start_color(r: &ClosedLoopResult, index: usize) -> RGBColor {
    match r.initial {
        InitialCondition::Trained {
            target: TargetId::A,
        } => COLOR_A,
        InitialCondition::Trained {
            target: TargetId::B,
        } => COLOR_B,
        _ => plots::PALETTE[index % plots::PALETTE.len()],
    }
}

/// `y1` and `y2` over closed-loop step: from the trace, else from the tail (its final steps).
fn output_series(r: &ClosedLoopResult) -> [Vec<(f64, f64)>; 2] {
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
fn com_path(r: &ClosedLoopResult) -> Vec<(f64, f64)> {
    r.trace.iter().map(|t| (t.com[0], t.com[1])).collect()
}

/// The bottom face of a touch mask: the face of exactly three touching nodes, else None.
fn touch_face(touch: u16) -> Option<u8> {
    if touch.count_ones() != 3 {
        return None;
    }
    let mut nodes = [0usize; 3];
    let mut k = 0;
    for i in 0..16 {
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

// ---------------------------------------------------------------------------------------
// Generic panels
// ---------------------------------------------------------------------------------------

/// One line or point set of a panel.
#[derive(Debug, Clone)]
struct Curve {
    /// Legend label ("" for none).
    label: String,
    points: Vec<(f64, f64)>,
    color: RGBColor,
    /// Opacity.
    alpha: f64,
    /// Line width, px.
    width: u32,
    /// Draw dots instead of a line.
    dots: bool,
}

impl Curve {
    fn line(label: impl Into<String>, points: Vec<(f64, f64)>, color: RGBColor) -> Curve {
        Curve {
            label: label.into(),
            points,
            color,
            alpha: 1.0,
            width: 1,
            dots: false,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum MarkShape {
    /// Open circle (a path's start).
    Ring,
    /// Filled circle (a path's end, a fixed point).
    Dot,
    /// Cross (a push).
    Cross,
}

#[derive(Debug, Clone, Copy)]
struct Mark {
    at: (f64, f64),
    color: RGBColor,
    shape: MarkShape,
}

/// One chart.
#[derive(Debug, Clone, Default)]
struct Panel {
    title: String,
    x_label: String,
    y_label: String,
    curves: Vec<Curve>,
    marks: Vec<Mark>,
    /// Dashed vertical lines at these x.
    vlines: Vec<f64>,
    /// Same scale on both axes (paths seen from above).
    equal_axes: bool,
    /// Fixed y range (else from the data).
    y_range: Option<(f64, f64)>,
    /// Fixed x range (else from the data and `vlines`).
    x_range: Option<(f64, f64)>,
    /// Integer y labels, this many.
    integer_y_labels: Option<usize>,
    /// Integer x labels (steps).
    integer_x_labels: bool,
}

fn finite(p: &(f64, f64)) -> bool {
    p.0.is_finite() && p.1.is_finite()
}

fn pad((lo, hi): (f64, f64)) -> (f64, f64) {
    let scale = lo.abs().max(hi.abs()).max(1.0);
    if hi - lo <= 1e-9 * scale {
        // A constant: centre it in a range of its own size.
        return (lo - 0.5 * scale, hi + 0.5 * scale);
    }
    let span = hi - lo;
    (lo - 0.05 * span, hi + 0.05 * span)
}

fn panel_bounds(panel: &Panel) -> ((f64, f64), (f64, f64)) {
    let mut x = (f64::INFINITY, f64::NEG_INFINITY);
    let mut y = (f64::INFINITY, f64::NEG_INFINITY);
    let points = panel
        .curves
        .iter()
        .flat_map(|c| c.points.iter())
        .chain(panel.marks.iter().map(|m| &m.at))
        .filter(|p| finite(p));
    for &(px, py) in points {
        x = (x.0.min(px), x.1.max(px));
        y = (y.0.min(py), y.1.max(py));
    }
    for &v in panel.vlines.iter().filter(|v| v.is_finite()) {
        x = (x.0.min(v), x.1.max(v));
    }
    let mut x = if x.0.is_finite() { pad(x) } else { (0.0, 1.0) };
    let mut y = if y.0.is_finite() { pad(y) } else { (0.0, 1.0) };
    if panel.equal_axes {
        let half = 0.5 * (x.1 - x.0).max(y.1 - y.0);
        let (cx, cy) = (0.5 * (x.0 + x.1), 0.5 * (y.0 + y.1));
        x = (cx - half, cx + half);
        y = (cy - half, cy + half);
    }
    if let Some(r) = panel.x_range {
        x = r;
    }
    if let Some(r) = panel.y_range {
        y = r;
    }
    (x, y)
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
) -> anyhow::Result<()> {
    let ((x0, x1), (y0, y1)) = panel_bounds(panel);
    let mut ctx = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 15))
        .margin(8)
        .x_label_area_size(38)
        .y_label_area_size(56)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    let integer = |v: &f64| format!("{v:.0}");
    {
        let mut mesh = ctx.configure_mesh();
        mesh.x_desc(panel.x_label.as_str())
            .y_desc(panel.y_label.as_str())
            .label_style(("sans-serif", 12))
            .axis_desc_style(("sans-serif", 13))
            .bold_line_style(BLACK.mix(0.12))
            .light_line_style(BLACK.mix(0.03))
            .x_labels(6);
        if panel.integer_x_labels {
            mesh.x_label_formatter(&integer);
        }
        if let Some(n) = panel.integer_y_labels {
            mesh.y_labels(n).y_label_formatter(&integer);
        } else {
            mesh.y_labels(6);
        }
        mesh.draw().map_err(err)?;
    }
    for &v in panel.vlines.iter().filter(|v| v.is_finite()) {
        ctx.draw_series(DashedLineSeries::new(
            [(v, y0), (v, y1)],
            6,
            4,
            BLACK.mix(0.55).stroke_width(1),
        ))
        .map_err(err)?;
    }
    let mut any_label = false;
    for c in &panel.curves {
        let color = c.color.mix(c.alpha);
        let points = c.points.iter().copied().filter(finite);
        let width = c.width;
        let anno = if c.dots {
            let style = color.filled();
            ctx.draw_series(points.map(move |p| Circle::new(p, width.max(2), style)))
                .map_err(err)?
        } else {
            ctx.draw_series(LineSeries::new(points, color.stroke_width(width)))
                .map_err(err)?
        };
        if !c.label.is_empty() {
            any_label = true;
            let (dots, legend_color) = (c.dots, c.color);
            anno.label(c.label.as_str()).legend(move |(x, y)| {
                if dots {
                    Circle::new((x + 10, y), 4, legend_color.filled()).into_dyn()
                } else {
                    PathElement::new(vec![(x, y), (x + 20, y)], legend_color.stroke_width(2))
                        .into_dyn()
                }
            });
        }
    }
    for m in &panel.marks {
        if !finite(&m.at) {
            continue;
        }
        match m.shape {
            MarkShape::Ring => ctx.draw_series(std::iter::once(Circle::new(
                m.at,
                5,
                m.color.stroke_width(2),
            ))),
            MarkShape::Dot => {
                ctx.draw_series(std::iter::once(Circle::new(m.at, 5, m.color.filled())))
            }
            MarkShape::Cross => ctx.draw_series(std::iter::once(Cross::new(
                m.at,
                6,
                m.color.stroke_width(2),
            ))),
        }
        .map_err(err)?;
    }
    if any_label {
        ctx.configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 12))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(err)?;
    }
    Ok(())
}

/// Something drawn once as PNG and once as SVG.
trait Figure {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> anyhow::Result<()>;
}

/// Writes `stem.png` and `stem.svg` in `dir`.
fn save<F: Figure>(dir: &Path, stem: &str, figure: &F) -> anyhow::Result<()> {
    plots::register_font();
    let size = figure.size();
    let png = dir.join(format!("{stem}.png"));
    let svg = dir.join(format!("{stem}.svg"));
    {
        let root = BitMapBackend::new(&png, size).into_drawing_area();
        figure
            .draw(&root)
            .and_then(|()| root.present().map_err(err))
            .with_context(|| format!("drawing {}", png.display()))?;
    }
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        figure
            .draw(&root)
            .and_then(|()| root.present().map_err(err))
            .with_context(|| format!("drawing {}", svg.display()))?;
    }
    Ok(())
}

/// A row of panels with an optional title.
#[derive(Debug, Clone)]
struct Row {
    title: Option<String>,
    panels: Vec<Panel>,
}

/// Rows of panels under a figure title.
#[derive(Debug, Clone)]
struct Grid {
    title: String,
    rows: Vec<Row>,
    /// Size of one panel, px.
    panel: (u32, u32),
}

const FIGURE_TITLE_PX: u32 = 64;
const ROW_TITLE_PX: u32 = 30;

impl Grid {
    fn cols(&self) -> usize {
        self.rows
            .iter()
            .map(|r| r.panels.len())
            .max()
            .unwrap_or(0)
            .max(1)
    }
}

impl Figure for Grid {
    fn size(&self) -> (u32, u32) {
        let rows = self.rows.len().max(1) as u32;
        let row_h = self.panel.1
            + if self.rows.iter().any(|r| r.title.is_some()) {
                ROW_TITLE_PX
            } else {
                0
            };
        (
            (self.cols() as u32 * self.panel.0).max(600),
            FIGURE_TITLE_PX + rows * row_h,
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> anyhow::Result<()> {
        root.fill(&WHITE).map_err(err)?;
        let body = draw_title(root, &self.title)?;
        if self.rows.is_empty() {
            body.draw_text(
                "no results",
                &("sans-serif", 16).into_font().color(&BLACK),
                (20, 20),
            )
            .map_err(err)?;
            return Ok(());
        }
        let cols = self.cols();
        for (row, area) in self
            .rows
            .iter()
            .zip(body.split_evenly((self.rows.len(), 1)))
        {
            let area = match &row.title {
                Some(t) => area.titled(t, ("sans-serif", 17)).map_err(err)?,
                None => area,
            };
            for (panel, cell) in row.panels.iter().zip(area.split_evenly((1, cols))) {
                draw_panel(&cell, panel)?;
            }
        }
        Ok(())
    }
}

/// Draws a figure title, its first line large and any further lines (the note) smaller;
/// returns the area below.
fn draw_title<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
) -> anyhow::Result<DrawingArea<DB, Shift>> {
    let mut area = root.clone();
    for (i, line) in title.lines().enumerate() {
        let size = if i == 0 { 20 } else { 15 };
        area = area.titled(line, ("sans-serif", size)).map_err(err)?;
    }
    Ok(area)
}

// ---------------------------------------------------------------------------------------
// Fig. 5: attractors from the bottom faces
// ---------------------------------------------------------------------------------------

/// The three panels of one attractor: (y1, y2) plane and the two delay embeddings.
fn attractor_panels(r: &ClosedLoopResult, color: RGBColor, face: Option<u8>) -> Vec<Panel> {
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
                    let marks = points
                        .last()
                        .map(|&at| Mark {
                            at,
                            color,
                            shape: MarkShape::Dot,
                        })
                        .into_iter()
                        .collect();
                    let mut curve = Curve::line("", points, color);
                    curve.width = 2;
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
/// faces that reach it named in the row title. `note` (e.g. the clipping policy) goes in the
/// figure title. Writes `attractors.png` / `attractors.svg`.
pub fn faces_figures(
    dir: &Path,
    faces: &[u8],
    results: &[ClosedLoopResult],
    note: &str,
) -> anyhow::Result<()> {
    anyhow::ensure!(
        faces.len() == results.len(),
        "faces figures: {} faces for {} results",
        faces.len(),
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
    groups.sort_by_cached_key(|(label, _)| label_order(label));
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
            let numbers = first.classification.as_ref().map_or_else(String::new, |c| {
                format!(
                    "  (E_A {:.3}, E_B {:.3}, ACF {:.2})",
                    c.error_a.error, c.error_b.error, c.acf.value
                )
            });
            Row {
                title: Some(format!("{}: {noun} {list}{numbers}", label_name(label))),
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
/// a trace was recorded, `persistence_com` (the COM xy paths), each `.png` / `.svg`.
pub fn persistence_figures(
    dir: &Path,
    results: &[ClosedLoopResult],
    note: &str,
) -> anyhow::Result<()> {
    let heading = |r: &ClosedLoopResult| format!("from {}: {}", start_name(r), outcome(r));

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
                title: Some(heading(r)),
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
            let marks = points
                .last()
                .map(|&at| Mark {
                    at,
                    color,
                    shape: MarkShape::Dot,
                })
                .into_iter()
                .collect();
            let title = if points.is_empty() {
                format!("from {}: no outputs", start_name(r))
            } else {
                format!("from {}: {}", start_name(r), short_outcome(r))
            };
            let mut curve = Curve::line("", points, color);
            curve.width = 2;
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
        save(
            dir,
            "persistence_com",
            &Grid {
                title: format!("Persistence: centre of mass seen from above\n{note}"),
                rows: vec![Row {
                    title: None,
                    panels: vec![panel],
                }],
                panel: (640, 600),
            },
        )?;
    }
    Ok(())
}

/// COM xy paths, each with its start (ring) and end (dot) marked.
fn com_panel(title: &str, paths: Vec<(String, Vec<(f64, f64)>, RGBColor)>) -> Panel {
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

/// Cell extents of grid coordinates: midpoints between neighbours, half a step beyond the
/// ends (a lone coordinate gets +-0.5).
fn cell_extents(cs: &[f64]) -> Vec<(f64, f64)> {
    let n = cs.len();
    (0..n)
        .map(|i| {
            let c = cs[i];
            let lo = if i > 0 {
                0.5 * (cs[i - 1] + c)
            } else if n > 1 {
                c - 0.5 * (cs[1] - c)
            } else {
                c - 0.5
            };
            let hi = if i + 1 < n {
                0.5 * (c + cs[i + 1])
            } else if n > 1 {
                c + 0.5 * (c - cs[n - 2])
            } else {
                c + 0.5
            };
            (lo, hi)
        })
        .collect()
}

/// The axis range covered by cell extents (never empty).
fn extent_range(ext: &[(f64, f64)]) -> (f64, f64) {
    let lo = ext
        .iter()
        .map(|e| e.0.min(e.1))
        .fold(f64::INFINITY, f64::min);
    let hi = ext
        .iter()
        .map(|e| e.0.max(e.1))
        .fold(f64::NEG_INFINITY, f64::max);
    if lo.is_finite() && hi.is_finite() && hi > lo {
        (lo, hi)
    } else if lo.is_finite() {
        (lo - 0.5, lo + 0.5)
    } else {
        (0.0, 1.0)
    }
}

/// Which map of a level a panel shows.
#[derive(Debug, Clone, Copy, PartialEq)]
enum BasinMap {
    Class,
    Face,
}

#[derive(Debug)]
struct BasinFigure<'a> {
    title: String,
    levels: &'a [BasinLevel],
}

const BASIN_PANEL: (u32, u32) = (440, 460);
const BASIN_LEGEND_PX: u32 = 84;

impl Figure for BasinFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (
            (self.levels.len().max(1) as u32 * BASIN_PANEL.0).max(900),
            FIGURE_TITLE_PX + 2 * BASIN_PANEL.1 + BASIN_LEGEND_PX,
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> anyhow::Result<()> {
        root.fill(&WHITE).map_err(err)?;
        let body = draw_title(root, &self.title)?;
        let (_, h) = body.dim_in_pixel();
        let (maps, legend) = body.split_vertically(h.saturating_sub(BASIN_LEGEND_PX));
        draw_basin_legend(&legend)?;
        if self.levels.is_empty() {
            maps.draw_text(
                "no levels",
                &("sans-serif", 16).into_font().color(&BLACK),
                (20, 20),
            )
            .map_err(err)?;
            return Ok(());
        }
        let n = self.levels.len();
        let cells = maps.split_evenly((2, n));
        for (k, level) in self.levels.iter().enumerate() {
            draw_basin_map(&cells[k], level, k, BasinMap::Class)?;
            draw_basin_map(&cells[n + k], level, k, BasinMap::Face)?;
        }
        Ok(())
    }
}

/// Colour swatches of the classes and the faces.
fn draw_basin_legend<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>) -> anyhow::Result<()> {
    let font = ("sans-serif", 13).into_font();
    let mut x = 16;
    let y = 10;
    area.draw_text("class:", &font.color(&BLACK), (x, y))
        .map_err(err)?;
    x += 52;
    for (code, name) in CLASS_NAMES {
        area.draw(&Rectangle::new(
            [(x, y), (x + 14, y + 14)],
            class_color(code).filled(),
        ))
        .map_err(err)?;
        area.draw(&Rectangle::new(
            [(x, y), (x + 14, y + 14)],
            BLACK.stroke_width(1),
        ))
        .map_err(err)?;
        area.draw_text(name, &font.color(&BLACK), (x + 20, y))
            .map_err(err)?;
        let (w, _) = area
            .estimate_text_size(name, &font.color(&BLACK))
            .map_err(err)?;
        x += 20 + i32::try_from(w).unwrap_or(100) + 18;
    }
    let y = 44;
    let mut x = 16;
    area.draw_text("bottom face:", &font.color(&BLACK), (x, y))
        .map_err(err)?;
    x += 92;
    let small = ("sans-serif", 11).into_font();
    for face in 1..=20u8 {
        let c = face_color(Some(face));
        area.draw(&Rectangle::new([(x, y - 2), (x + 24, y + 18)], c.filled()))
            .map_err(err)?;
        area.draw_text(
            &face.to_string(),
            &small
                .color(&text_color_on(c))
                .pos(Pos::new(HPos::Center, VPos::Center)),
            (x + 12, y + 8),
        )
        .map_err(err)?;
        x += 28;
    }
    area.draw(&Rectangle::new(
        [(x + 6, y - 2), (x + 30, y + 18)],
        BLACK.stroke_width(1),
    ))
    .map_err(err)?;
    area.draw_text("none", &font.color(&BLACK), (x + 36, y))
        .map_err(err)?;
    Ok(())
}

/// One class or face map of a basin level: one rectangle per run of equal cells in a row.
fn draw_basin_map<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    level: &BasinLevel,
    index: usize,
    map: BasinMap,
) -> anyhow::Result<()> {
    let (cols, rows) = (level.ps.len(), level.qs.len());
    let px = cell_extents(&level.ps);
    let qx = cell_extents(&level.qs);
    let (x0, x1) = extent_range(&px);
    let (y0, y1) = extent_range(&qx);
    let has_faces = !level.faces.is_empty();
    let title = match map {
        BasinMap::Class => format!("level {}: attractor class ({cols} x {rows})", index + 1),
        BasinMap::Face if has_faces => format!("level {}: bottom face at start", index + 1),
        BasinMap::Face => format!("level {}: bottom face (not recorded)", index + 1),
    };
    let mut ctx = ChartBuilder::on(area)
        .caption(&title, ("sans-serif", 15))
        .margin(10)
        .x_label_area_size(38)
        .y_label_area_size(52)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    ctx.configure_mesh()
        .disable_mesh()
        .x_desc("p")
        .y_desc("q")
        .label_style(("sans-serif", 12))
        .axis_desc_style(("sans-serif", 13))
        .x_labels(6)
        .y_labels(6)
        .draw()
        .map_err(err)?;

    let color_at = |qi: usize, pi: usize| -> RGBColor {
        match map {
            BasinMap::Class => class_color(level.classes[qi][pi]),
            BasinMap::Face => face_color(level.faces[qi][pi]),
        }
    };
    if map == BasinMap::Class || has_faces {
        let mut rects = Vec::new();
        for qi in 0..rows {
            let mut pi = 0;
            while pi < cols {
                let c = color_at(qi, pi);
                let mut end = pi;
                while end + 1 < cols && color_at(qi, end + 1) == c {
                    end += 1;
                }
                if c != WHITE {
                    rects.push(Rectangle::new(
                        [(px[pi].0, qx[qi].0), (px[end].1, qx[qi].1)],
                        c.filled(),
                    ));
                }
                pi = end + 1;
            }
        }
        ctx.draw_series(rects).map_err(err)?;
    }
    if map == BasinMap::Face && has_faces {
        let mut labels = Vec::new();
        for qi in 0..rows {
            for pi in 0..cols {
                let Some(face) = level.faces[qi][pi] else {
                    continue;
                };
                let a = ctx.backend_coord(&(px[pi].0, qx[qi].0));
                let b = ctx.backend_coord(&(px[pi].1, qx[qi].1));
                let (w, h) = ((b.0 - a.0).abs(), (b.1 - a.1).abs());
                if w < MIN_LABELLED_CELL_PX || h < MIN_LABELLED_CELL_PX {
                    continue;
                }
                let size = (0.45 * f64::from(w.min(h))).clamp(9.0, 16.0);
                let style = ("sans-serif", size)
                    .into_font()
                    .color(&text_color_on(face_color(Some(face))))
                    .pos(Pos::new(HPos::Center, VPos::Center));
                labels.push(Text::new(
                    face.to_string(),
                    (level.ps[pi], level.qs[qi]),
                    style,
                ));
            }
        }
        ctx.draw_series(labels).map_err(err)?;
    }
    if let Some(([p0, p1], [q0, q1])) = level.next_box {
        ctx.draw_series(std::iter::once(Rectangle::new(
            [(p0, q0), (p1, q1)],
            BLACK.stroke_width(2),
        )))
        .map_err(err)?;
    }
    Ok(())
}

/// Checks a level's shape before drawing.
fn check_level(k: usize, level: &BasinLevel) -> anyhow::Result<()> {
    let (cols, rows) = (level.ps.len(), level.qs.len());
    anyhow::ensure!(
        level.ps.iter().chain(&level.qs).all(|v| v.is_finite()),
        "basin level {k}: non-finite coordinates"
    );
    anyhow::ensure!(
        level.classes.len() == rows && level.classes.iter().all(|r| r.len() == cols),
        "basin level {k}: classes must be {rows} rows of {cols} (qs x ps)"
    );
    anyhow::ensure!(
        level.faces.is_empty()
            || (level.faces.len() == rows && level.faces.iter().all(|r| r.len() == cols)),
        "basin level {k}: faces must be empty or {rows} rows of {cols} (qs x ps)"
    );
    Ok(())
}

/// Basins of attraction (paper Figs. 7 and 11): one column per zoom level, the class map on
/// top and the bottom face at the initial condition below, each level's `next_box` outlined
/// in black, with a legend of the classes and faces. Writes `basin.png` / `basin.svg`.
pub fn basin_figures(dir: &Path, levels: &[BasinLevel], note: &str) -> anyhow::Result<()> {
    for (k, level) in levels.iter().enumerate() {
        check_level(k, level)?;
    }
    save(
        dir,
        "basin",
        &BasinFigure {
            title: format!("Basins of attraction over (p, q)\n{note}"),
            levels,
        },
    )
}

// ---------------------------------------------------------------------------------------
// Switching by pushes
// ---------------------------------------------------------------------------------------

/// Switching (paper Sec. IV D): `results[0]` unperturbed, `results[1]` perturbed by pushes at
/// the closed-loop steps `push_steps`. Writes `switch` (y1, y2 and the bottom face over step,
/// dashed lines at the pushes) and, when a trace was recorded, `switch_com` (the COM xy
/// paths, pushes crossed), each `.png` / `.svg`.
pub fn switch_figures(
    dir: &Path,
    results: &[ClosedLoopResult],
    push_steps: &[usize],
    note: &str,
) -> anyhow::Result<()> {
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
        save(
            dir,
            "switch_com",
            &Grid {
                title: format!("Switching: centre of mass seen from above\n{note}"),
                rows: vec![Row {
                    title: None,
                    panels: vec![panel],
                }],
                panel: (640, 600),
            },
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use mfprc_attractor::{TracePoint, closed_loop::ClosedLoopDivergence};
    use mfprc_reservoir::metrics::{AcfPeak, ShiftedNrmse};
    use mfprc_reservoir::{AttractorClass, Classification, Clipping};

    fn classification(class: AttractorClass) -> Classification {
        let nrmse = |error| ShiftedNrmse {
            error,
            shift: 0,
            per_channel: [error, error],
        };
        Classification {
            error_a: nrmse(0.05),
            error_b: nrmse(0.9),
            output_range: 1.0,
            acf: AcfPeak {
                value: 0.99,
                lag: Some(200),
            },
            class,
        }
    }

    fn result(
        initial: InitialCondition,
        class: Option<AttractorClass>,
        face: u8,
        trace: bool,
        phase: f64,
    ) -> ClosedLoopResult {
        let steps = 4000;
        let tail = (0..1000)
            .map(|t| {
                let t = t as f64 * 0.05 + phase;
                [1.0 + 0.4 * t.sin(), 1.0 + 0.3 * (2.0 * t).cos()]
            })
            .collect();
        let face_mask = Face::from_label(face)
            .unwrap()
            .nodes()
            .iter()
            .fold(0u16, |m, &n| m | (1 << n));
        let trace = if trace {
            (0..steps)
                .step_by(20)
                .map(|s| {
                    let t = s as f64 * 0.01 + phase;
                    TracePoint {
                        step: s,
                        y: [t.sin(), t.cos()],
                        com: [0.001 * s as f64, 0.1 * t.sin(), 0.2],
                        // On `face`, or a two-node contact (no face).
                        touch: if s % 200 < 100 { face_mask } else { 0b11 },
                    }
                })
                .collect()
        } else {
            Vec::new()
        };
        ClosedLoopResult {
            initial,
            steps,
            clipping: Clipping::AfterDivergence { min: 0.2, max: 2.0 },
            clipped: false,
            clip_triggered: false,
            clipped_fraction: 0.0,
            diverged: None,
            initial_bottom_face: Some(face),
            final_bottom_face: Some(face),
            distance: 0.1,
            speed: 0.01,
            path_length: 0.2,
            classification: class.map(classification),
            y1_maxima: Vec::new(),
            y1_minima: Vec::new(),
            tail,
            trace,
            physics_steps: 100_000,
        }
    }

    fn assert_written(dir: &Path, stem: &str) -> String {
        for ext in ["png", "svg"] {
            let path = dir.join(format!("{stem}.{ext}"));
            let len = std::fs::metadata(&path)
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
                .len();
            assert!(len > 0, "{} is empty", path.display());
        }
        std::fs::read_to_string(dir.join(format!("{stem}.svg"))).unwrap()
    }

    const NOTE: &str = "clipping: after divergence 0.2..2.0, 80000 steps";

    #[test]
    fn faces_figure_has_a_row_per_attractor() {
        let dir = tempfile::tempdir().unwrap();
        let rest = |face| InitialCondition::Rest { face };
        let mut diverged = result(rest(5), None, 5, false, 0.0);
        diverged.diverged = Some(ClosedLoopDivergence {
            step: 123,
            reason: "|y| > max_output".into(),
        });
        diverged.tail.clear();
        let mut empty = result(rest(6), Some(AttractorClass::Periodic), 6, false, 0.0);
        empty.tail.clear();
        let results = vec![
            result(rest(17), Some(AttractorClass::A), 17, false, 0.0),
            result(rest(3), Some(AttractorClass::FixedPoint), 3, false, 0.0),
            result(rest(1), Some(AttractorClass::A), 1, false, 0.5),
            result(rest(2), Some(AttractorClass::B), 2, false, 0.0),
            result(rest(4), None, 4, false, 0.0),
            diverged,
            empty,
        ];
        let faces = [17, 3, 1, 2, 4, 5, 6];
        faces_figures(dir.path(), &faces, &results, NOTE).unwrap();
        let svg = assert_written(dir.path(), "attractors");
        assert!(svg.contains("Attractor A: faces 17, 1"), "row title");
        assert!(svg.contains("Attractor B: face 2"));
        assert!(svg.contains("Fixed point @ face 3"));
        assert!(svg.contains("diverged at step 123"));
        assert!(svg.contains("no outputs"));
        assert!(svg.contains(NOTE));
        // A first, then B, then the rest.
        let pos = |s: &str| svg.find(s).unwrap();
        assert!(pos("Attractor A:") < pos("Attractor B:"));
        assert!(pos("Attractor B:") < pos("Fixed point @ face 3"));

        assert!(faces_figures(dir.path(), &faces[..2], &results, NOTE).is_err());
        let empty_dir = tempfile::tempdir().unwrap();
        faces_figures(empty_dir.path(), &[], &[], NOTE).unwrap();
        assert_written(empty_dir.path(), "attractors");
    }

    #[test]
    fn persistence_figures_with_and_without_trace() {
        let a = InitialCondition::Trained {
            target: TargetId::A,
        };
        let b = InitialCondition::Trained {
            target: TargetId::B,
        };
        let dir = tempfile::tempdir().unwrap();
        let results = vec![
            result(a, Some(AttractorClass::A), 1, true, 0.0),
            result(b, Some(AttractorClass::B), 2, true, 1.0),
        ];
        persistence_figures(dir.path(), &results, NOTE).unwrap();
        let svg = assert_written(dir.path(), "persistence_outputs");
        assert!(svg.contains("s_A^I") && svg.contains("s_B^I"));
        assert_written(dir.path(), "persistence_plane");
        assert_written(dir.path(), "persistence_com");

        let dir = tempfile::tempdir().unwrap();
        let results = vec![
            result(a, Some(AttractorClass::A), 1, false, 0.0),
            result(b, Some(AttractorClass::FixedPoint), 2, false, 1.0),
        ];
        persistence_figures(dir.path(), &results, NOTE).unwrap();
        assert_written(dir.path(), "persistence_outputs");
        assert_written(dir.path(), "persistence_plane");
        assert!(!dir.path().join("persistence_com.png").exists());
    }

    fn level(n: usize, with_faces: bool, next_box: bool) -> BasinLevel {
        let coords: Vec<f64> = (0..n)
            .map(|i| {
                if n == 1 {
                    0.5
                } else {
                    i as f64 / (n - 1) as f64
                }
            })
            .collect();
        let classes = (0..n)
            .map(|qi| {
                (0..n)
                    .map(|pi| ((qi + 2 * pi + 1) % 8) as i64 - 1)
                    .collect()
            })
            .collect();
        let faces = if with_faces {
            (0..n)
                .map(|qi| {
                    (0..n)
                        .map(|pi| ((qi * n + pi) % 22 != 5).then_some(((qi + pi) % 20 + 1) as u8))
                        .collect()
                })
                .collect()
        } else {
            Vec::new()
        };
        BasinLevel {
            ps: coords.clone(),
            qs: coords,
            classes,
            faces,
            next_box: next_box.then_some(([0.2, 0.4], [0.6, 0.8])),
        }
    }

    #[test]
    fn basin_figure_levels_of_any_size() {
        let dir = tempfile::tempdir().unwrap();
        let levels = vec![
            level(1, true, false),
            level(8, true, true),
            level(120, true, true),
            level(5, false, false),
        ];
        basin_figures(dir.path(), &levels, NOTE).unwrap();
        let svg = assert_written(dir.path(), "basin");
        assert!(svg.contains("level 3: attractor class (120 x 120)"));
        assert!(svg.contains("fixed point") && svg.contains("unclassified"));

        let mut bad = level(4, true, false);
        bad.classes[2].pop();
        assert!(basin_figures(dir.path(), &[bad], NOTE).is_err());
        let mut bad = level(4, true, false);
        bad.faces.pop();
        assert!(basin_figures(dir.path(), &[bad], NOTE).is_err());

        let dir = tempfile::tempdir().unwrap();
        basin_figures(dir.path(), &[], NOTE).unwrap();
        assert_written(dir.path(), "basin");
    }

    #[test]
    fn basin_cell_extents_are_midpoints() {
        assert_eq!(
            cell_extents(&[0.0, 1.0, 3.0]),
            vec![(-0.5, 0.5), (0.5, 2.0), (2.0, 4.0)]
        );
        assert_eq!(cell_extents(&[2.0]), vec![(1.5, 2.5)]);
        assert!(cell_extents(&[]).is_empty());
    }

    #[test]
    fn switch_figures_with_and_without_trace() {
        let a = InitialCondition::Trained {
            target: TargetId::A,
        };
        let dir = tempfile::tempdir().unwrap();
        let results = vec![
            result(a, Some(AttractorClass::A), 1, true, 0.0),
            result(a, Some(AttractorClass::B), 2, true, 0.3),
        ];
        switch_figures(dir.path(), &results, &[1000, 2500], NOTE).unwrap();
        let svg = assert_written(dir.path(), "switch");
        assert!(svg.contains("unperturbed") && svg.contains("perturbed"));
        assert_written(dir.path(), "switch_com");

        let dir = tempfile::tempdir().unwrap();
        let results = vec![
            result(a, Some(AttractorClass::A), 1, false, 0.0),
            result(a, None, 2, false, 0.3),
        ];
        switch_figures(dir.path(), &results, &[1000], NOTE).unwrap();
        assert_written(dir.path(), "switch");
        assert!(!dir.path().join("switch_com.svg").exists());
    }

    #[test]
    fn touch_masks_name_faces() {
        for face in Face::all() {
            let mask = face.nodes().iter().fold(0u16, |m, &n| m | (1 << n));
            assert_eq!(touch_face(mask), Some(face.label()));
        }
        assert_eq!(touch_face(0b11), None);
        assert_eq!(touch_face(0b1111), None);
        assert_eq!(touch_face(0b1000_0000_0000_0011), None);
    }
}
