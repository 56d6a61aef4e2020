//! Development probe: settle, report the resting state, drive with target A briefly.
use mfprc_tensegrity::*;
use std::time::Instant;

fn main() {
    let spec = match std::env::var("PROBE_TOML") {
        Ok(t) => RobotSpec::from_toml_str(&t).unwrap(),
        Err(_) => RobotSpec::default(),
    };
    let t0 = Instant::now();
    let mut robot = Robot::resting(&spec).unwrap();
    println!("settle {:?}", t0.elapsed());
    let mut obs = Observation::default();
    robot.observe(&mut obs);
    println!(
        "com {:?} ke {:e} touch {:?}",
        obs.com,
        robot.kinetic_energy(),
        obs.touch
    );
    println!("spin {:?}", obs.axial_spin);
    // hold u = 1 for 2 s and see creep
    let c0 = obs.com;
    let mut counter = TouchCounter::default();
    for _ in 0..200 {
        robot.step([1.0, 1.0]).unwrap();
        robot.observe(&mut obs);
        counter.add(&obs.touch);
    }
    println!(
        "after 2 s hold: creep {:?} ke {:e} face {:?} spin {:?}",
        [obs.com[0] - c0[0], obs.com[1] - c0[1]],
        robot.kinetic_energy(),
        counter.bottom_face(),
        obs.axial_spin
    );
    let (a, w, p, b) = (
        [0.2563, 0.2264],
        [42.73, 45.24],
        [0.4945, 4.214],
        [0.4467, 0.6040],
    );
    let n: u64 = std::env::args()
        .nth(1)
        .map(|s| s.parse().unwrap())
        .unwrap_or(3000);
    let t0 = Instant::now();
    let mut counter = TouchCounter::default();
    let mut path = 0.0;
    let mut prev = obs.com;
    let mut start = obs.com;
    let mut max_spin: f64 = 0.0;
    for t in 0..n {
        let ts = t as f64 * 0.01;
        let u = [
            a[0] * (w[0] * ts + p[0]).sin() + b[0],
            a[1] * (w[1] * ts + p[1]).sin() + b[1],
        ];
        robot.observe(&mut obs);
        if t == n.saturating_sub(1000) {
            start = obs.com;
            counter = TouchCounter::default();
            path = 0.0;
        }
        counter.add(&obs.touch);
        path += ((obs.com[0] - prev[0]).powi(2) + (obs.com[1] - prev[1]).powi(2)).sqrt();
        prev = obs.com;
        max_spin = obs.axial_spin.iter().fold(max_spin, |m, s| m.max(s.abs()));
        robot.step(u).unwrap();
    }
    let el = t0.elapsed().as_secs_f64();
    let d = ((obs.com[0] - start[0]).powi(2) + (obs.com[1] - start[1]).powi(2)).sqrt();
    println!(
        "A {n} steps: {:.2} s wall, {:.0} physics steps/s; final 1000: dist {:.3} m path {:.3} m face {:?} rates {:?} max spin {:.1}",
        el,
        n as f64 * 10.0 / el,
        d,
        path,
        counter.bottom_face(),
        counter.rates(),
        max_spin
    );
}
