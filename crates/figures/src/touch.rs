//! Fig. 12: the touch sensors and the bottom face over time windows of open-loop drives over
//! (p, q). One row per window: the rate of each of the 12 touch sensors (one per node, 0..11) at every grid point (left,
//! grid points in job order, q-major) and the bottom face the three most frequent sensors
//! make (right).

use crate::basin::{BASIN_LEGEND_PX, BasinMap, draw_basin_legend, draw_basin_map, map_axes};
use std::path::Path;

use mfprc_tensegrity::NODE_COUNT;
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::{Result, ensure};
use crate::panels::*;
use crate::style::*;

/// The touch windows of a `(p, q)` grid of drives: `rates[w][q_index][p_index]` the touch
/// sensors' rates (12 on the six-bar) in window `w` (None: no result), `faces[w][..][..]` its bottom face.
#[derive(Debug, Clone)]
pub struct TouchGrid {
    pub ps: Vec<f64>,
    pub qs: Vec<f64>,
    /// `[start, end)` drive steps of each window.
    pub windows: Vec<[usize; 2]>,
    pub rates: Vec<Vec<Vec<Option<Vec<f64>>>>>,
    pub faces: Vec<Vec<Vec<Option<u8>>>>,
}

const TOUCH_ROW_PX: u32 = 330;
const TOUCH_PANEL_W: u32 = 520;

/// White (never touched) to black (always).
fn rate_color(rate: f64) -> RGBColor {
    let v = (255.0 * (1.0 - rate.clamp(0.0, 1.0))).round() as u8;
    RGBColor(v, v, v)
}

#[derive(Debug)]
struct TouchFigure<'a> {
    title: String,
    grid: &'a TouchGrid,
}

impl TouchFigure<'_> {
    fn rates_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        w: usize,
    ) -> Result<()> {
        let g = self.grid;
        let cells: Vec<Option<&[f64]>> =
            g.rates[w].iter().flatten().map(|c| c.as_deref()).collect();
        let n = cells.len().max(1) as f64;
        // The body's touch sensors (12 on the six-bar, one per node on any structure).
        let sensors = cells
            .iter()
            .flatten()
            .map(|r| r.len())
            .max()
            .unwrap_or(NODE_COUNT);
        let [start, end] = g.windows[w];
        let mut ctx = map_axes(
            area,
            &format!("steps {start}..{end}: touch rate per sensor (white 0, black 1)"),
            (-0.5, n - 0.5),
            (-0.5, sensors as f64 - 0.5),
            ("grid point (q-major job order)", "touch sensor (node)"),
        )?;
        let mut rects = Vec::new();
        for (i, c) in cells.iter().enumerate() {
            for s in 0..sensors {
                let color = c
                    .and_then(|r| r.get(s))
                    .map_or(COLOR_GREY, |&r| rate_color(r));
                let x = i as f64;
                let y = s as f64;
                rects.push(Rectangle::new(
                    [(x - 0.5, y - 0.5), (x + 0.5, y + 0.5)],
                    color.filled(),
                ));
            }
        }
        ctx.draw_series(rects).map_err(err)?;
        Ok(())
    }
}

impl Figure for TouchFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (
            2 * TOUCH_PANEL_W,
            FIGURE_TITLE_PX
                + self.grid.windows.len().max(1) as u32 * TOUCH_ROW_PX
                + BASIN_LEGEND_PX,
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        root.fill(&WHITE).map_err(err)?;
        let body = draw_title(root, &self.title)?;
        let (_, h) = body.dim_in_pixel();
        let (rows, legend) = body.split_vertically(h.saturating_sub(BASIN_LEGEND_PX));
        draw_basin_legend(&legend, true, &[], &ClassIds::new())?;
        let g = self.grid;
        if g.windows.is_empty() {
            return Ok(());
        }
        let cells = rows.split_evenly((g.windows.len(), 2));
        for w in 0..g.windows.len() {
            self.rates_panel(&cells[2 * w], w)?;
            let level = BasinLevel {
                ps: g.ps.clone(),
                qs: g.qs.clone(),
                classes: vec![vec![6; g.ps.len()]; g.qs.len()],
                faces: g.faces[w].clone(),
                next_box: None,
                targets: Vec::new(),
                catalog: ClassIds::new(),
            };
            let [start, end] = g.windows[w];
            let title = format!("steps {start}..{end}: bottom face");
            draw_basin_map(&cells[2 * w + 1], &level, w, BasinMap::Face, Some(&title))?;
        }
        Ok(())
    }
}

/// Writes `touch.png` / `touch.svg` (paper Fig. 12).
pub fn touch_figures(dir: &Path, grid: &TouchGrid, note: &str) -> Result<()> {
    let (rows, cols) = (grid.qs.len(), grid.ps.len());
    ensure!(
        grid.rates.len() == grid.windows.len() && grid.faces.len() == grid.windows.len(),
        "touch grid: one rate and face map per window expected"
    );
    for w in 0..grid.windows.len() {
        ensure!(
            grid.rates[w].len() == rows
                && grid.rates[w].iter().all(|r| r.len() == cols)
                && grid.faces[w].len() == rows
                && grid.faces[w].iter().all(|r| r.len() == cols),
            "touch grid window {w}: {rows} rows of {cols} expected"
        );
    }
    save(
        dir,
        "touch",
        &TouchFigure {
            title: format!(
                "Touch sensors and bottom face over windows of open-loop drives ({cols} x {rows}; p {}..{}, q {}..{})\n{note}",
                grid.ps.first().copied().unwrap_or(0.0),
                grid.ps.last().copied().unwrap_or(0.0),
                grid.qs.first().copied().unwrap_or(0.0),
                grid.qs.last().copied().unwrap_or(0.0),
            ),
            grid,
        },
    )
}
