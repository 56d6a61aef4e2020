//! Beyond the paper: a `sweep` study (a parameter-selected behaviour). Over the values of one
//! body or environment parameter, how many of the rest faces lead to each class, and the local
//! extrema of `y1` from every face coloured by class (a bifurcation diagram over the
//! parameter, in the spirit of the paper's Fig. 8(b)).

use std::path::Path;

use crate::error::Result;
use crate::panels::*;
use crate::style::*;

/// A sweep: `classes[v][f]` and `extrema[v][f]` for value `values[v]` and face `faces[f]`
/// (class codes of `mfprc_attractor::class_code`, 6 for no result).
#[derive(Debug, Clone)]
pub struct SweepMap {
    /// The parameter's name (`gravity`).
    pub param: String,
    /// Its unit (`m/s^2`; empty for none).
    pub unit: String,
    /// Its values, in order.
    pub values: Vec<f64>,
    /// The rest faces.
    pub faces: Vec<u8>,
    /// Class code per value and face.
    pub classes: Vec<Vec<i64>>,
    /// y1's local maxima and minima over the final window per value and face.
    pub extrema: Vec<Vec<Vec<f64>>>,
    /// A training plan's target names, for the legend (empty: A and B).
    pub targets: Vec<String>,
    /// The catalogue numbers of each class's attractors, for the legend.
    pub catalog: ClassIds,
}

/// Writes `sweep.png` / `sweep.svg`: faces per class against the parameter, and y1's extrema.
pub fn sweep_figures(dir: &Path, map: &SweepMap, note: &str) -> Result<()> {
    let x_label = if map.unit.is_empty() {
        map.param.clone()
    } else {
        format!("{} ({})", map.param, map.unit)
    };
    let mut counts = Vec::new();
    let mut extrema = Vec::new();
    for (code, name) in class_names(&map.targets, &map.catalog) {
        let per_value: Vec<(f64, f64)> = map
            .values
            .iter()
            .zip(&map.classes)
            .map(|(&v, row)| (v, row.iter().filter(|&&c| c == code).count() as f64))
            .collect();
        if per_value.iter().all(|&(_, n)| n == 0.0) {
            continue;
        }
        let mut c = Curve::line(name.clone(), per_value, class_color(code));
        c.width = 2;
        counts.push(c);
        let points: Vec<(f64, f64)> = map
            .values
            .iter()
            .zip(map.classes.iter().zip(&map.extrema))
            .flat_map(|(&v, (row, ext))| {
                row.iter()
                    .zip(ext)
                    .filter(move |&(&c, _)| c == code)
                    .flat_map(move |(_, ys)| ys.iter().map(move |&y| (v, y)))
            })
            .collect();
        if !points.is_empty() {
            let mut c = Curve::line(name, points, class_color(code));
            c.dots = true;
            c.width = 0;
            extrema.push(c);
        }
    }
    // The trained targets on top: the untrained classes, often many more points, first.
    extrema.reverse();
    let n = map.faces.len();
    let panels = vec![
        Panel {
            title: format!("rest faces (of {n}) reaching each class"),
            x_label: x_label.clone(),
            y_label: "faces".into(),
            curves: counts,
            y_range: Some((0.0, n as f64 + 0.5)),
            integer_y_labels: Some(n.min(10) + 1),
            ..Panel::default()
        },
        Panel {
            title: "local extrema of y1 from every face".into(),
            x_label,
            y_label: "y1".into(),
            curves: extrema,
            ..Panel::default()
        },
    ];
    save(
        dir,
        "sweep",
        &Grid {
            title: format!(
                "From rest on {n} faces over {} values of {}\n{note}",
                map.values.len(),
                map.param
            ),
            rows: vec![Row {
                title: None,
                panels,
            }],
            panel: (620, 460),
        },
    )
}
