//! The bars' poses and velocities read and set back: setting the state a robot has changes
//! nothing (the run continues bit for bit), `deviation` and `displaced` are inverse to each
//! other, and a robot set to another's state continues like it.

use mfprc_tensegrity::{BodyState, Observation, Robot, RobotSpec, TANGENT_DIM, Tangent};

fn drive(t: u64) -> [f64; 2] {
    let s = t as f64 * 0.01;
    [
        0.2563 * (42.73 * s + 0.4945).sin() + 0.4467,
        0.2264 * (45.24 * s + 4.214).sin() + 0.6040,
    ]
}

fn run(robot: &mut Robot, steps: u64) -> Vec<u64> {
    let mut obs = Observation::default();
    let mut out = Vec::new();
    for _ in 0..steps {
        let t = robot.control_step();
        robot.step(drive(t)).unwrap();
        robot.observe(&mut obs);
        out.extend(obs.measurement.0.iter().map(|v| v.to_bits()));
    }
    out
}

fn driven(steps: u64) -> Robot {
    let mut robot = Robot::resting(&RobotSpec::default()).unwrap();
    run(&mut robot, steps);
    robot
}

#[test]
fn setting_the_state_a_robot_has_changes_nothing() {
    let mut a = driven(200);
    let mut b = Robot::restore(&a.snapshot()).unwrap();
    let state = b.body_state();
    b.set_body_state(&state);
    assert_eq!(b.body_state(), state);
    assert_eq!(run(&mut a, 300), run(&mut b, 300));
}

#[test]
fn deviation_and_displaced_are_inverse() {
    let a = driven(150).body_state();
    let b = driven(180).body_state();
    let d = a.deviation(&b);
    let back = a.displaced(&d);
    for (x, y) in back.bars.iter().zip(&b.bars) {
        for i in 0..3 {
            assert!((x.translation[i] - y.translation[i]).abs() < 1e-12);
            assert!((x.linvel[i] - y.linvel[i]).abs() < 1e-12);
            assert!((x.angvel[i] - y.angvel[i]).abs() < 1e-12);
        }
        // The same rotation (a quaternion or its negative; rapier's are unit to f32 only).
        let norm = |q: &[f64; 4]| q.iter().map(|c| c * c).sum::<f64>().sqrt();
        let dot: f64 = (0..4).map(|i| x.rotation[i] * y.rotation[i]).sum();
        let cos = dot.abs() / (norm(&x.rotation) * norm(&y.rotation));
        assert!((cos - 1.0).abs() < 1e-12, "{cos}");
    }
    assert!(a.deviation(&a).iter().all(|&v| v == 0.0));
    // A small tangent comes back as itself.
    let mut t: Tangent = [0.0; TANGENT_DIM];
    for (i, v) in t.iter_mut().enumerate() {
        *v = 1e-4 * ((i as f64 * 0.37).sin());
    }
    let round = a.deviation(&a.displaced(&t));
    for (x, y) in round.iter().zip(&t) {
        assert!((x - y).abs() < 1e-12, "{x} vs {y}");
    }
}

#[test]
fn poses_alone_do_not_make_a_twin_but_a_displaced_snapshot_does() {
    let mut reference = driven(250);
    let mut copy = Robot::restore(&reference.snapshot()).unwrap();
    // Push the copy off, then set it back onto the reference's poses and velocities.
    copy.apply_node_impulse(3, [0.5, 0.0, 0.0]).unwrap();
    run(&mut copy, 20);
    run(&mut reference, 20);
    let state: BodyState = reference.body_state();
    assert_ne!(copy.body_state(), state);
    copy.set_body_state(&state);
    assert_eq!(copy.body_state(), state);
    let gap = |a: &Robot, b: &Robot| {
        let d = a.body_state().deviation(&b.body_state());
        d.iter().map(|v| v * v).sum::<f64>().sqrt()
    };
    // Its own contact state (rapier's warm starts) still differs: one step apart already.
    let mut twin = Robot::restore(&reference.snapshot()).unwrap();
    run(&mut copy, 1);
    run(&mut twin, 1);
    run(&mut reference, 1);
    assert!(gap(&copy, &reference) > 1e-6, "{}", gap(&copy, &reference));
    assert_eq!(gap(&twin, &reference), 0.0);
    // The reference's snapshot displaced starts at the tangent (to rapier's f32 rounding).
    let body = reference.body_state();
    let mut t: Tangent = [0.0; TANGENT_DIM];
    for (i, v) in t.iter_mut().enumerate() {
        *v = 1e-3 * (i as f64 * 0.61).cos();
    }
    let mut displaced = Robot::restore(&reference.snapshot()).unwrap();
    displaced.set_body_state(&body.displaced(&t));
    let d = body.deviation(&displaced.body_state());
    for (x, y) in d.iter().zip(&t) {
        assert!((x - y).abs() < 1e-5, "{x} vs {y}");
    }
}
