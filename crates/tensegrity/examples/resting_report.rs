//! Prints the passive equilibrium and the resting state (the figures in docs/physics.md):
//! `cargo run --release -p mfprc-tensegrity --example resting_report [robot.toml]`.

use mfprc_tensegrity::{Observation, Robot, RobotSpec, TouchCounter, passive_equilibrium};

fn main() {
    let spec = match std::env::args().nth(1) {
        Some(path) => RobotSpec::from_toml_str(&std::fs::read_to_string(path).unwrap()).unwrap(),
        None => RobotSpec::default(),
    };
    let eq = passive_equilibrium(&spec).unwrap();
    println!(
        "equilibrium: spacing/length {:?}",
        eq.strut_spacing.map(|s| s / spec.bars.length)
    );
    println!(
        "  cable length {:.6} m, tension {:.3} N, L = {:.6} m, residual {:.1e}, {} iterations",
        eq.cable_lengths[0], eq.cable_tension, eq.actuator_length, eq.residual, eq.iterations
    );
    let mut robot = Robot::resting(&spec).unwrap();
    let mut obs = Observation::default();
    robot.observe(&mut obs);
    let touching: Vec<usize> = (0..12).filter(|&n| obs.touch[n]).collect();
    let r = &obs.measurement.0;
    let (lo, hi) = r[..24]
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    let act = spec.actuators.nodes.map(|[i, j]| {
        (0..3)
            .map(|a| (obs.nodes[i][a] - obs.nodes[j][a]).powi(2))
            .sum::<f64>()
            .sqrt()
    });
    let lowest = obs.nodes.iter().map(|p| p[2]).fold(f64::MAX, f64::min);
    println!(
        "resting on face {}: com height {:.4} m, touching {touching:?}",
        spec.resting.face, obs.com[2]
    );
    println!(
        "  cable lengths {lo:.4}..{hi:.4} m, actuator lengths {:.4} {:.4} m, lowest node {lowest:.4} m",
        act[0], act[1]
    );
    println!(
        "  kinetic energy {:.2e} J, max |axial spin| {:.3} rad/s",
        robot.kinetic_energy(),
        obs.axial_spin.iter().fold(0.0f64, |m, s| m.max(s.abs()))
    );
    let start = obs.com;
    let mut touches = TouchCounter::default();
    for _ in 0..1000 {
        robot.step([1.0, 1.0]).unwrap();
        robot.observe(&mut obs);
        touches.add(&obs.touch);
    }
    let creep = ((obs.com[0] - start[0]).powi(2) + (obs.com[1] - start[1]).powi(2)).sqrt();
    println!(
        "  held at u = 1 for 10 s: creep {:.4} m, kinetic energy {:.2e} J, bottom face {:?}",
        creep,
        robot.kinetic_energy(),
        touches.bottom_face().map(|f| f.label())
    );
}
