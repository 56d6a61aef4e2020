//! Behaviour of the simulated robot: resting faces, determinism, snapshots, settling, faults.

use mfprc_tensegrity::{
    DivergenceReason, Face, Observation, Robot, RobotError, RobotSpec, TouchCounter,
};

/// A Lissajous drive like the paper's target A.
fn drive(t: u64) -> [f64; 2] {
    let s = t as f64 * 0.01;
    [
        0.2563 * (42.73 * s + 0.4945).sin() + 0.4467,
        0.2264 * (45.24 * s + 4.214).sin() + 0.6040,
    ]
}

fn bits(obs: &Observation) -> Vec<u64> {
    let mut out: Vec<u64> = obs.measurement.0.iter().map(|v| v.to_bits()).collect();
    out.extend(obs.com.iter().map(|v| v.to_bits()));
    out.extend(obs.nodes.iter().flatten().map(|v| v.to_bits()));
    out.extend(obs.touch.iter().map(|&t| u64::from(t)));
    out
}

fn run(robot: &mut Robot, steps: u64) -> Vec<Vec<u64>> {
    let mut obs = Observation::default();
    let mut trace = Vec::new();
    for _ in 0..steps {
        let t = robot.control_step();
        robot.observe(&mut obs);
        trace.push(bits(&obs));
        robot.step(drive(t)).unwrap();
    }
    trace
}

#[test]
fn resting_on_each_face_reports_that_face() {
    let spec = RobotSpec::default();
    let mut obs = Observation::default();
    for face in Face::all() {
        let mut robot = Robot::resting_on(&spec, face).unwrap();
        let mut touches = TouchCounter::default();
        for _ in 0..50 {
            robot.observe(&mut obs);
            touches.add(&obs.touch);
            robot.step([1.0, 1.0]).unwrap();
        }
        assert_eq!(
            touches.bottom_face(),
            Some(face),
            "rates {:?}",
            touches.rates()
        );
        assert!(
            robot.kinetic_energy() < 1e-3,
            "face {face}: {}",
            robot.kinetic_energy()
        );
    }
}

#[test]
fn same_inputs_give_bit_identical_runs() {
    let spec = RobotSpec::default();
    let mut a = Robot::resting(&spec).unwrap();
    let mut b = Robot::resting(&spec).unwrap();
    assert_eq!(run(&mut a, 300), run(&mut b, 300));
}

#[test]
fn snapshot_restore_continues_bit_identically() {
    let spec = RobotSpec::default();
    let mut uninterrupted = Robot::resting(&spec).unwrap();
    let head = run(&mut uninterrupted, 137);
    let snapshot = uninterrupted.snapshot();
    let tail = run(&mut uninterrupted, 300);

    let mut restored = Robot::restore(&snapshot).unwrap();
    assert_eq!(restored.control_step(), 137);
    assert_eq!(run(&mut restored, 300), tail);

    // A snapshot taken at the resting state replays the head too.
    let mut fresh = Robot::resting(&spec).unwrap();
    let mut replay = Robot::restore(&fresh.snapshot()).unwrap();
    assert_eq!(run(&mut replay, 137), head);
    assert_eq!(run(&mut fresh, 137), head);
}

#[test]
fn snapshot_survives_serde_and_rejects_garbage() {
    let spec = RobotSpec::default();
    let mut robot = Robot::resting(&spec).unwrap();
    run(&mut robot, 20);
    let json = serde_json::to_string(&robot.snapshot()).unwrap();
    let back: mfprc_tensegrity::RobotSnapshot = serde_json::from_str(&json).unwrap();
    let mut restored = Robot::restore(&back).unwrap();
    assert_eq!(run(&mut restored, 50), run(&mut robot, 50));
    let garbage = mfprc_tensegrity::RobotSnapshot { bytes: vec![7; 40] };
    assert!(matches!(
        Robot::restore(&garbage),
        Err(RobotError::Snapshot(_))
    ));
}

#[test]
fn dropped_passive_robot_settles() {
    let spec = RobotSpec::default();
    let face = Face::from_label(4).unwrap();
    let mut robot = Robot::placed(&spec, face, 0.05).unwrap();
    let start = robot.mechanical_energy();
    let mut peak_kinetic: f64 = 0.0;
    for _ in 0..100 {
        robot.step([1.0, 1.0]).unwrap();
        peak_kinetic = peak_kinetic.max(robot.kinetic_energy());
    }
    for _ in 0..400 {
        robot.step([1.0, 1.0]).unwrap();
    }
    let end = robot.mechanical_energy();
    assert!(
        peak_kinetic > 1.0,
        "the drop should move it: {peak_kinetic}"
    );
    assert!(end < start - 0.5, "energy should decay: {start} -> {end}");
    assert!(
        robot.kinetic_energy() < 1e-3 * peak_kinetic,
        "still moving: {} of peak {peak_kinetic}",
        robot.kinetic_energy()
    );
}

#[test]
fn absurd_and_non_finite_inputs_give_a_typed_divergence() {
    let spec = RobotSpec::default();
    let mut robot = Robot::resting(&spec).unwrap();
    run(&mut robot, 5);
    let err = robot.step([f64::NAN, 1.0]).unwrap_err();
    assert_eq!(err.control_step, 5);
    assert!(matches!(
        err.reason,
        DivergenceReason::NonFiniteInput { .. }
    ));

    let mut robot = Robot::resting(&spec).unwrap();
    let mut diverged = None;
    for t in 0..100 {
        if let Err(e) = robot.step([1e6, 1.0]) {
            diverged = Some((t, e));
            break;
        }
    }
    let (t, err) = diverged.expect("u = 1e6 must diverge");
    assert_eq!(err.control_step, t);
    assert!(!err.to_string().is_empty());
    let mut obs = Observation::default();
    robot.observe(&mut obs);
}

#[test]
fn live_stiffness_change_alters_the_dynamics() {
    let spec = RobotSpec::default();
    let mut base = Robot::resting(&spec).unwrap();
    let mut softer = Robot::resting(&spec).unwrap();
    softer.set_passive_stiffness(350.0);
    softer.set_actuator_stiffness(360.0);
    assert_eq!(softer.passive_stiffness(), 350.0);
    let (a, b) = (run(&mut base, 100), run(&mut softer, 100));
    assert_eq!(a[0], b[0], "same state before the first step");
    assert_ne!(a[99], b[99]);
    // The change is part of the snapshot.
    let restored = Robot::restore(&softer.snapshot()).unwrap();
    assert_eq!(restored.actuator_stiffness(), 360.0);
}

#[test]
fn measurement_is_cable_lengths_then_rates() {
    let spec = RobotSpec::default();
    let robot = Robot::resting(&spec).unwrap();
    let mut obs = Observation::default();
    robot.observe(&mut obs);
    for k in 0..24 {
        let [i, j] = mfprc_tensegrity::topology::CABLES[k];
        let d: f64 = (0..3)
            .map(|a| (obs.nodes[i][a] - obs.nodes[j][a]).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!((obs.measurement.0[k] - d).abs() < 1e-12);
        assert!(obs.measurement.0[k] > 0.4 && obs.measurement.0[k] < 0.7);
        assert!(obs.measurement.0[24 + k].abs() < 0.05, "at rest");
    }
    assert!(obs.com[2] > 0.2 && obs.com[2] < 0.45, "com {:?}", obs.com);
}

#[test]
fn contact_gating_changes_no_bit() {
    // The paper's drive from three faces, with kicks that throw bars at each other and at
    // the floor: with contact gating (the default) and without, every observation has the
    // same bits.
    let spec = RobotSpec::default();
    let mut bar_contacts = 0;
    for face in [19, 3, 10] {
        let mut traces = Vec::new();
        for gating in [true, false] {
            let mut robot = Robot::resting_on(&spec, Face::from_label(face).unwrap()).unwrap();
            if !gating {
                robot.set_contact_gating(false);
            }
            let mut trace = Vec::new();
            for k in 0..6u32 {
                let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
                let impulse = [2.5 * sign, 1.5, -1.0 - f64::from(k) * 0.3];
                robot
                    .apply_node_impulse((5 * k as usize + face as usize) % 12, impulse)
                    .unwrap();
                for _ in 0..150 {
                    trace.extend(run(&mut robot, 1));
                    if gating {
                        bar_contacts += robot.bar_bar_contacts();
                    }
                }
            }
            traces.push(trace);
        }
        assert_eq!(traces[0].len(), traces[1].len());
        for (k, (a, b)) in traces[0].iter().zip(&traces[1]).enumerate() {
            assert_eq!(a, b, "face {face}, control step {k}");
        }
    }
    assert!(bar_contacts > 0, "the kicks made no bar touch another");
}

/// FNV-1a over 64-bit words: a digest that stays the same across Rust versions.
fn fnv(words: impl IntoIterator<Item = u64>) -> u64 {
    words.into_iter().fold(0xcbf2_9ce4_8422_2325, |h, w| {
        w.to_le_bytes()
            .iter()
            .fold(h, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3))
    })
}

/// The six-bar's trajectory and snapshot keep their bits (the stored digests of existing runs
/// and the Table 2 reproduce CSVs rest on them): a refactoring of the physics that changes
/// one bit of 1 500 control steps from two faces, or of the snapshot's bytes, fails here.
#[test]
fn the_six_bars_trajectory_and_snapshot_keep_their_bits() {
    let spec = RobotSpec::default();
    let mut words = Vec::new();
    for label in [1, 12] {
        let mut robot = Robot::resting_on(&spec, Face::from_label(label).unwrap()).unwrap();
        words.extend(run(&mut robot, 1_500).into_iter().flatten());
        let snapshot = robot.snapshot().bytes;
        words.push(snapshot.len() as u64);
        words.extend(snapshot.iter().map(|&b| u64::from(b)));
    }
    let digest = fnv(words);
    assert_eq!(digest, 0x443c_db6d_45f8_bf1a, "digest {digest:#018x}");
}
