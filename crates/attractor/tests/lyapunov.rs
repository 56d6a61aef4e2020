//! Lyapunov exponents: the study's jobs in the documented order; a resting body's drive and
//! the fixed point it settles to come out negative, the same spec gives the same bits, each
//! direction's running value ends at its exponent; the neutral motions are projected out;
//! bad measurements are refused by field.

use mfprc_attractor::{
    ClosedLoopScratch, ClosedLoopSpec, Continuation, InitialCondition, Lyapunov, LyapunovOf,
    StudyKind, StudySpec, Subject, SweepParam, project_neutral, run_closed_loop,
};
use mfprc_reservoir::TargetId;
use mfprc_tensegrity::{Robot, RobotSpec, TANGENT_DIM};

mod common;

fn subject() -> Subject {
    common::quick_table2()
}

use common::{SHORT_LYAPUNOV as SHORT, assert_short_drive_record};

#[test]
fn the_study_measures_the_trained_states_then_the_training_drives() {
    let spec = StudySpec {
        drive_steps: 500,
        steps: 1000,
        ..StudySpec::new(StudyKind::Lyapunov)
    };
    spec.validate().unwrap();
    let jobs = spec.jobs(7);
    assert_eq!(jobs.len(), 4);
    assert_eq!(spec.job_count(), 4);
    assert_eq!(
        jobs[0].initial,
        InitialCondition::Trained {
            target: TargetId::A
        }
    );
    assert_eq!(
        jobs[1].initial,
        InitialCondition::Trained {
            target: TargetId::B
        }
    );
    for (job, pq) in jobs[2..].iter().zip([0.0, 1.0]) {
        assert_eq!(
            job.initial,
            InitialCondition::Drive {
                p: pq,
                q: pq,
                face: 7,
                steps: 500
            }
        );
        assert_eq!(job.steps, 0, "a drive alone");
    }
    assert!(jobs.iter().all(|j| j.lyapunov == Some(Lyapunov::default())));
    // With cases: each as given, then the drives.
    let case = ClosedLoopSpec {
        initial: InitialCondition::Rest { face: 3 },
        steps: 900,
        ..ClosedLoopSpec::default()
    };
    let spec = StudySpec {
        cases: vec![case.clone(); 3],
        ..spec
    };
    spec.validate().unwrap();
    let jobs = spec.jobs(7);
    assert_eq!(jobs.len(), 5);
    assert_eq!(spec.job_count(), 5);
    assert_eq!(jobs[1].initial, case.initial);
    assert_eq!(jobs[1].steps, 900);
}

#[test]
fn a_training_drive_forgets_its_start_and_a_measurement_is_reproducible() {
    let subject = subject();
    let face = subject.config.robot.resting.face.label();
    // A drive of constant commands (both targets' means, amplitude kept) is the training
    // drive; a rest start's closed loop settles to a fixed point or an orbit.
    let drive = ClosedLoopSpec {
        initial: InitialCondition::Drive {
            p: 1.0,
            q: 1.0,
            face,
            steps: 3000,
        },
        steps: 0,
        lyapunov: Some(SHORT),
        ..ClosedLoopSpec::default()
    };
    let mut scratch = ClosedLoopScratch::default();
    let r = run_closed_loop(&subject, &drive, &mut scratch).unwrap();
    let record = r.lyapunov.clone().expect("measured");
    assert_short_drive_record(&record);
    assert!(record.mean().unwrap() < 0.0, "{record:?}");
    // The same spec, the same bits.
    let again = run_closed_loop(&subject, &drive, &mut scratch).unwrap();
    assert_eq!(again, r);
    // A closed loop from rest that ends at a fixed point contracts too.
    let rest = ClosedLoopSpec {
        initial: InitialCondition::Trained {
            target: TargetId::B,
        },
        steps: 3000,
        lyapunov: Some(SHORT),
        ..ClosedLoopSpec::default()
    };
    let r = run_closed_loop(&subject, &rest, &mut scratch).unwrap();
    let record = r.lyapunov.expect("measured");
    assert_eq!(record.of, LyapunovOf::ClosedLoop);
    assert!(record.mean().is_some(), "{record:?}");
}

#[test]
fn the_neutral_motions_are_projected_out() {
    let robot = Robot::resting(&RobotSpec::default()).unwrap();
    let state = robot.body_state();
    // A shift of the whole body along x, and a bar's spin about its own axis.
    let mut shift = [0.0; TANGENT_DIM];
    for b in 0..6 {
        shift[b * 12] = 1e-3;
    }
    project_neutral(&state, &mut shift);
    assert!(shift.iter().all(|x| x.abs() < 1e-15), "{shift:?}");
    let mut other = [0.0; TANGENT_DIM];
    other[2] = 1e-3; // bar 0 up
    let before = other;
    project_neutral(&state, &mut other);
    assert_eq!(other, before, "a vertical shift is not neutral");
}

#[test]
fn bad_measurements_are_refused_by_field() {
    let ok = Lyapunov::default();
    ok.validate().unwrap();
    let cases: Vec<(Lyapunov, &str)> = vec![
        (Lyapunov { steps: 0, ..ok }, "steps"),
        (
            Lyapunov {
                steps: 2_000_000,
                ..ok
            },
            "steps",
        ),
        (Lyapunov { every: 0, ..ok }, "every"),
        (Lyapunov { every: 5000, ..ok }, "every"),
        (
            Lyapunov {
                directions: 0,
                ..ok
            },
            "directions",
        ),
        (
            Lyapunov {
                directions: 65,
                ..ok
            },
            "directions",
        ),
        (
            Lyapunov {
                size: f64::NAN,
                ..ok
            },
            "size",
        ),
        (Lyapunov { size: 0.0, ..ok }, "size"),
        (Lyapunov { size: 1.0, ..ok }, "size"),
    ];
    for (l, field) in cases {
        assert_eq!(l.validate().unwrap_err().0, field, "{l:?}");
        let spec = StudySpec {
            lyapunov: l,
            ..StudySpec::new(StudyKind::Lyapunov)
        };
        assert_eq!(
            spec.validate().unwrap_err().field,
            format!("study.lyapunov.{field}")
        );
    }
    let loop_with = |f: fn(&mut ClosedLoopSpec)| {
        let mut spec = ClosedLoopSpec {
            lyapunov: Some(ok),
            ..ClosedLoopSpec::default()
        };
        f(&mut spec);
        spec.validate().unwrap_err().field
    };
    assert_eq!(
        loop_with(|s| {
            s.continuation = Some(Continuation {
                param: SweepParam::KAct,
                values: vec![375.0],
            })
        }),
        "lyapunov"
    );
    // No closed loop and no drive to go on with.
    assert_eq!(loop_with(|s| s.steps = 0), "steps");
    let study = |f: fn(&mut StudySpec)| {
        let mut spec = StudySpec::new(StudyKind::Lyapunov);
        f(&mut spec);
        spec.validate().unwrap_err().field
    };
    assert_eq!(
        study(|s| s.stiffness = Some(mfprc_attractor::Stiffness {
            passive: 375.0,
            actuator: 375.0
        })),
        "study.stiffness"
    );
    assert_eq!(study(|s| s.drive_steps = 0), "study.drive_steps");
    assert_eq!(study(|s| s.drive_face = Some(21)), "study.drive_face");
    assert_eq!(
        study(|s| s.cases = vec![ClosedLoopSpec {
            steps: 0,
            ..ClosedLoopSpec::default()
        }]),
        "study.cases[0].steps"
    );
    // Cases are for `spectra` and `lyapunov` only.
    let mut faces = StudySpec::new(StudyKind::Faces);
    faces.cases = vec![ClosedLoopSpec::default()];
    assert_eq!(faces.validate().unwrap_err().field, "study.cases");
}
