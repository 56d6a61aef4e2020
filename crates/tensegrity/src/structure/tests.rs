//! The structure model against the six-bar it generalises, the literature's prism, and bad
//! robot files (each refused with its field named).

use super::form_finding::{FormError, FormFinding, find_form};
use super::hull::hull_faces;
use super::*;
use crate::topology::FACES;
use crate::{RobotSpec, passive_equilibrium};

fn defaults() -> MemberDefaults {
    MemberDefaults::of(&RobotSpec::default())
}

/// The triangular tensegrity prism: bar b has its bottom end 2b and top end 2b + 1; two
/// triangles of cables and three side cables, each bottom node to the next bar's top.
fn prism() -> StructureSpec {
    let toml = r#"
        bars = [{ nodes = [0, 1] }, { nodes = [2, 3] }, { nodes = [4, 5] }]
        cables = [
            { nodes = [0, 2] }, { nodes = [2, 4] }, { nodes = [4, 0] },
            { nodes = [1, 3] }, { nodes = [3, 5] }, { nodes = [5, 1] },
            { nodes = [0, 3] }, { nodes = [2, 5] }, { nodes = [4, 1] },
        ]
        actuators = [{ nodes = [0, 5] }, { nodes = [2, 1] }]
    "#;
    toml::from_str(toml).expect("the prism parses")
}

#[test]
fn the_six_bar_as_data_is_valid_and_its_hull_is_the_paper_faces() {
    let spec = RobotSpec::default();
    let six = StructureSpec::six_bar(spec.actuators.nodes);
    six.validate(&defaults()).unwrap();
    // The hull of Jessen's form, as the robot computes it, has exactly the 20 labelled faces.
    let eq = passive_equilibrium(&spec).unwrap();
    assert_eq!(hull_faces(&eq.nodes), FACES.to_vec());
}

#[test]
fn form_finding_finds_the_six_bars_equilibrium() {
    let spec = RobotSpec::default();
    let six = StructureSpec::six_bar(spec.actuators.nodes);
    let form = find_form(&six, &defaults(), &FormFinding::default()).unwrap();
    let eq = passive_equilibrium(&spec).unwrap();
    for (found, known) in form.cable_lengths.iter().zip(&eq.cable_lengths) {
        assert!((found - known).abs() < 1e-6, "{found} vs {known}");
    }
    for (found, known) in form.actuator_lengths.iter().zip(&eq.actuator_lengths) {
        assert!((found - known).abs() < 1e-6, "{found} vs {known}");
    }
    assert_eq!(form.faces, FACES.to_vec());
    assert!(form.cable_tensions.iter().all(|&t| t > 0.0));
    assert!(form.bar_compressions.iter().all(|&c| c > 0.0));
    assert!(form.min_stiffness > 0.0);
}

#[test]
fn form_finding_finds_a_stable_twisted_prism() {
    let prism = prism();
    prism.validate(&defaults()).unwrap();
    let form = find_form(&prism, &defaults(), &FormFinding::default()).unwrap();
    // The twisted prism's hull: 2 triangles and 6 side triangles.
    assert_eq!(form.faces.len(), 8, "{:?}", form.faces);
    assert!(form.faces.contains(&[0, 2, 4]) && form.faces.contains(&[1, 3, 5]));
    assert!(form.cable_tensions.iter().all(|&t| t > 0.0));
    assert!(form.min_stiffness > 0.0);
    // The same spec gives the same bits.
    assert_eq!(
        find_form(&prism, &defaults(), &FormFinding::default()).unwrap(),
        form
    );
}

#[test]
fn form_finding_finds_a_stable_four_bar_prism() {
    // Two squares of cables and four side cables, each bottom node to the next bar's top.
    let mut cables = Vec::new();
    for b in 0..4 {
        let next = (b + 1) % 4;
        for nodes in [
            [2 * b, 2 * next],
            [2 * b + 1, 2 * next + 1],
            [2 * b, 2 * next + 1],
        ] {
            cables.push(CableMember {
                nodes,
                stiffness: None,
                damping: None,
                rest_length: None,
            });
        }
    }
    let four = StructureSpec {
        nodes: None,
        bars: (0..4)
            .map(|b| BarMember {
                nodes: [2 * b, 2 * b + 1],
                length: None,
                radius: None,
                density: None,
            })
            .collect(),
        cables,
        actuators: vec![ActuatorMember {
            nodes: [0, 5],
            stiffness: None,
            damping: None,
        }],
    };
    four.validate(&defaults()).unwrap();
    let form = find_form(&four, &defaults(), &FormFinding::default()).unwrap();
    assert!(form.min_stiffness > 0.0);
    // Two square ends, each split in two, and eight side triangles.
    assert_eq!(form.faces.len(), 12, "{:?}", form.faces);
}

#[test]
fn a_prism_without_its_side_cables_is_refused() {
    // Without the side cables every node keeps only its two triangle cables: validation
    // refuses it before any form-finding.
    let mut prism = prism();
    prism.cables.truncate(6);
    let e = prism.validate(&defaults()).unwrap_err();
    assert_eq!(e.field, "structure.cables");
    assert!(e.reason.contains("node 0 with 2 cables"), "{e}");
}

#[test]
fn cables_that_cannot_hold_a_prestress_are_refused() {
    // Rest lengths longer than any length the bars allow: every equilibrium is slack.
    let mut prism = prism();
    for c in &mut prism.cables {
        c.rest_length = Some(5.0);
    }
    prism.validate(&defaults()).unwrap();
    let settings = FormFinding {
        starts: 2,
        ..FormFinding::default()
    };
    let e = find_form(&prism, &defaults(), &settings).unwrap_err();
    assert!(matches!(e, FormError::Slack { .. }), "{e}");
    assert!(
        e.to_string()
            .starts_with("the cables cannot hold a prestress: structure.cables["),
        "{e}"
    );
}

#[test]
fn two_prisms_not_joined_are_a_mechanism() {
    // Each prism is stable; nothing holds one against the other: 6 free relative motions.
    let one = prism();
    let mut two = prism();
    let shift = |[i, j]: [usize; 2]| [i + 6, j + 6];
    two.bars.extend(one.bars.iter().map(|b| BarMember {
        nodes: shift(b.nodes),
        ..b.clone()
    }));
    two.cables.extend(one.cables.iter().map(|c| CableMember {
        nodes: shift(c.nodes),
        ..c.clone()
    }));
    two.validate(&defaults()).unwrap();
    let e = find_form(&two, &defaults(), &FormFinding::default()).unwrap_err();
    assert_eq!(e, FormError::Mechanism { modes: 6 }, "{e}");
    assert!(
        e.to_string().contains("6 motion(s) without stiffness"),
        "{e}"
    );
}

/// A spec edited by `edit` is refused naming `field`, with `says` in the reason.
fn refused(edit: impl FnOnce(&mut StructureSpec), field: &str, says: &str) {
    let mut spec = prism();
    edit(&mut spec);
    let e = spec.validate(&defaults()).expect_err(field);
    assert_eq!(e.field, field, "{e}");
    assert!(e.reason.contains(says), "{e}");
    assert!(e.to_string().starts_with("invalid robot spec: `"), "{e}");
}

#[test]
fn bad_structures_are_refused_with_the_field_named() {
    refused(|s| s.bars.truncate(2), "structure.bars", "needs at least 3");
    refused(
        |s| {
            s.bars = (0..1000)
                .map(|b| BarMember {
                    nodes: [2 * b, 2 * b + 1],
                    length: None,
                    radius: None,
                    density: None,
                })
                .collect()
        },
        "structure.bars",
        "at most 32",
    );
    refused(
        |s| s.bars[1].nodes = [2, 2],
        "structure.bars[1].nodes",
        "to itself",
    );
    refused(
        |s| s.bars[2].nodes = [4, 9],
        "structure.bars[2].nodes",
        "names node 9",
    );
    refused(
        |s| s.bars[2].nodes = [4, 1],
        "structure.bars[2].nodes",
        "already an end of structure.bars[0]",
    );
    refused(
        |s| s.bars[0].length = Some(0.0),
        "structure.bars[0].length",
        "> 0",
    );
    refused(
        |s| s.bars[0].length = Some(-1.0),
        "structure.bars[0].length",
        "> 0",
    );
    refused(
        |s| s.bars[1].length = Some(f64::NAN),
        "structure.bars[1].length",
        "finite",
    );
    refused(
        |s| s.bars[1].radius = Some(f64::INFINITY),
        "structure.bars[1].radius",
        "finite",
    );
    refused(
        |s| s.bars[1].radius = Some(0.5),
        "structure.bars[1].radius",
        "less than half",
    );
    refused(
        |s| s.bars[2].density = Some(0.0),
        "structure.bars[2].density",
        "> 0",
    );
    refused(|s| s.cables.clear(), "structure.cables", "is empty");
    refused(
        |s| s.cables[3].nodes = [3, 3],
        "structure.cables[3].nodes",
        "to itself",
    );
    refused(
        |s| s.cables[4].nodes = [3, 12],
        "structure.cables[4].nodes",
        "names node 12",
    );
    refused(
        |s| s.cables[5].nodes = [4, 5],
        "structure.cables[5].nodes",
        "the ends of structure.bars[2]",
    );
    refused(
        |s| s.cables[5].nodes = [2, 0],
        "structure.cables[5].nodes",
        "as structure.cables[0] already does",
    );
    refused(
        |s| s.cables[0].stiffness = Some(-375.0),
        "structure.cables[0].stiffness",
        ">= 0",
    );
    refused(
        |s| s.cables[0].damping = Some(f64::NAN),
        "structure.cables[0].damping",
        "finite",
    );
    refused(
        |s| s.cables[8].rest_length = Some(0.0),
        "structure.cables[8].rest_length",
        "> 0",
    );
    refused(
        |s| s.actuators.clear(),
        "structure.actuators",
        "at least one",
    );
    refused(
        |s| s.actuators[0].nodes = [2, 3],
        "structure.actuators[0].nodes",
        "an actuator cannot run along a bar",
    );
    refused(
        |s| s.actuators[1].nodes = [0, 3],
        "structure.actuators[1].nodes",
        "as structure.cables[6] already does",
    );
    refused(
        |s| s.actuators[1].stiffness = Some(f64::NEG_INFINITY),
        "structure.actuators[1].stiffness",
        "finite",
    );
    refused(
        |s| s.actuators = vec![s.actuators[0].clone(); 9],
        "structure.actuators",
        "at most 8",
    );
    refused(
        |s| s.nodes = Some(vec![[0.0; 3]; 5]),
        "structure.nodes",
        "5 coordinates for 6 nodes",
    );
    refused(
        |s| {
            let mut nodes: Vec<[f64; 3]> = (0..6).map(|n| [n as f64, 0.5, 0.0]).collect();
            nodes[4][2] = f64::NAN;
            s.nodes = Some(nodes);
        },
        "structure.nodes[4]",
        "finite",
    );
    refused(
        |s| s.nodes = Some(vec![[0.0; 3]; 6]),
        "structure.nodes[1]",
        "same place as structure.nodes[0]",
    );
    refused(
        |s| {
            s.nodes = Some((0..6).map(|n| [n as f64, 0.0, 0.0]).collect());
            s.bars[0].length = Some(2.0);
        },
        "structure.bars[0].length",
        "its nodes are 1 m apart",
    );
}

#[test]
fn a_bar_with_a_missing_node_is_a_parse_error_naming_it() {
    let e = toml::from_str::<StructureSpec>(
        "bars = [{ nodes = [0] }]\ncables = [{ nodes = [0, 1] }]\n",
    )
    .unwrap_err();
    assert!(e.to_string().contains("nodes"), "{e}");
    let e =
        toml::from_str::<StructureSpec>("bars = [{ nodes = [0, 1], lenght = 0.5 }]\ncables = []\n")
            .unwrap_err();
    assert!(e.to_string().contains("unknown field `lenght`"), "{e}");
}

#[test]
fn the_shipped_structures_read_and_find_their_forms() {
    for (text, bars, faces) in [
        (include_str!("../../../../robots/prism3.toml"), 3, 8),
        (include_str!("../../../../robots/prism4.toml"), 4, 12),
    ] {
        let (spec, structure) = parse_robot_file(text).unwrap();
        let structure = structure.expect("a [structure]");
        assert_eq!(structure.bars.len(), bars);
        assert!(has_structure(text));
        let form = find_form(
            &structure,
            &MemberDefaults::of(&spec),
            &FormFinding::default(),
        )
        .unwrap();
        assert_eq!(form.faces.len(), faces);
    }
    // A file without one reads as the robot spec it is.
    let default = include_str!("../../../../robots/default.toml");
    let (spec, structure) = parse_robot_file(default).unwrap();
    assert!(structure.is_none() && !has_structure(default));
    assert_eq!(spec, RobotSpec::default());
}

#[test]
fn a_robot_files_structure_errors_name_the_field() {
    let base = include_str!("../../../../robots/prism3.toml");
    let bad = base.replace(
        "{ nodes = [4, 1] },   # sides",
        "{ nodes = [4, 5] },   # sides",
    );
    let e = parse_robot_file(&bad).unwrap_err().to_string();
    assert!(
        e.contains("`structure.cables[8].nodes`") && e.contains("structure.bars[2]"),
        "{e}"
    );
    let bad = base.replace("\n[structure]\n", "\n[structure]\nnodez = []\n");
    let e = parse_robot_file(&bad).unwrap_err().to_string();
    assert!(
        e.contains("`structure`") && e.contains("unknown field `nodez`"),
        "{e}"
    );
    let bad = base.replace("stiffness = 375.0", "stiffness = -1.0");
    let e = parse_robot_file(&bad).unwrap_err().to_string();
    assert!(e.contains("passive.stiffness"), "{e}");
}

/// The angle each bar turns about the prism's axis from its bottom end to its top end, deg.
fn bar_rotations(nodes: &[[f64; 3]], n: usize) -> Vec<f64> {
    use crate::relaxation::{cross, dot, norm, sub};
    let mean = |ends: usize| {
        let mut m = [0.0; 3];
        for b in 0..n {
            for k in 0..3 {
                m[k] += nodes[2 * b + ends][k] / n as f64;
            }
        }
        m
    };
    let (bottom, top) = (mean(0), mean(1));
    let axis = sub(top, bottom).map(|v| v / norm(sub(top, bottom)));
    let flat = |p: [f64; 3], c: [f64; 3]| {
        let v = sub(p, c);
        let along = dot(v, axis);
        [0, 1, 2].map(|k| v[k] - along * axis[k])
    };
    let u = flat(nodes[0], bottom).map(|v| v / norm(flat(nodes[0], bottom)));
    let w = cross(axis, u);
    let angle = |v: [f64; 3]| dot(v, w).atan2(dot(v, u)).to_degrees();
    (0..n)
        .map(|b| {
            (angle(flat(nodes[2 * b + 1], top)) - angle(flat(nodes[2 * b], bottom)))
                .rem_euclid(360.0)
        })
        .collect()
}

#[test]
fn the_prisms_twist_by_the_analytic_angle() {
    // A regular n-bar prism is in stable equilibrium when each bar turns by 90 + 180 / n
    // degrees about the axis (Tibert and Pellegrino, "Review of form-finding methods for
    // tensegrity structures", Int. J. Space Structures 18(4), 2003).
    for (text, n) in [
        (include_str!("../../../../robots/prism3.toml"), 3),
        (include_str!("../../../../robots/prism4.toml"), 4),
    ] {
        let (spec, structure) = parse_robot_file(text).unwrap();
        let form = find_form(
            &structure.unwrap(),
            &MemberDefaults::of(&spec),
            &FormFinding::default(),
        )
        .unwrap();
        for r in bar_rotations(&form.nodes, n) {
            let expected = 90.0 + 180.0 / n as f64;
            assert!((r - expected).abs() < 1e-6, "{n} bars: {r} vs {expected}");
        }
    }
}
