//! One body type over every robot file: a `Body` built by `BodyModel` steps and observes the
//! six-bar bit for bit as `Robot` does and a structure as `StructureRobot` does, its snapshot
//! bytes are the engine's own, and faces, sizes and refusals come from the one model.

use mfprc_tensegrity::structure::{StructureRobot, parse_robot_file};
use mfprc_tensegrity::{
    Body, BodyError, BodyFaces, BodyModel, Observation, Robot, RobotSpec, STRUCTURE_RESTING_FACE,
};

fn model(file: &str) -> BodyModel {
    let path = format!("{}/../../robots/{file}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(path).unwrap();
    let (spec, structure) = parse_robot_file(&text).unwrap();
    BodyModel::new(&spec, structure.as_ref()).unwrap()
}

/// The paper's target A as a drive.
fn drive(t: u64) -> [f64; 2] {
    let s = t as f64 * 0.01;
    [
        0.2563 * (42.73 * s + 0.4945).sin() + 0.4467,
        0.2264 * (45.24 * s + 4.214).sin() + 0.6040,
    ]
}

#[test]
fn the_six_bar_through_body_is_robot_bit_for_bit() {
    let spec = RobotSpec::default();
    let model = BodyModel::six_bar(&spec);
    assert_eq!(model, self::model("default.toml"));
    assert_eq!(
        (
            model.node_count(),
            model.bar_count(),
            model.measurement_dim()
        ),
        (12, 6, 48)
    );
    assert_eq!((model.face_count(), model.motor_count()), (20, 2));
    assert_eq!(model.faces(), BodyFaces::SixBar);
    let mut body = model.resting().unwrap();
    let mut robot = Robot::resting(&spec).unwrap();
    assert_eq!(body.snapshot(), robot.snapshot(), "the same snapshot bytes");
    let mut seen = model.new_observation();
    let mut expected = Observation::default();
    for t in 0..300 {
        body.observe(&mut seen);
        robot.observe(&mut expected);
        assert_eq!(
            seen.measurement,
            expected.measurement.0.to_vec(),
            "step {t}"
        );
        assert_eq!(seen.touch, expected.touch.to_vec(), "step {t}");
        assert_eq!(seen.com, expected.com, "step {t}");
        assert_eq!(seen.nodes, expected.nodes.to_vec(), "step {t}");
        body.step(&drive(t)).unwrap();
        robot.step(drive(t)).unwrap();
    }
    assert_eq!(body.snapshot(), robot.snapshot());
    assert_eq!(body.physics_steps(), robot.physics_steps());
    assert!(body.as_six_bar().is_some());
    // A copy continues as the original does.
    let mut copy = body.copied().unwrap();
    body.step(&drive(300)).unwrap();
    copy.step(&drive(300)).unwrap();
    assert_eq!(body.snapshot(), copy.snapshot());
}

#[test]
fn a_structure_through_body_is_structure_robot_bit_for_bit() {
    for file in ["prism4.toml", "twelve-bar.toml"] {
        let model = model(file);
        let (spec, structure, form) = (
            model.spec().clone(),
            model.structure().unwrap().clone(),
            model.form().unwrap().clone(),
        );
        assert_eq!(model.measurement_dim(), 2 * structure.cables.len());
        assert_eq!(model.face_count(), form.faces.len());
        let mut body = model.resting().unwrap();
        let mut robot = StructureRobot::resting_on(
            &spec,
            &structure,
            &form,
            usize::from(STRUCTURE_RESTING_FACE),
        )
        .unwrap();
        assert_eq!(body.snapshot(), robot.snapshot(), "{file}");
        let (mut seen, mut expected) = (model.new_observation(), robot.new_observation());
        for t in 0..200 {
            body.observe(&mut seen);
            robot.observe(&mut expected);
            assert_eq!(seen, expected, "{file} step {t}");
            body.step(&drive(t)).unwrap();
            robot.step(&drive(t)).unwrap();
        }
        assert!(body.as_six_bar().is_none());
        // A snapshot restores through the model and through the robot file's check.
        let snapshot = body.snapshot();
        let restored = model.restore(&snapshot).unwrap();
        assert_eq!(restored.snapshot(), snapshot);
        let (again, _) = BodyModel::restoring(&spec, Some(&structure), &snapshot).unwrap();
        assert_eq!(again.form(), model.form());
        // ...but not as the six-bar's.
        assert!(matches!(
            BodyModel::restoring(&spec, None, &snapshot),
            Err(BodyError::SixBar(_))
        ));
    }
}

#[test]
fn faces_are_checked_against_the_body() {
    let six_bar = BodyModel::six_bar(&RobotSpec::default());
    let prism = model("prism4.toml");
    assert!(six_bar.check_face(20).is_ok());
    let message = six_bar.check_face(21).unwrap_err().to_string();
    assert!(
        message.contains("21") && message.contains("20"),
        "{message}"
    );
    assert!(six_bar.check_face(0).is_err());
    let faces = prism.face_count();
    assert!(prism.resting_on(faces as u8).is_ok());
    assert!(matches!(
        prism.resting_on(faces as u8 + 1),
        Err(BodyError::Face { .. })
    ));
    // The six-bar's snapshot is not a structure's.
    let snapshot = Body::of_six_bar(Robot::resting(six_bar.spec()).unwrap()).snapshot();
    assert!(prism.restore(&snapshot).is_err());
}

#[test]
fn faces_are_named_by_their_nodes_on_either_body() {
    let six_bar = BodyModel::six_bar(&RobotSpec::default()).faces();
    for label in 1..=20u8 {
        let face = mfprc_tensegrity::Face::from_label(label).unwrap();
        assert_eq!(six_bar.corners(label), Some(face.nodes()));
        let text = six_bar.describe(label);
        assert!(
            text.starts_with(&face.to_string())
                && (text.ends_with("(three cables)")
                    || text.ends_with("(two cables and a virtual edge)")),
            "{text}"
        );
    }
    assert_eq!(six_bar.corners(0), None);
    assert_eq!(six_bar.corners(21), None);

    let prism = model("prism4.toml").faces();
    let BodyFaces::Structure(hull) = &prism else {
        panic!("a structure's faces are its hull's");
    };
    let [a, b, c] = hull[0];
    assert_eq!(prism.corners(1), Some(hull[0]));
    assert_eq!(
        prism.describe(1),
        format!("1 of {} (nodes {a}, {b}, {c})", hull.len())
    );
    assert_eq!(prism.corners(hull.len() as u8 + 1), None);
    assert_eq!(prism.corners(0), None);
}
