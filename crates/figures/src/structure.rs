//! A tensegrity's found form (issue 23, `mfprc structure`), resting on its face 1: its bars,
//! cables and actuators seen from above and from two sides.

use std::path::Path;

use mfprc_tensegrity::structure::StructureSpec;
use mfprc_tensegrity::structure::form_finding::Form;
use mfprc_tensegrity::structure::hull::resting_on;
use plotters::prelude::*;

use crate::error::Result;
use crate::panels::*;
use crate::style::*;

/// Writes `structure.png` / `.svg` in `dir`: three orthographic views of `form` resting on
/// its face 1 (the floor at z = 0), titled with `name` (the robot file as the user gave it).
pub fn structure_figures(dir: &Path, name: &str, spec: &StructureSpec, form: &Form) -> Result<()> {
    let nodes = match form.faces.first() {
        Some(&face) => resting_on(&form.nodes, face),
        None => form.nodes.clone(),
    };
    let views = [
        ("from above (x, y)", 0, 1),
        ("from the side (x, z)", 0, 2),
        ("from the side (y, z)", 1, 2),
    ];
    let panels = views
        .iter()
        .map(|&(title, a, b)| {
            let at = |n: usize| (nodes[n][a], nodes[n][b]);
            let mut curves = Vec::new();
            let member =
                |label: &str, first: bool, nodes: [usize; 2], color: RGBColor, width: u32| Curve {
                    label: if first {
                        label.to_string()
                    } else {
                        String::new()
                    },
                    points: vec![at(nodes[0]), at(nodes[1])],
                    color,
                    alpha: 1.0,
                    width,
                    dots: false,
                };
            for (c, cable) in spec.cables.iter().enumerate() {
                let label = format!("{} cables", spec.cables.len());
                curves.push(member(&label, c == 0, cable.nodes, COLOR_PERIODIC, 1));
            }
            for (i, actuator) in spec.actuators.iter().enumerate() {
                let label = format!("{} actuators", spec.actuators.len());
                curves.push(member(&label, i == 0, actuator.nodes, COLOR_A, 2));
            }
            for (i, bar) in spec.bars.iter().enumerate() {
                let label = format!("{} bars", spec.bars.len());
                curves.push(member(&label, i == 0, bar.nodes, BLACK, 4));
            }
            curves.push(Curve {
                label: String::new(),
                points: (0..nodes.len()).map(at).collect(),
                color: BLACK,
                alpha: 1.0,
                width: 3,
                dots: true,
            });
            let axis = |k: usize| ["x (m)", "y (m)", "z (m)"][k].to_string();
            Panel {
                title: title.to_string(),
                x_label: axis(a),
                y_label: axis(b),
                curves,
                equal_axes: true,
                ..Panel::default()
            }
        })
        .collect();
    let tensions = form
        .cable_tensions
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), &t| {
            (lo.min(t), hi.max(t))
        });
    save(
        dir,
        "structure",
        &Grid {
            title: format!(
                "{name} resting on face 1: {} nodes, {} faces, cable tension {:.1}-{:.1} N, softest motion {:.1} N/m",
                form.nodes.len(),
                form.faces.len(),
                tensions.0,
                tensions.1,
                form.min_stiffness
            ),
            rows: vec![Row {
                title: None,
                panels,
            }],
            panel: (420, 420),
        },
    )
}
