//! Figs. 7 and 11: class and bottom-face maps over (p, q), one column per zoom level.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::error::{Result, ensure};
use crate::panels::*;
use crate::style::*;

/// Cell extents of grid coordinates: midpoints between neighbours, half a step beyond the
/// ends (a lone coordinate gets +-0.5).
pub(crate) fn cell_extents(cs: &[f64]) -> Vec<(f64, f64)> {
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
pub(crate) fn extent_range(ext: &[(f64, f64)]) -> (f64, f64) {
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
pub(crate) enum BasinMap {
    Class,
    Face,
}

#[derive(Debug)]
pub(crate) struct BasinFigure<'a> {
    pub(crate) title: String,
    pub(crate) levels: &'a [BasinLevel],
}

pub(crate) const BASIN_PANEL: (u32, u32) = (440, 460);
pub(crate) const BASIN_LEGEND_PX: u32 = 84;

impl Figure for BasinFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (
            (self.levels.len().max(1) as u32 * BASIN_PANEL.0).max(900),
            FIGURE_TITLE_PX + 2 * BASIN_PANEL.1 + BASIN_LEGEND_PX,
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        root.fill(&WHITE).map_err(err)?;
        let body = draw_title(root, &self.title)?;
        let (_, h) = body.dim_in_pixel();
        let (maps, legend) = body.split_vertically(h.saturating_sub(BASIN_LEGEND_PX));
        // Every level's catalogue numbers in one legend.
        let targets = self.levels.first().map_or(&[][..], |l| &l.targets[..]);
        let mut catalog = ClassIds::new();
        for level in self.levels {
            for (code, ids) in &level.catalog {
                catalog.entry(*code).or_default().extend(ids);
            }
        }
        for ids in catalog.values_mut() {
            ids.sort_unstable();
            ids.dedup();
        }
        draw_basin_legend(&legend, true, targets, &catalog)?;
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
            draw_basin_map(&cells[k], level, k, BasinMap::Class, None)?;
            draw_basin_map(&cells[n + k], level, k, BasinMap::Face, None)?;
        }
        Ok(())
    }
}

/// Colour swatches of the classes and, with `faces`, of the bottom faces.
pub(crate) fn draw_basin_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    faces: bool,
    targets: &[String],
    catalog: &ClassIds,
) -> Result<()> {
    let font = ("sans-serif", 13).into_font();
    let mut x = 16;
    let y = 10;
    area.draw_text("class:", &font.color(&BLACK), (x, y))
        .map_err(err)?;
    x += 52;
    for (code, name) in class_names(targets, catalog) {
        let name = name.as_str();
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
    if !faces {
        return Ok(());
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

/// The axes of a cell map (a basin or stiffness map): a caption, no grid, six labels a side.
pub(crate) fn map_axes<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    title: &str,
    x: (f64, f64),
    y: (f64, f64),
    (x_desc, y_desc): (&str, &str),
) -> Result<
    ChartContext<
        'a,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
> {
    let mut ctx = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 14))
        .margin(10)
        .x_label_area_size(38)
        .y_label_area_size(56)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)
        .map_err(err)?;
    ctx.configure_mesh()
        .disable_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style(("sans-serif", 12))
        .axis_desc_style(("sans-serif", 13))
        .x_labels(6)
        .y_labels(6)
        .draw()
        .map_err(err)?;
    Ok(ctx)
}

/// One class or face map of a basin level: one rectangle per run of equal cells in a row.
pub(crate) fn draw_basin_map<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    level: &BasinLevel,
    index: usize,
    map: BasinMap,
    title: Option<&str>,
) -> Result<()> {
    let (cols, rows) = (level.ps.len(), level.qs.len());
    let px = cell_extents(&level.ps);
    let qx = cell_extents(&level.qs);
    let (x0, x1) = extent_range(&px);
    let (y0, y1) = extent_range(&qx);
    let has_faces = !level.faces.is_empty();
    let title = match (title, map) {
        (Some(t), _) => t.to_string(),
        (None, BasinMap::Class) => format!("level {index}: attractor class ({cols} x {rows})"),
        (None, BasinMap::Face) if has_faces => format!("level {index}: bottom face at start"),
        (None, BasinMap::Face) => format!("level {index}: bottom face (not recorded)"),
    };
    let mut ctx = map_axes(area, &title, (x0, x1), (y0, y1), ("p", "q"))?;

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
pub(crate) fn check_level(k: usize, level: &BasinLevel) -> Result<()> {
    let (cols, rows) = (level.ps.len(), level.qs.len());
    ensure!(
        level.ps.iter().chain(&level.qs).all(|v| v.is_finite()),
        "basin level {k}: non-finite coordinates"
    );
    ensure!(
        level.classes.len() == rows && level.classes.iter().all(|r| r.len() == cols),
        "basin level {k}: classes must be {rows} rows of {cols} (qs x ps)"
    );
    ensure!(
        level.faces.is_empty()
            || (level.faces.len() == rows && level.faces.iter().all(|r| r.len() == cols)),
        "basin level {k}: faces must be empty or {rows} rows of {cols} (qs x ps)"
    );
    Ok(())
}

/// Basins of attraction (paper Figs. 7 and 11): one column per zoom level, the class map on
/// top and the bottom face at the initial condition below, each level's `next_box` outlined
/// in black, with a legend of the classes and faces. Writes `basin.png` / `basin.svg`.
pub fn basin_figures(dir: &Path, levels: &[BasinLevel], note: &str) -> Result<()> {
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
