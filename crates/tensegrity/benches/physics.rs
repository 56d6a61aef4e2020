//! Physics throughput of the driven robot, as shipped (bar-bar collisions on, rolling-friction
//! emulation on, contact gating on): one control step = 10 physics steps, so steps/s = 10 x
//! control steps/s. Also the step without contact gating (its speed-up, same bits), the cost
//! of sensing and of a snapshot, for the time budget of an evaluation.
//! `cargo bench -p mfprc-tensegrity --bench physics`

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use mfprc_tensegrity::{Observation, Robot, RobotSpec};
use std::hint::black_box;

fn drive(t: u64) -> [f64; 2] {
    let s = t as f64 * 0.01;
    [
        0.2563 * (42.73 * s + 0.4945).sin() + 0.4467,
        0.2264 * (45.24 * s + 4.214).sin() + 0.6040,
    ]
}

fn crawling_robot(spec: &RobotSpec) -> Robot {
    let mut robot = Robot::resting(spec).unwrap();
    // Get into the crawl so contacts change as they do in an evaluation.
    for t in 0..1000 {
        robot.step(drive(t)).unwrap();
    }
    robot
}

fn bench_physics(c: &mut Criterion) {
    let mut group = c.benchmark_group("robot");
    let spec = RobotSpec::default();
    let steps = u64::from(spec.simulation.steps_per_control);
    group.throughput(Throughput::Elements(steps));
    let mut robot = crawling_robot(&spec);
    group.bench_function("control_step_driven (elements = physics steps)", |b| {
        b.iter(|| {
            let t = robot.control_step();
            robot.step(black_box(drive(t))).unwrap();
        })
    });
    let mut obs = Observation::default();
    group.throughput(Throughput::Elements(1));
    group.bench_function("observe", |b| b.iter(|| robot.observe(black_box(&mut obs))));
    group.bench_function("snapshot", |b| b.iter(|| black_box(robot.snapshot())));
    for (name, edit) in [
        ("control_step_without_contact_gating", 3),
        ("control_step_no_rolling_emulation", 0),
        ("control_step_no_bar_collisions", 1),
        ("control_step_solver_iterations_2", 2),
    ] {
        let mut variant = RobotSpec::default();
        match edit {
            0 => variant.ground.emulate_rolling_friction = false,
            1 => variant.simulation.bar_collisions = false,
            2 => variant.simulation.solver_iterations = 2,
            _ => {}
        }
        let mut robot = crawling_robot(&variant);
        if edit == 3 {
            robot.set_contact_gating(false);
        }
        group.throughput(Throughput::Elements(steps));
        group.bench_function(name, |b| {
            b.iter(|| {
                let t = robot.control_step();
                robot.step(black_box(drive(t))).unwrap();
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_physics);
criterion_main!(benches);
