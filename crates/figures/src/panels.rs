//! Panels, multi-panel figures and saving as PNG + SVG.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::{Context, Result};
use crate::style::*;

/// One line or point set of a panel.
#[derive(Debug, Clone)]
pub(crate) struct Curve {
    /// Legend label ("" for none).
    pub(crate) label: String,
    pub(crate) points: Vec<(f64, f64)>,
    pub(crate) color: RGBColor,
    /// Opacity.
    pub(crate) alpha: f64,
    /// Line width, px.
    pub(crate) width: u32,
    /// Draw dots instead of a line.
    pub(crate) dots: bool,
}

impl Curve {
    pub(crate) fn line(
        label: impl Into<String>,
        points: Vec<(f64, f64)>,
        color: RGBColor,
    ) -> Curve {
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
pub(crate) enum MarkShape {
    /// Open circle (a path's start).
    Ring,
    /// Filled circle (a path's end, a fixed point).
    Dot,
    /// Cross (a push).
    Cross,
}

#[derive(Debug, Clone, Copy)]
pub(crate) struct Mark {
    pub(crate) at: (f64, f64),
    pub(crate) color: RGBColor,
    pub(crate) shape: MarkShape,
}

/// One chart.
#[derive(Debug, Clone, Default)]
pub(crate) struct Panel {
    pub(crate) title: String,
    pub(crate) x_label: String,
    pub(crate) y_label: String,
    pub(crate) curves: Vec<Curve>,
    pub(crate) marks: Vec<Mark>,
    /// Dashed vertical lines at these x.
    pub(crate) vlines: Vec<f64>,
    /// Same scale on both axes (paths seen from above).
    pub(crate) equal_axes: bool,
    /// Fixed y range (else from the data).
    pub(crate) y_range: Option<(f64, f64)>,
    /// Fixed x range (else from the data and `vlines`).
    pub(crate) x_range: Option<(f64, f64)>,
    /// Integer y labels, this many.
    pub(crate) integer_y_labels: Option<usize>,
    /// Integer x labels (steps).
    pub(crate) integer_x_labels: bool,
}

pub(crate) fn finite(p: &(f64, f64)) -> bool {
    p.0.is_finite() && p.1.is_finite()
}

pub(crate) fn pad((lo, hi): (f64, f64)) -> (f64, f64) {
    let scale = lo.abs().max(hi.abs()).max(1.0);
    if hi - lo <= 1e-9 * scale {
        // A constant: centre it in a range of its own size.
        return (lo - 0.5 * scale, hi + 0.5 * scale);
    }
    let span = hi - lo;
    (lo - 0.05 * span, hi + 0.05 * span)
}

pub(crate) fn panel_bounds(panel: &Panel) -> ((f64, f64), (f64, f64)) {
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

pub(crate) fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
) -> Result<()> {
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
pub(crate) trait Figure {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>;
}

/// Writes a figure of one panel as `stem.png` and `stem.svg` in `dir`.
pub(crate) fn save_panel(
    dir: &Path,
    stem: &str,
    title: String,
    panel: Panel,
    size: (u32, u32),
) -> Result<()> {
    save(dir, stem, &one_panel(title, panel, size))
}

/// Writes `stem.png` and `stem.svg` in `dir`.
pub(crate) fn save<F: Figure>(dir: &Path, stem: &str, figure: &F) -> Result<()> {
    crate::chart::register_font();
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

/// Where figures go: PNG + SVG files in a folder, or the SVG text of the one figure named
/// `stem` (the others are skipped without drawing).
#[derive(Debug)]
pub(crate) enum Output<'a> {
    Dir(&'a Path),
    Svg { stem: String, svg: Option<String> },
}

impl Output<'_> {
    /// Writes or keeps `figure` as `stem`.
    pub(crate) fn put<F: Figure>(&mut self, stem: &str, figure: &F) -> Result<()> {
        match self {
            Output::Dir(dir) => save(dir, stem, figure),
            Output::Svg { stem: wanted, svg } => {
                if wanted == stem {
                    *svg = Some(render_svg(figure).with_context(|| format!("drawing {stem}"))?);
                }
                Ok(())
            }
        }
    }

    /// [`Output::put`] of a figure of one panel.
    pub(crate) fn put_panel(
        &mut self,
        stem: &str,
        title: String,
        panel: Panel,
        size: (u32, u32),
    ) -> Result<()> {
        self.put(stem, &one_panel(title, panel, size))
    }
}

/// The SVG text of `figure`.
pub(crate) fn render_svg<F: Figure>(figure: &F) -> Result<String> {
    // Text is laid out with the embedded font, SVG or not.
    crate::chart::register_font();
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, figure.size()).into_drawing_area();
        figure.draw(&root)?;
        root.present().map_err(err)?;
    }
    Ok(text)
}

fn one_panel(title: String, panel: Panel, size: (u32, u32)) -> Grid {
    Grid {
        title,
        rows: vec![Row {
            title: None,
            panels: vec![panel],
        }],
        panel: size,
    }
}

/// A row of panels with an optional title.
#[derive(Debug, Clone)]
pub(crate) struct Row {
    pub(crate) title: Option<String>,
    pub(crate) panels: Vec<Panel>,
}

/// Rows of panels under a figure title.
#[derive(Debug, Clone)]
pub(crate) struct Grid {
    pub(crate) title: String,
    pub(crate) rows: Vec<Row>,
    /// Size of one panel, px.
    pub(crate) panel: (u32, u32),
}

pub(crate) const FIGURE_TITLE_PX: u32 = 64;
pub(crate) const ROW_TITLE_PX: u32 = 30;

impl Grid {
    pub(crate) fn cols(&self) -> usize {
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

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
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
pub(crate) fn draw_title<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
) -> Result<DrawingArea<DB, Shift>> {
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
