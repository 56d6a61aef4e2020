//! Heap allocations of the six-bar's control step in steady state (a crawl under a Lissajous
//! drive, contacts changing as in an evaluation), counted by an instrumented global
//! allocator and printed with `--nocapture`.
//!
//! What is left (heaptrack, docs/physics.md "Allocations"): parry3d's capsule-against-floor
//! manifold (`contact_manifold_halfspace_pfm`) takes each manifold's point vector to track
//! its contacts, so every floor contact grows a new one, about 3.7 allocations a physics step.
//! The vendored rapier reuses its modified-bodies vector (`vendor/patches`), which removed
//! one allocation and one reallocation a physics step. This test holds that line: no
//! reallocation, and no more allocations than parry's.

use mfprc_tensegrity::{Observation, Robot, RobotSpec};
use stats_alloc::{INSTRUMENTED_SYSTEM, Region, StatsAlloc};
use std::alloc::System;

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

fn drive(t: u64) -> [f64; 2] {
    let s = t as f64 * 0.01;
    [
        0.2563 * (42.73 * s + 0.4945).sin() + 0.4467,
        0.2264 * (45.24 * s + 4.214).sin() + 0.6040,
    ]
}

#[test]
fn a_control_step_allocates_only_in_parrys_floor_manifolds() {
    let mut robot = Robot::resting(&RobotSpec::default()).unwrap();
    for t in 0..1000 {
        robot.step(drive(t)).unwrap();
    }
    let mut obs = Observation::default();
    let steps = 2000u64;
    let region = Region::new(GLOBAL);
    for _ in 0..steps {
        let t = robot.control_step();
        robot.observe(&mut obs);
        robot.step(drive(t)).unwrap();
    }
    let stats = region.change();
    println!(
        "per control step: {:.2} allocations, {:.2} reallocations, {:.1} bytes allocated",
        stats.allocations as f64 / steps as f64,
        stats.reallocations as f64 / steps as f64,
        stats.bytes_allocated as f64 / steps as f64
    );
    // 37.4 a control step measured; 40 leaves room for a crawl's contact count to vary.
    assert!(
        stats.allocations <= 40 * steps as usize && stats.reallocations == 0,
        "{stats:?} over {steps} control steps"
    );
}
