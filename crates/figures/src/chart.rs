//! Line charts of one panel (the figures of `mfprc reproduce`, in the spirit of the paper's
//! Fig. 3), the embedded font, and the qualitative palette, drawn with plotters as PNG and SVG.

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

use crate::error::{Context, FigureError, Result};

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

fn err<E: std::fmt::Debug>(e: E) -> FigureError {
    FigureError::Draw(format!("{e:?}"))
}

/// Registers the embedded font for bitmap output (SVG text needs none); idempotent.
pub fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // The font is compiled in and known to parse.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// One line of a chart.
#[derive(Debug)]
pub struct Series<'a> {
    /// Legend label.
    pub label: &'a str,
    /// Points (x, y).
    pub points: Vec<(f64, f64)>,
    /// Colour.
    pub color: RGBColor,
    /// A reference curve (thin and light) instead of a data line.
    pub dashed: bool,
    /// Mark the last point (makes a fixed point visible).
    pub mark_last: bool,
}

/// A chart with a title, axis labels and several series.
#[derive(Debug)]
pub struct Chart<'a> {
    /// Title.
    pub title: String,
    /// X axis label.
    pub x_label: &'a str,
    /// Y axis label.
    pub y_label: &'a str,
    /// The lines.
    pub series: Vec<Series<'a>>,
    /// Keep x and y at the same scale (paths seen from above).
    pub equal_axes: bool,
}

fn bounds(chart: &Chart) -> ((f64, f64), (f64, f64)) {
    let mut x = (f64::INFINITY, f64::NEG_INFINITY);
    let mut y = (f64::INFINITY, f64::NEG_INFINITY);
    for s in &chart.series {
        for &(px, py) in &s.points {
            if px.is_finite() && py.is_finite() {
                x = (x.0.min(px), x.1.max(px));
                y = (y.0.min(py), y.1.max(py));
            }
        }
    }
    if !x.0.is_finite() {
        return ((0.0, 1.0), (0.0, 1.0));
    }
    let pad = |(lo, hi): (f64, f64)| {
        let span = (hi - lo).max(1e-9);
        (lo - 0.05 * span, hi + 0.05 * span)
    };
    let (mut x, mut y) = (pad(x), pad(y));
    if chart.equal_axes {
        let half = 0.5 * (x.1 - x.0).max(y.1 - y.0);
        let (cx, cy) = (0.5 * (x.0 + x.1), 0.5 * (y.0 + y.1));
        x = (cx - half, cx + half);
        y = (cy - half, cy + half);
    }
    (x, y)
}

fn draw<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, chart: &Chart) -> Result<()>
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE).map_err(err)?;
    let ((x0, x1), (y0, y1)) = bounds(chart);
    let mut ctx = ChartBuilder::on(area)
        .caption(&chart.title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    ctx.configure_mesh()
        .x_desc(chart.x_label)
        .y_desc(chart.y_label)
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(err)?;
    for s in &chart.series {
        let color = s.color;
        if s.dashed {
            let light = color.mix(0.45);
            ctx.draw_series(LineSeries::new(
                s.points.iter().copied(),
                light.stroke_width(1),
            ))
            .map_err(err)?
            .label(s.label)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], light.stroke_width(1))
            });
        } else {
            ctx.draw_series(LineSeries::new(
                s.points.iter().copied(),
                color.stroke_width(2),
            ))
            .map_err(err)?
            .label(s.label)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        }
    }
    for s in chart.series.iter().filter(|s| s.mark_last) {
        if let Some(&last) = s.points.last() {
            ctx.draw_series(std::iter::once(Circle::new(last, 5, s.color.filled())))
                .map_err(err)?;
        }
    }
    ctx.configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(err)?;
    area.present().map_err(err)?;
    Ok(())
}

/// Writes `stem.png` and `stem.svg` in `dir`.
pub fn save(dir: &Path, stem: &str, chart: &Chart, size: (u32, u32)) -> Result<()> {
    register_font();
    let png = dir.join(format!("{stem}.png"));
    let svg = dir.join(format!("{stem}.svg"));
    {
        let area = BitMapBackend::new(&png, size).into_drawing_area();
        draw(&area, chart).with_context(|| format!("drawing {}", png.display()))?;
    }
    {
        let area = SVGBackend::new(&svg, size).into_drawing_area();
        draw(&area, chart).with_context(|| format!("drawing {}", svg.display()))?;
    }
    Ok(())
}

/// A qualitative palette.
pub const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];
