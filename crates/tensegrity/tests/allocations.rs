//! Heap allocations of the six-bar's control step in steady state (a crawl under a Lissajous
//! drive, contacts changing as in an evaluation), counted by an instrumented global
//! allocator and printed with `--nocapture`.
//!
//! None is left (heaptrack, docs/physics.md "Allocations in a control step"): the vendored
//! rapier reuses its modified-bodies vector, its pair transitions, its deferred tree inserts
//! and the manifold of a pair the contact gate filtered out and let back, and the vendored
//! parry3d its floor manifolds' points (`vendor/patches`), which removed 48 allocations and
//! 10 reallocations a control step. This test holds that line, and prints the minor page
//! faults of the same steps where the system reports them.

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
fn a_control_step_allocates_nothing_in_steady_state() {
    let mut robot = Robot::resting(&RobotSpec::default()).unwrap();
    for t in 0..1000 {
        robot.step(drive(t)).unwrap();
    }
    let mut obs = Observation::default();
    let steps = 2000u64;
    let faults_before = minor_page_faults();
    let region = Region::new(GLOBAL);
    for _ in 0..steps {
        let t = robot.control_step();
        robot.observe(&mut obs);
        robot.step(drive(t)).unwrap();
    }
    let stats = region.change();
    if let (Some(before), Some(after)) = (faults_before, minor_page_faults()) {
        println!(
            "minor page faults over {steps} control steps: {}",
            after - before
        );
    }
    println!(
        "per control step: {:.2} allocations, {:.2} reallocations, {:.1} bytes allocated",
        stats.allocations as f64 / steps as f64,
        stats.reallocations as f64 / steps as f64,
        stats.bytes_allocated as f64 / steps as f64
    );
    // The run is deterministic, so this is exact on every machine.
    assert!(
        stats.allocations == 0 && stats.reallocations == 0,
        "{stats:?} over {steps} control steps"
    );
}

/// The process's minor page faults so far (`/proc/self/stat`, field 10), where Linux says.
fn minor_page_faults() -> Option<u64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // The command name (field 2) is in parentheses and may hold spaces: count after it.
    let rest = &stat[stat.rfind(')')? + 2..];
    rest.split(' ').nth(7)?.parse().ok()
}
