//! Tests of `study`.

use super::*;
use crate::study_zoom::zoom_box;

#[test]
fn basin_jobs_are_q_major_with_ends() {
    let spec = StudySpec {
        kind: StudyKind::Basin,
        grid: 3,
        ..StudySpec::default()
    };
    spec.validate().unwrap();
    let jobs = spec.jobs(19);
    assert_eq!(jobs.len(), 9);
    let pq: Vec<(f64, f64)> = jobs
        .iter()
        .map(|j| match j.initial {
            InitialCondition::Drive { p, q, face, steps } => {
                assert_eq!((face, steps), (19, 20_000));
                (p, q)
            }
            _ => panic!("not a drive"),
        })
        .collect();
    assert_eq!(pq[0], (0.0, 0.0));
    assert_eq!(pq[1], (0.5, 0.0));
    assert_eq!(pq[3], (0.0, 0.5));
    assert_eq!(pq[8], (1.0, 1.0));
}

#[test]
fn stiffness_and_bifurcation_jobs() {
    let map = StudySpec {
        grid: 3,
        ..StudySpec::new(StudyKind::Stiffness)
    };
    map.validate().unwrap();
    let jobs = map.jobs(19);
    assert_eq!((jobs.len(), map.job_count()), (18, 18));
    let k = |j: &ClosedLoopSpec| {
        let s = j.stiffness.unwrap();
        (s.passive, s.actuator)
    };
    assert_eq!(k(&jobs[0]), (350.0, 350.0));
    assert_eq!(k(&jobs[1]), (350.0, 350.0), "A then B at each point");
    assert_eq!(k(&jobs[2]), (375.0, 350.0), "k_pas inner");
    assert_eq!(k(&jobs[6]), (350.0, 375.0), "k_act outer");
    assert_eq!(
        jobs[1].initial,
        InitialCondition::Trained {
            target: TargetId::B
        }
    );
    let slice = StudySpec::new(StudyKind::Bifurcation);
    slice.validate().unwrap();
    let values = slice.bifurcation_values();
    assert_eq!(values.len(), 101, "350..400 by 0.5");
    assert_eq!((values[0], values[100]), (350.0, 400.0));
    assert_eq!(slice.job_count(), 202);
    assert!(
        slice
            .jobs(19)
            .iter()
            .all(|j| j.stiffness.unwrap().passive == 375.0)
    );
    let field = |s: StudySpec| s.validate().unwrap_err().field;
    assert_eq!(
        field(StudySpec {
            k_act_step: 0.0,
            ..slice.clone()
        }),
        "study.k_act_step"
    );
    assert_eq!(
        field(StudySpec {
            k_pas: [400.0, 350.0],
            ..map.clone()
        }),
        "study.k_pas"
    );
    assert_eq!(
        field(StudySpec {
            stiffness: Some(Stiffness {
                passive: 1.0,
                actuator: 1.0
            }),
            ..map
        }),
        "study.stiffness"
    );
}

#[test]
fn touch_jobs_are_drives_only_and_spectra_jobs_are_given() {
    let touch = StudySpec {
        grid: 2,
        touch_windows: vec![[0, 100], [100, 600], [19_000, 20_000]],
        ..StudySpec::new(StudyKind::Touch)
    };
    touch.validate().unwrap();
    let jobs = touch.jobs(19);
    assert_eq!((jobs.len(), touch.job_count()), (4, 4));
    assert!(
        jobs.iter()
            .all(|j| j.steps == 0 && j.touch_windows.len() == 3)
    );
    let field = |s: StudySpec| s.validate().unwrap_err().field;
    assert_eq!(
        field(StudySpec {
            touch_windows: vec![],
            ..touch.clone()
        }),
        "study.touch_windows"
    );
    assert_eq!(
        field(StudySpec {
            touch_windows: vec![[0, 100], [500, 20_001]],
            ..touch.clone()
        }),
        "study.touch_windows[1]"
    );
    assert_eq!(
        field(StudySpec {
            touch_windows: vec![[0, 100]],
            ..StudySpec::new(StudyKind::Faces)
        }),
        "study.touch_windows"
    );
    // A basin keeps its closed loops and reports the windows of its drives too.
    let basin = StudySpec {
        grid: 2,
        touch_windows: vec![[0, 100]],
        ..StudySpec::new(StudyKind::Basin)
    };
    basin.validate().unwrap();
    assert!(basin.jobs(19).iter().all(|j| j.steps == 80_000));

    let cases = vec![
        touch.jobs(19)[3].clone(),
        ClosedLoopSpec {
            tail: 10_000,
            ..ClosedLoopSpec::default()
        },
    ];
    let spectra = StudySpec {
        cases: cases.clone(),
        ..StudySpec::new(StudyKind::Spectra)
    };
    spectra.validate().unwrap();
    assert_eq!(spectra.jobs(1), cases);
    assert_eq!(spectra.job_count(), 2);
    let mut broken = spectra.clone();
    broken.cases[1].tail = 1_000_000;
    assert_eq!(field(broken), "study.cases[1].tail");
    assert_eq!(field(StudySpec::new(StudyKind::Spectra)), "study.cases");
    // The spec survives its TOML form (how a study run is stored).
    let text = toml::to_string(&spectra).unwrap();
    let back: StudySpec = toml::from_str(&text).unwrap();
    assert_eq!(back, spectra);
}

#[test]
fn errors_name_the_field() {
    let field = |s: StudySpec| s.validate().unwrap_err().field;
    let basin = StudySpec::new(StudyKind::Basin);
    assert_eq!(
        field(StudySpec {
            grid: 0,
            ..basin.clone()
        }),
        "study.grid"
    );
    assert_eq!(
        field(StudySpec {
            p: [1.0, 0.0],
            ..basin.clone()
        }),
        "study.p"
    );
    assert_eq!(
        field(StudySpec {
            drive_face: Some(21),
            ..basin.clone()
        }),
        "study.drive_face"
    );
    assert_eq!(
        field(StudySpec {
            faces: vec![3, 0],
            ..StudySpec::new(StudyKind::Faces)
        }),
        "study.faces[1]"
    );
    assert_eq!(
        field(StudySpec {
            steps: 1,
            ..StudySpec::new(StudyKind::Persistence)
        }),
        "study.steps"
    );
    assert_eq!(
        field(StudySpec {
            pushes: vec![Push {
                step: 90_000,
                node: 0,
                impulse: [1.0, 0.0, 0.0]
            }],
            ..StudySpec::new(StudyKind::Switch)
        }),
        "study.pushes[0].step"
    );
    assert_eq!(
        field(StudySpec {
            clipping: Clipping::Always { min: 2.0, max: 1.0 },
            ..StudySpec::new(StudyKind::Persistence)
        }),
        "study.clipping"
    );
}

#[test]
fn zoom_box_finds_the_boundary() {
    // Class 0 left of p index 5, class 1 right of it, on a 8 x 8 grid.
    let classes: Vec<Vec<i64>> = (0..8)
        .map(|_| (0..8).map(|c| i64::from(c >= 5)).collect())
        .collect();
    let axis: Vec<f64> = (0..8).map(|i| i as f64 / 7.0).collect();
    let (p, q) = zoom_box(&classes, &axis, &axis, 4).unwrap();
    // A 2 x 2 block straddling columns 4 and 5, lowest rows.
    assert_eq!(p, [axis[4], axis[5]]);
    assert_eq!(q, [axis[0], axis[1]]);
    let uniform = vec![vec![0i64; 8]; 8];
    assert!(zoom_box(&uniform, &axis, &axis, 4).is_none());
}
