//! Any structure as a live robot (`StructureRobot`): the shipped prisms rest on their faces,
//! crawl under a drive, report typed divergences and refusals, continue bit-identically from
//! snapshots, and take their bars' states back exactly.

use mfprc_tensegrity::body_state::{BAR_TANGENT_DIM, deviation_into, displace};
use mfprc_tensegrity::structure::form_finding::{Form, FormFinding, find_form};
use mfprc_tensegrity::structure::{
    MemberDefaults, StructureRobot, StructureRobotError, StructureSpec, parse_robot_file,
};
use mfprc_tensegrity::{DivergenceReason, Face, Robot, RobotSnapshot, RobotSpec};

fn body(file: &str) -> (RobotSpec, StructureSpec, Form) {
    let path = format!("{}/../../robots/{file}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(path).unwrap();
    let (spec, structure) = parse_robot_file(&text).unwrap();
    let structure = structure.unwrap();
    let form = find_form(
        &structure,
        &MemberDefaults::of(&spec),
        &FormFinding::default(),
    )
    .unwrap();
    (spec, structure, form)
}

/// The paper's target A as a drive.
fn drive(t: u64) -> [f64; 2] {
    let s = t as f64 * 0.01;
    [
        0.2563 * (42.73 * s + 0.4945).sin() + 0.4467,
        0.2264 * (45.24 * s + 4.214).sin() + 0.6040,
    ]
}

/// Steps `a` and `b` alike over control steps `steps` and asserts they observe the same at
/// every one.
fn assert_twins(a: &mut StructureRobot, b: &mut StructureRobot, steps: std::ops::Range<u64>) {
    let (mut oa, mut ob) = (a.new_observation(), b.new_observation());
    for t in steps {
        a.step(&drive(t)).unwrap();
        b.step(&drive(t)).unwrap();
        a.observe(&mut oa);
        b.observe(&mut ob);
        assert_eq!(oa, ob, "control step {t}");
    }
}

/// Touch counts over `steps` control steps under `u(t)`.
fn touch_counts(robot: &mut StructureRobot, steps: u64, u: impl Fn(u64) -> [f64; 2]) -> Vec<u32> {
    let mut obs = robot.new_observation();
    let mut counts = vec![0u32; obs.touch.len()];
    for _ in 0..steps {
        let t = robot.control_step();
        robot.observe(&mut obs);
        for (c, &on) in counts.iter_mut().zip(&obs.touch) {
            *c += u32::from(on);
        }
        robot.step(&u(t)).unwrap();
    }
    counts
}

/// Every resting state lies on a face: the one asked for, or for the two fan halves of a
/// prism's square end (module `hull`), the other half of the same square.
#[test]
fn the_prisms_rest_on_their_faces() {
    for (file, faces, own) in [("prism3.toml", 8, 8), ("prism4.toml", 12, 10)] {
        let (spec, structure, form) = body(file);
        assert_eq!(form.faces.len(), faces, "{file}");
        let mut on_own_face = 0;
        for label in 1..=faces {
            let mut robot = StructureRobot::resting_on(&spec, &structure, &form, label).unwrap();
            let counts = touch_counts(&mut robot, 100, |_| [1.0, 1.0]);
            let rests = robot.bottom_face(&counts).expect("rests on a face");
            let (asked, got) = (form.faces[label - 1], form.faces[rests - 1]);
            let shared = asked.iter().filter(|n| got.contains(n)).count();
            assert!(shared >= 2, "{file}: face {label} rests on {rests}");
            on_own_face += usize::from(rests == label);
        }
        assert_eq!(on_own_face, own, "{file}");
    }
}

/// The 12-bar rests on its faces too (every fourth of its 44, for time): each resting state
/// names a face whose three nodes touch the floor (by the rule generalised to facets whose
/// touching nodes tie). The soft sphere (its softest motion 22.9 N/m) rolls off most faces it
/// is dropped on and settles on one of a few: docs/bodies.md counts them over all 44.
#[test]
fn the_twelve_bar_rests_on_its_faces() {
    let (spec, structure, form) = body("twelve-bar.toml");
    assert_eq!(form.faces.len(), 44);
    let mut on_own_face = 0;
    let mut settled = Vec::new();
    let every = std::env::var("MFPRC_TWELVE_BAR_EVERY").map_or(4, |v| v.parse().unwrap());
    let labels: Vec<usize> = (1..=44).step_by(every).collect();
    for &label in &labels {
        let mut robot = StructureRobot::resting_on(&spec, &structure, &form, label).unwrap();
        let counts = touch_counts(&mut robot, 100, |_| [1.0, 1.0]);
        let rests = robot.bottom_face(&counts).expect("rests on a face");
        let got = form.faces[rests - 1];
        assert!(got.iter().all(|&n| counts[n] > 0), "face {label}: {got:?}");
        let asked = form.faces[label - 1];
        let same_facet = coplanar(&form.nodes, asked, got);
        eprintln!("twelve-bar face {label}: rests on {rests}, same facet {same_facet}");
        on_own_face += usize::from(same_facet);
        settled.push(rests);
    }
    settled.sort_unstable();
    settled.dedup();
    eprintln!(
        "twelve-bar: {on_own_face} of {} on their own facet; resting faces {settled:?}",
        labels.len()
    );
    assert!(on_own_face >= 3, "{on_own_face}");
    assert!(settled.len() >= 3, "{settled:?}");
}

/// Whether the triangles `a` and `b` of the form lie in one plane (one hull facet).
fn coplanar(nodes: &[[f64; 3]], a: [usize; 3], b: [usize; 3]) -> bool {
    let sub = |p: [f64; 3], q: [f64; 3]| [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
    let (p0, p1, p2) = (nodes[a[0]], nodes[a[1]], nodes[a[2]]);
    let (u, v) = (sub(p1, p0), sub(p2, p0));
    let n = [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ];
    let norm = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    b.iter().all(|&k| {
        let d = sub(nodes[k], p0);
        ((d[0] * n[0] + d[1] * n[1] + d[2] * n[2]) / norm).abs() < 1e-6
    })
}

/// Target A crawls the triangular prism over a metre in 30 s from face 1, where it turns
/// over to face 6; every structure here survives the drive from every face.
#[test]
fn a_drive_moves_the_prisms_without_diverging() {
    let (spec, structure, form) = body("prism3.toml");
    let mut robot = StructureRobot::resting_on(&spec, &structure, &form, 1).unwrap();
    let mut obs = robot.new_observation();
    robot.observe(&mut obs);
    let start = obs.com;
    let counts = touch_counts(&mut robot, 3_000, drive);
    robot.observe(&mut obs);
    let moved = ((obs.com[0] - start[0]).powi(2) + (obs.com[1] - start[1]).powi(2)).sqrt();
    assert!(moved > 1.0, "moved {moved} m");
    assert_eq!(robot.bottom_face(&counts), Some(6));
    let (spec, structure, form) = body("prism4.toml");
    for label in [2, 9] {
        let mut robot = StructureRobot::resting_on(&spec, &structure, &form, label).unwrap();
        touch_counts(&mut robot, 1_500, drive);
    }
}

/// The measurement is every cable's length then rate, and the observation is sized by the
/// structure.
#[test]
fn the_reservoir_is_every_cables_length_and_rate() {
    let (spec, structure, form) = body("prism4.toml");
    let mut robot = StructureRobot::resting_on(&spec, &structure, &form, 1).unwrap();
    assert_eq!(robot.measurement_dim(), 2 * structure.cables.len());
    assert_eq!(robot.motor_count(), 2);
    robot.step(&[0.8, 1.1]).unwrap();
    let mut obs = robot.new_observation();
    robot.observe(&mut obs);
    assert_eq!(obs.touch.len(), 8);
    for (k, c) in structure.cables.iter().enumerate() {
        let [i, j] = c.nodes;
        let d: f64 = (0..3)
            .map(|a| (obs.nodes[j][a] - obs.nodes[i][a]).powi(2))
            .sum();
        assert!((obs.measurement[k] - d.sqrt()).abs() < 1e-12, "cable {k}");
    }
    let rates = &obs.measurement[structure.cables.len()..];
    assert!(rates.iter().any(|r| r.abs() > 1e-6), "a cable moves");
}

#[test]
fn snapshots_continue_bit_identically_and_garbage_is_refused() {
    let (spec, structure, form) = body("prism3.toml");
    let mut robot = StructureRobot::resting_on(&spec, &structure, &form, 3).unwrap();
    touch_counts(&mut robot, 200, drive);
    let snapshot = robot.snapshot();
    let mut restored = StructureRobot::restore(&snapshot).unwrap();
    assert_eq!(restored.control_step(), 200);
    assert_twins(&mut robot, &mut restored, 200..600);
    for bytes in [
        vec![],
        vec![7; 40],
        snapshot.bytes[..snapshot.bytes.len() / 2].to_vec(),
    ] {
        let err = StructureRobot::restore(&RobotSnapshot { bytes }).unwrap_err();
        assert!(matches!(err, StructureRobotError::Snapshot(_)), "{err}");
    }
    // A six-bar's snapshot is not a structure's.
    let six_bar = Robot::placed(&RobotSpec::default(), Face::from_label(1).unwrap(), 0.05);
    assert!(StructureRobot::restore(&six_bar.unwrap().snapshot()).is_err());
}

/// A structure's bars read and set back (what its Lyapunov copies do): setting the state it
/// has changes nothing, and a displaced copy starts at the tangent, to rapier's f32 rounding.
#[test]
fn a_structures_bar_states_set_back_change_nothing_and_displace_exactly() {
    let (spec, structure, form) = body("prism4.toml");
    let mut robot = StructureRobot::resting_on(&spec, &structure, &form, 2).unwrap();
    touch_counts(&mut robot, 150, drive);
    let mut copy = StructureRobot::restore(&robot.snapshot()).unwrap();
    let bars = copy.bar_states();
    assert_eq!(bars.len(), 4);
    copy.set_bar_states(&bars);
    assert_eq!(copy.bar_states(), bars);
    assert_twins(&mut robot, &mut copy, 150..350);
    let here = robot.bar_states();
    let t: Vec<f64> = (0..here.len() * BAR_TANGENT_DIM)
        .map(|i| 1e-3 * (i as f64 * 0.61).cos())
        .collect();
    let mut moved = here.clone();
    displace(&mut moved, &t);
    let mut displaced = StructureRobot::restore(&robot.snapshot()).unwrap();
    displaced.set_bar_states(&moved);
    let mut d = vec![0.0; t.len()];
    deviation_into(&here, &displaced.bar_states(), &mut d);
    for (x, y) in d.iter().zip(&t) {
        assert!((x - y).abs() < 1e-5, "{x} vs {y}");
    }
    // The sensors see the displaced body.
    let (mut a, mut b) = (robot.new_observation(), displaced.new_observation());
    robot.observe(&mut a);
    displaced.observe(&mut b);
    assert_ne!(a.measurement, b.measurement);
}

#[test]
fn bad_faces_commands_and_forms_are_refused_with_reasons() {
    let (spec, structure, form) = body("prism3.toml");
    for label in [0, 9] {
        let err = StructureRobot::resting_on(&spec, &structure, &form, label).unwrap_err();
        assert_eq!(
            err.to_string(),
            format!("face {label} is not one of the structure's faces 1..=8")
        );
    }
    let mut robot = StructureRobot::resting_on(&spec, &structure, &form, 1).unwrap();
    let err = robot.step(&[1.0, f64::NAN]).unwrap_err();
    assert!(matches!(
        err.reason,
        DivergenceReason::NonFiniteMotor { motor: 1, .. }
    ));
    assert!(
        err.to_string().contains("non-finite motor command u2"),
        "{err}"
    );
    let mut other = form.clone();
    other.nodes.pop();
    let err = StructureRobot::resting_on(&spec, &structure, &other, 1).unwrap_err();
    assert!(
        err.to_string().contains("5 node positions for 6 nodes"),
        "{err}"
    );
}
