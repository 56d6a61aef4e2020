//! The `stability` study: its draws (deterministic, within the stated distribution, the first
//! N of more samples the same), the Wilson interval against known values, basin fractions by
//! prefix, and field-named refusal of bad parameters.

use mfprc_attractor::{
    InitialCondition, StudyKind, StudySpec, basin_fractions, stability_prefixes, wilson_interval,
};

fn stability(samples: usize) -> StudySpec {
    StudySpec {
        samples,
        ..StudySpec::new(StudyKind::Stability)
    }
}

#[test]
fn draws_are_drives_from_the_stated_distribution_and_prefix_stable() {
    let small = stability(100).jobs(19);
    let large = stability(1600).jobs(19);
    assert_eq!(small.len(), 100);
    assert_eq!(stability(1600).job_count(), 1600);
    assert_eq!(
        large[..100],
        small[..],
        "the first 100 of 1 600 are the 100"
    );
    let mut faces = [0usize; 21];
    let (mut p_sum, mut q_sum) = (0.0, 0.0);
    for job in &large {
        let InitialCondition::Drive { p, q, face, steps } = job.initial else {
            panic!("{:?}", job.initial)
        };
        assert!((0.0..1.0).contains(&p) && (0.0..1.0).contains(&q));
        assert_eq!(steps, 20_000);
        faces[usize::from(face)] += 1;
        p_sum += p;
        q_sum += q;
    }
    // Every face is drawn, about 80 times each; p and q average about 1/2.
    assert_eq!(faces[0], 0);
    assert!(
        faces[1..].iter().all(|&n| (40..130).contains(&n)),
        "{faces:?}"
    );
    assert!((p_sum / 1600.0 - 0.5).abs() < 0.03);
    assert!((q_sum / 1600.0 - 0.5).abs() < 0.03);
    // Another seed, other draws; the ranges and faces are the study's.
    let other = StudySpec {
        seed: 2,
        ..stability(100)
    };
    assert_ne!(other.jobs(19), small);
    let narrow = StudySpec {
        p: [0.2, 0.3],
        q: [0.5, 0.6],
        faces: vec![3, 8],
        ..stability(200)
    };
    narrow.validate().unwrap();
    for job in narrow.jobs(19) {
        let InitialCondition::Drive { p, q, face, .. } = job.initial else {
            panic!()
        };
        assert!((0.2..0.3).contains(&p) && (0.5..0.6).contains(&q));
        assert!(face == 3 || face == 8);
    }
}

#[test]
fn the_wilson_interval_matches_known_values() {
    let close = |a: (f64, f64), b: (f64, f64)| {
        assert!(
            (a.0 - b.0).abs() < 5e-5 && (a.1 - b.1).abs() < 5e-5,
            "{a:?} against {b:?}"
        )
    };
    // Newcombe (1998), Table I: 81/263 -> 0.2553..0.3662; 15/148 -> 0.0624..0.1605;
    // 0/20 -> 0.0000..0.1611; 1/29 -> 0.0061..0.1718.
    close(wilson_interval(81, 263), (0.2553, 0.3662));
    close(wilson_interval(15, 148), (0.0624, 0.1605));
    close(wilson_interval(0, 20), (0.0, 0.1611));
    close(wilson_interval(1, 29), (0.0061, 0.1718));
    assert_eq!(wilson_interval(0, 0), (0.0, 1.0));
    let (lo, hi) = wilson_interval(20, 20);
    assert!(hi == 1.0 && lo > 0.8);
}

#[test]
fn fractions_are_counted_at_each_prefix() {
    assert_eq!(stability_prefixes(1600), [100, 400, 1600]);
    assert_eq!(stability_prefixes(1000), [100, 400, 1000]);
    assert_eq!(stability_prefixes(50), [50]);
    assert_eq!(stability_prefixes(100), [100]);
    let labels: Vec<String> = (0..400)
        .map(|i| if i % 4 == 0 { "A" } else { "periodic@16" }.to_string())
        .collect();
    let order = ["A".to_string(), "periodic@16".to_string(), "B".to_string()];
    let f = basin_fractions(&labels, &[100, 400], &order);
    assert_eq!(f.len(), 6);
    assert_eq!((f[0].samples, f[0].count, f[0].fraction), (100, 25, 0.25));
    assert_eq!(
        (f[1].count, f[2].count),
        (75, 0),
        "an absent attractor counts 0"
    );
    assert_eq!((f[3].samples, f[3].count), (400, 100));
    // The interval shrinks as the samples grow.
    assert!(f[3].high - f[3].low < 0.6 * (f[0].high - f[0].low));
    for b in &f {
        assert!(b.low <= b.fraction && b.fraction <= b.high);
    }
}

#[test]
fn bad_stability_parameters_are_refused_with_the_field_named() {
    let cases: Vec<(StudySpec, &str)> = vec![
        (stability(0), "study.samples"),
        (stability(100_001), "study.samples"),
        (
            StudySpec {
                drive_face: Some(3),
                ..stability(10)
            },
            "study.drive_face",
        ),
        (
            StudySpec {
                faces: vec![],
                ..stability(10)
            },
            "study.faces",
        ),
        (
            StudySpec {
                faces: vec![0],
                ..stability(10)
            },
            "study.faces[0]",
        ),
        (
            StudySpec {
                faces: vec![4, 21],
                ..stability(10)
            },
            "study.faces[1]",
        ),
        (
            StudySpec {
                faces: vec![4, 4],
                ..stability(10)
            },
            "study.faces",
        ),
        (
            StudySpec {
                p: [0.5, 0.5],
                ..stability(10)
            },
            "study.p",
        ),
        (
            StudySpec {
                q: [f64::NAN, 1.0],
                ..stability(10)
            },
            "study.q",
        ),
        (
            StudySpec {
                p: [-20.0, 1.0],
                ..stability(10)
            },
            "study.p",
        ),
        (
            StudySpec {
                drive_steps: 0,
                ..stability(10)
            },
            "study.drive_steps",
        ),
        (
            StudySpec {
                steps: 1,
                ..stability(10)
            },
            "study.steps",
        ),
        (
            StudySpec {
                touch_windows: vec![[0, 10]],
                ..stability(10)
            },
            "study.touch_windows",
        ),
    ];
    assert!(cases.len() >= 10);
    for (spec, field) in cases {
        let e = spec.validate().unwrap_err();
        assert_eq!(e.field, field, "{e}");
        assert!(!e.to_string().contains("Some("), "{e}");
    }
    stability(1600).validate().unwrap();
}
