//! Fig. 8: post-learning studies. The class of the attractor reached from s_A^I and from
//! s_B^I over a (k_pas, k_act) map with the locomotion distance beside it (Fig. 8a, c), and
//! the bifurcation diagram of y1's local extrema along k_act (Fig. 8b).

use crate::basin::{
    BASIN_LEGEND_PX, BASIN_PANEL, cell_extents, draw_basin_legend, extent_range, map_axes,
};
use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::{Result, ensure};
use crate::panels::*;
use crate::style::*;

/// A post-learning map: `classes[ic][act_index][pas_index]` (class codes of
/// `mfprc_attractor::class_code`, 6 for no result), `distance[ic][..][..]` the COM
/// distance over the final window (NaN for no result); `ic` 0 is s_A^I, 1 is s_B^I.
#[derive(Debug, Clone)]
pub struct StiffnessMap {
    pub k_pas: Vec<f64>,
    pub k_act: Vec<f64>,
    pub classes: [Vec<Vec<i64>>; 2],
    pub distance: [Vec<Vec<f64>>; 2],
    /// Steps of the final window the distance is measured over.
    pub window: usize,
    /// Retrained at each point (the pre-learning region, Fig. 9) rather than the readout kept.
    pub pre_learning: bool,
    /// A training plan's target names, for the legend (empty: A and B).
    pub targets: Vec<String>,
    /// The catalogue numbers of each class's attractors, for the legend.
    pub catalog: ClassIds,
}

/// A bifurcation slice: per `k_act` value and initial condition, y1's local maxima and
/// minima over the final window and the class there.
#[derive(Debug, Clone)]
pub struct BifurcationSlice {
    pub k_pas: f64,
    pub k_act: Vec<f64>,
    /// `extrema[ic][i]`: maxima and minima of y1 at `k_act[i]`.
    pub extrema: [Vec<Vec<f64>>; 2],
    pub classes: [Vec<i64>; 2],
    /// A training plan's target names, for the legend (empty: A and B).
    pub targets: Vec<String>,
    /// The catalogue numbers of each class's attractors, for the legend.
    pub catalog: ClassIds,
}

const IC_NAMES: [&str; 2] = ["from s_A^I", "from s_B^I"];

#[derive(Debug)]
struct MapFigure<'a> {
    title: String,
    map: &'a StiffnessMap,
}

/// White (0) to dark blue (the largest distance).
fn distance_color(d: f64, max: f64) -> RGBColor {
    if !d.is_finite() {
        return COLOR_GREY;
    }
    let t = if max > 0.0 {
        (d / max).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let mix = |a: u8, b: u8| (f64::from(a) + t * (f64::from(b) - f64::from(a))).round() as u8;
    RGBColor(mix(255, 8), mix(255, 48), mix(255, 107))
}

impl MapFigure<'_> {
    fn panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        ic: usize,
        distance: bool,
    ) -> Result<()> {
        let m = self.map;
        let px = cell_extents(&m.k_pas);
        let ax = cell_extents(&m.k_act);
        let (x0, x1) = extent_range(&px);
        let (y0, y1) = extent_range(&ax);
        let max = m
            .distance
            .iter()
            .flatten()
            .flatten()
            .copied()
            .filter(|d| d.is_finite())
            .fold(0.0, f64::max);
        let title = if distance {
            format!(
                "{}: distance over the final {} steps (white 0, dark {max:.2} m)",
                IC_NAMES[ic], m.window
            )
        } else {
            format!("{}: attractor class", IC_NAMES[ic])
        };
        let mut ctx = map_axes(
            area,
            &title,
            (x0, x1),
            (y0, y1),
            ("k_pas (N/m)", "k_act (N/m)"),
        )?;
        let mut rects = Vec::new();
        for (ai, row) in m.classes[ic].iter().enumerate() {
            for (pi, &class) in row.iter().enumerate() {
                let c = if distance {
                    distance_color(m.distance[ic][ai][pi], max)
                } else {
                    class_color(class)
                };
                rects.push(Rectangle::new(
                    [(px[pi].0, ax[ai].0), (px[pi].1, ax[ai].1)],
                    c.filled(),
                ));
            }
        }
        ctx.draw_series(rects).map_err(err)?;
        Ok(())
    }
}

impl Figure for MapFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (
            2 * BASIN_PANEL.0,
            FIGURE_TITLE_PX + 2 * BASIN_PANEL.1 + BASIN_LEGEND_PX,
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        root.fill(&WHITE).map_err(err)?;
        let body = draw_title(root, &self.title)?;
        let (_, h) = body.dim_in_pixel();
        let (maps, legend) = body.split_vertically(h.saturating_sub(BASIN_LEGEND_PX));
        draw_basin_legend(&legend, false, &self.map.targets, &self.map.catalog)?;
        let cells = maps.split_evenly((2, 2));
        for ic in 0..2 {
            self.panel(&cells[ic], ic, false)?;
            self.panel(&cells[2 + ic], ic, true)?;
        }
        Ok(())
    }
}

/// Writes `stiffness.png` / `stiffness.svg`: the class maps from s_A^I and s_B^I on top,
/// the distance maps below (paper Fig. 8a, c).
pub fn stiffness_figures(dir: &Path, map: &StiffnessMap, note: &str) -> Result<()> {
    let (rows, cols) = (map.k_act.len(), map.k_pas.len());
    for ic in 0..2 {
        ensure!(
            map.classes[ic].len() == rows
                && map.classes[ic].iter().all(|r| r.len() == cols)
                && map.distance[ic].len() == rows
                && map.distance[ic].iter().all(|r| r.len() == cols),
            "stiffness map: {rows} rows of {cols} expected"
        );
    }
    save(
        dir,
        "stiffness",
        &MapFigure {
            title: if map.pre_learning {
                format!(
                    "Pre-learning region ({cols} x {rows}): the readout trained anew at each (k_pas, k_act)\n{note}"
                )
            } else {
                format!(
                    "Post-learning stiffness map ({cols} x {rows}): readout kept, k_pas and k_act changed\n{note}"
                )
            },
            map,
        },
    )
}

/// Writes `bifurcation.png` / `bifurcation.svg`: y1's local maxima and minima over the final
/// window against k_act, one panel per initial condition, coloured by class (Fig. 8b).
pub fn bifurcation_figures(dir: &Path, slice: &BifurcationSlice, note: &str) -> Result<()> {
    let mut panels = Vec::new();
    for ic in 0..2 {
        let mut curves = Vec::new();
        for (code, name) in class_names(&slice.targets, &slice.catalog) {
            let points: Vec<(f64, f64)> = slice
                .k_act
                .iter()
                .enumerate()
                .filter(|&(i, _)| slice.classes[ic].get(i) == Some(&code))
                .flat_map(|(i, &k)| slice.extrema[ic][i].iter().map(move |&y| (k, y)))
                .collect();
            if points.is_empty() {
                continue;
            }
            let mut c = Curve::line(name, points, class_color(code));
            c.dots = true;
            c.width = 2;
            curves.push(c);
        }
        panels.push(Panel {
            title: format!("{}: local extrema of y1", IC_NAMES[ic]),
            x_label: "k_act (N/m)".into(),
            y_label: "y1".into(),
            curves,
            ..Panel::default()
        });
    }
    save(
        dir,
        "bifurcation",
        &Grid {
            title: format!(
                "Post-learning bifurcation diagram at k_pas = {} N/m ({} values of k_act)\n{note}",
                slice.k_pas,
                slice.k_act.len()
            ),
            rows: vec![Row {
                title: None,
                panels,
            }],
            panel: (620, 460),
        },
    )
}
