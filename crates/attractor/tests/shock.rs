//! The minimal-critical-shock search: the grid's rays in their documented order with exact
//! axes; a level's jobs are the unperturbed loop then one push each; bisection brackets a
//! threshold to `max / 2^bisections` whatever it is, stops rays that stay or fail, and takes
//! the same path from the same results; real pushed loops are told apart from the unperturbed
//! one; bad grids and levels are refused by field.

use mfprc_attractor::{
    AttractorFeatures, CatalogTolerance, ClosedLoopResult, ClosedLoopScratch, ClosedLoopSpec,
    InitialCondition, Push, ShockGrid, ShockOutcome, ShockSearch, ShockSearchError, Stiffness,
    StudyKind, StudySpec, Subject, run_closed_loop, shock_of_job, shock_outcome,
};
use mfprc_reservoir::TargetId;

mod common;

fn subject() -> Subject {
    common::quick_table2()
}

fn run(subject: &Subject, spec: &ClosedLoopSpec) -> ClosedLoopResult {
    run_closed_loop(subject, spec, &mut ClosedLoopScratch::default()).unwrap()
}

fn from_b(pushes: Vec<Push>) -> ClosedLoopSpec {
    ClosedLoopSpec {
        initial: InitialCondition::Trained {
            target: TargetId::B,
        },
        steps: 1500,
        tail: 300,
        pushes,
        ..ClosedLoopSpec::default()
    }
}

#[test]
fn the_grid_is_nodes_outer_azimuths_inner_with_exact_axes() {
    let grid = ShockGrid {
        nodes: vec![3, 7],
        directions: 4,
        ..ShockGrid::default()
    };
    let rays = grid.rays();
    assert_eq!(rays.len(), 8);
    assert_eq!(
        rays.iter().map(|r| (r.node, r.azimuth)).collect::<Vec<_>>(),
        [3, 3, 3, 3, 7, 7, 7, 7]
            .into_iter()
            .zip([0.0, 90.0, 180.0, 270.0].repeat(2))
            .collect::<Vec<_>>()
    );
    assert_eq!(rays[1].direction, [0.0, 1.0, 0.0], "+y exactly");
    assert_eq!(rays[2].direction, [-1.0, 0.0, 0.0], "-x exactly");
    let d = ShockGrid::default();
    assert_eq!(
        (
            d.nodes.len(),
            d.directions,
            d.max_impulse,
            d.bisections,
            d.shock_step
        ),
        (12, 8, 24.0, 6, 1000)
    );
    let diagonal = d.rays()[1].direction;
    assert!(
        (diagonal[0] - diagonal[1]).abs() < 1e-15 && (diagonal[0] - 0.5f64.sqrt()).abs() < 1e-15
    );
}

#[test]
fn a_level_is_the_unperturbed_loop_then_one_push_per_job() {
    let pushes = vec![
        Push {
            step: 500,
            node: 7,
            impulse: [12.0, 0.0, 0.0],
        },
        Push {
            step: 500,
            node: 2,
            impulse: [0.0, -6.0, 0.0],
        },
    ];
    let spec = StudySpec {
        from: TargetId::A,
        pushes: pushes.clone(),
        steps: 2000,
        ..StudySpec::new(StudyKind::Shock)
    };
    spec.validate().unwrap();
    let jobs = spec.jobs(1);
    assert_eq!(jobs.len(), 3);
    assert_eq!(spec.job_count(), 3);
    for job in &jobs {
        assert_eq!(
            job.initial,
            InitialCondition::Trained {
                target: TargetId::A
            }
        );
    }
    assert!(jobs[0].pushes.is_empty(), "job 0 is unperturbed");
    assert_eq!(jobs[1].pushes, vec![pushes[0]]);
    assert_eq!(jobs[2].pushes, vec![pushes[1]]);
    assert_eq!(shock_of_job(&pushes, 0), None);
    assert_eq!(shock_of_job(&pushes, 2), Some(pushes[1]));
    assert_eq!(shock_of_job(&pushes, 3), None);
}

/// A stand-in attractor per ray: the result `left` when the magnitude is above the ray's
/// threshold, else `stayed`; the search under test is fed real closed-loop results.
fn outcomes<'a>(
    tests: &[(usize, f64)],
    thresholds: &[f64],
    stayed: &'a ClosedLoopResult,
    left: &'a ClosedLoopResult,
) -> Vec<Option<&'a ClosedLoopResult>> {
    std::iter::once(Some(stayed))
        .chain(
            tests
                .iter()
                .map(|&(ray, m)| Some(if m > thresholds[ray] { left } else { stayed })),
        )
        .collect()
}

#[test]
fn bisection_brackets_each_threshold_to_the_stated_width() {
    let subject = subject();
    let stayed = run(&subject, &from_b(Vec::new()));
    // Another attractor: the same loop with its face and outputs moved.
    let mut left = stayed.clone();
    left.final_bottom_face = Some(if stayed.final_bottom_face == Some(1) {
        2
    } else {
        1
    });
    left.tail.iter_mut().for_each(|y| y[0] += 0.5);
    let grid = ShockGrid {
        nodes: vec![0, 5],
        directions: 2,
        max_impulse: 16.0,
        bisections: 5,
        shock_step: 500,
    };
    // Ray 2 never leaves, ray 3 leaves just below the maximum.
    let thresholds = [3.3, 9.99, 100.0, 15.9];
    let mut search = ShockSearch::new(grid.clone(), CatalogTolerance::default());
    let mut path = Vec::new();
    while !search.is_done() {
        let tests = search.tests();
        for &(ray, m) in &tests {
            // Every magnitude is a binary fraction of the maximum (exact bits).
            let k = m / 16.0 * 32.0;
            assert_eq!(k, k.round(), "ray {ray} tried {m}");
            let push = search.push((ray, m));
            assert_eq!(push.step, 500);
            assert_eq!(push.node, grid.rays()[ray].node);
            let norm = push.impulse.iter().map(|x| x * x).sum::<f64>().sqrt();
            assert!((norm - m).abs() < 1e-12);
        }
        path.push(tests.clone());
        let results = outcomes(&tests, &thresholds, &stayed, &left);
        search.record(&tests, &results).unwrap();
    }
    assert_eq!(search.levels, 6, "level 0 and 5 bisections");
    assert_eq!(path[0].len(), 4, "every ray at the maximum first");
    assert!(path[1..].iter().all(|t| t.len() == 3), "ray 2 stayed: done");
    for (ray, b) in search.brackets.iter().enumerate() {
        let t = thresholds[ray];
        if t >= 16.0 {
            assert_eq!((b.stays, b.leaves), (16.0, None));
            continue;
        }
        let leaves = b.leaves.unwrap();
        assert!(
            b.stays <= t && t < leaves,
            "ray {ray}: {} < {t} <= {leaves}",
            b.stays
        );
        assert_eq!(leaves - b.stays, 16.0 / 32.0, "ray {ray}");
        assert!(b.destination.is_some());
        assert_eq!(b.destination_job.unwrap().1 as usize, {
            // The job of the level that found `leaves`: 1 + its position in that level.
            let (level, _) = b.destination_job.unwrap();
            1 + path[level].iter().position(|&(r, _)| r == ray).unwrap()
        });
    }
    assert_eq!(search.minimal(), Some(0), "ray 0's is the smallest");
    // The same results take the same path: a resumed search is the same search.
    let mut again = ShockSearch::new(grid, CatalogTolerance::default());
    for tests in &path {
        assert_eq!(&again.tests(), tests);
        let results = outcomes(tests, &thresholds, &stayed, &left);
        again.record(tests, &results).unwrap();
    }
    assert_eq!(again, search);
}

#[test]
fn a_job_without_a_result_stops_its_ray_and_a_source_without_an_attractor_is_refused() {
    let subject = subject();
    let stayed = run(&subject, &from_b(Vec::new()));
    let grid = ShockGrid {
        nodes: vec![1],
        directions: 2,
        bisections: 3,
        shock_step: 500,
        ..ShockGrid::default()
    };
    let mut search = ShockSearch::new(grid.clone(), CatalogTolerance::default());
    let tests = search.tests();
    let err = search.record(&tests, &[Some(&stayed)]).unwrap_err();
    assert!(matches!(
        err,
        ShockSearchError::Count {
            expected: 3,
            got: 1,
            ..
        }
    ));
    let mut diverged = stayed.clone();
    diverged.diverged = Some(mfprc_attractor::ClosedLoopDivergence {
        step: 10,
        reason: "non-finite state".into(),
    });
    let err = search
        .record(&tests, &[Some(&diverged), Some(&stayed), Some(&stayed)])
        .unwrap_err();
    assert!(err.to_string().contains("no attractor to leave"), "{err}");
    // Ray 0 fails, ray 1 diverges: a divergence is leaving, a failure ends the search there.
    search
        .record(&tests, &[Some(&stayed), None, Some(&diverged)])
        .unwrap();
    assert!(search.brackets[0].failed && search.brackets[0].leaves.is_none());
    assert_eq!(search.brackets[1].leaves, Some(24.0));
    assert_eq!(
        search.brackets[1].destination_label.as_deref(),
        Some("diverged")
    );
    assert_eq!(
        search.tests(),
        vec![(1, 12.0)],
        "only the ray that left is bisected"
    );
}

#[test]
fn real_pushes_are_told_apart_from_the_unperturbed_loop() {
    let subject = subject();
    let source = run(&subject, &from_b(Vec::new()));
    let features = AttractorFeatures::of(&source).expect("the unperturbed loop has an attractor");
    let tolerance = CatalogTolerance::default();
    assert_eq!(
        shock_outcome(&features, Some(&source), &tolerance),
        ShockOutcome::Stayed
    );
    // A tiny push changes nothing the catalogue sees; a hard kick does.
    let tiny = run(
        &subject,
        &from_b(vec![Push {
            step: 500,
            node: 7,
            impulse: [1e-6, 0.0, 0.0],
        }]),
    );
    assert_eq!(
        shock_outcome(&features, Some(&tiny), &tolerance),
        ShockOutcome::Stayed
    );
    let kicked = run(
        &subject,
        &from_b(vec![Push {
            step: 500,
            node: 7,
            impulse: [0.0, 40.0, 0.0],
        }]),
    );
    assert!(matches!(
        shock_outcome(&features, Some(&kicked), &tolerance),
        ShockOutcome::Left { .. }
    ));
    assert_eq!(
        shock_outcome(&features, None, &tolerance),
        ShockOutcome::Failed
    );
}

#[test]
fn bad_grids_are_refused_by_field() {
    let ok = ShockGrid::default();
    ok.validate(80_000).unwrap();
    let cases: Vec<(ShockGrid, &str)> = vec![
        (
            ShockGrid {
                nodes: vec![],
                ..ok.clone()
            },
            "nodes",
        ),
        (
            ShockGrid {
                nodes: vec![12],
                ..ok.clone()
            },
            "nodes",
        ),
        (
            ShockGrid {
                nodes: vec![3, 3],
                ..ok.clone()
            },
            "nodes",
        ),
        (
            ShockGrid {
                directions: 0,
                ..ok.clone()
            },
            "directions",
        ),
        (
            ShockGrid {
                directions: 361,
                ..ok.clone()
            },
            "directions",
        ),
        (
            ShockGrid {
                max_impulse: 0.0,
                ..ok.clone()
            },
            "max_impulse",
        ),
        (
            ShockGrid {
                max_impulse: -3.0,
                ..ok.clone()
            },
            "max_impulse",
        ),
        (
            ShockGrid {
                max_impulse: f64::NAN,
                ..ok.clone()
            },
            "max_impulse",
        ),
        (
            ShockGrid {
                max_impulse: 1e4,
                ..ok.clone()
            },
            "max_impulse",
        ),
        (
            ShockGrid {
                bisections: 41,
                ..ok.clone()
            },
            "bisections",
        ),
        (
            ShockGrid {
                shock_step: 80_000,
                ..ok.clone()
            },
            "shock_step",
        ),
    ];
    for (grid, field) in cases {
        let err = grid.validate(80_000).unwrap_err();
        assert_eq!(err.field, field, "{grid:?}: {err}");
    }
}

#[test]
fn bad_shock_levels_are_refused_by_field() {
    let push = Push {
        step: 500,
        node: 7,
        impulse: [12.0, 0.0, 0.0],
    };
    let level = |pushes: Vec<Push>| StudySpec {
        pushes,
        steps: 2000,
        ..StudySpec::new(StudyKind::Shock)
    };
    level(vec![push]).validate().unwrap();
    let with = |f: fn(&mut Push)| {
        let mut p = push;
        f(&mut p);
        level(vec![push, p])
    };
    let cases: Vec<(StudySpec, &str)> = vec![
        (level(Vec::new()), "study.pushes"),
        (level(vec![push; 10_001]), "study.pushes"),
        (with(|p| p.impulse = [0.0; 3]), "study.pushes[1].impulse"),
        (with(|p| p.impulse[1] = f64::NAN), "study.pushes[1].impulse"),
        (with(|p| p.impulse[2] = 2e3), "study.pushes[1].impulse"),
        (with(|p| p.node = 12), "study.pushes[1].node"),
        (with(|p| p.step = 2000), "study.pushes[1].step"),
        (
            StudySpec {
                stiffness: Some(Stiffness {
                    passive: 375.0,
                    actuator: 375.0,
                }),
                ..level(vec![push])
            },
            "study.stiffness",
        ),
        (
            StudySpec {
                overrides: mfprc_reservoir::plan::Overrides {
                    gravity: Some(1.62),
                    ..Default::default()
                },
                ..level(vec![push])
            },
            "study.overrides",
        ),
        (
            StudySpec {
                steps: 1,
                ..level(vec![push])
            },
            "study.steps",
        ),
    ];
    for (spec, field) in cases {
        let err = spec.validate().unwrap_err();
        assert_eq!(err.field, field, "{err}");
    }
}
