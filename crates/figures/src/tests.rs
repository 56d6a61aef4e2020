//! Every figure is written as PNG and SVG from synthetic results.

use std::path::Path;

use mfprc_attractor::{ClosedLoopDivergence, ClosedLoopResult, InitialCondition, TracePoint};
use mfprc_reservoir::metrics::{AcfPeak, ShiftedNrmse};
use mfprc_reservoir::{AttractorClass, Classification, Clipping, TargetId};
use mfprc_tensegrity::Face;

use crate::basin::cell_extents;
use crate::style::*;
use crate::*;

fn classification(class: AttractorClass) -> Classification {
    let nrmse = |error| ShiftedNrmse {
        error,
        shift: 0,
        per_channel: [error, error],
        channels: None,
    };
    Classification {
        error_a: nrmse(0.05),
        error_b: nrmse(0.9),
        output_range: 1.0,
        acf: AcfPeak {
            value: 0.99,
            lag: Some(200),
        },
        class,
        strict_class: None,
    }
}

fn result(
    initial: InitialCondition,
    class: Option<AttractorClass>,
    face: u8,
    trace: bool,
    phase: f64,
) -> ClosedLoopResult {
    let steps = 4000;
    let tail = (0..1000)
        .map(|t| {
            let t = t as f64 * 0.05 + phase;
            [1.0 + 0.4 * t.sin(), 1.0 + 0.3 * (2.0 * t).cos()]
        })
        .collect();
    let face_mask = Face::from_label(face)
        .unwrap()
        .nodes()
        .iter()
        .fold(0u64, |m, &n| m | (1 << n));
    let trace = if trace {
        (0..steps)
            .step_by(20)
            .map(|s| {
                let t = s as f64 * 0.01 + phase;
                TracePoint {
                    step: s,
                    y: [t.sin(), t.cos()],
                    com: [0.001 * s as f64, 0.1 * t.sin(), 0.2],
                    // On `face`, or a two-node contact (no face).
                    touch: if s % 200 < 100 { face_mask } else { 0b11 },
                }
            })
            .collect()
    } else {
        Vec::new()
    };
    ClosedLoopResult {
        initial,
        stiffness: None,
        retrain: None,
        overrides: Default::default(),
        steps,
        clipping: Clipping::AfterDivergence { min: 0.2, max: 2.0 },
        clipped: false,
        clip_triggered: false,
        clipped_fraction: 0.0,
        diverged: None,
        initial_bottom_face: Some(face),
        final_bottom_face: Some(face),
        distance: 0.1,
        speed: 0.01,
        path_length: 0.2,
        classification: class.map(classification),
        among: None,
        y1_maxima: Vec::new(),
        y1_minima: Vec::new(),
        tail,
        trace,
        physics_steps: 100_000,
        drive_touch: Vec::new(),
        early_stop: None,
        parameter: None,
        continued: Vec::new(),
        lyapunov: None,
    }
}

fn assert_written(dir: &Path, stem: &str) -> String {
    for ext in ["png", "svg"] {
        let path = dir.join(format!("{stem}.{ext}"));
        let len = std::fs::metadata(&path)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
            .len();
        assert!(len > 0, "{} is empty", path.display());
    }
    std::fs::read_to_string(dir.join(format!("{stem}.svg"))).unwrap()
}

const NOTE: &str = "clipping: after divergence 0.2..2.0, 80000 steps";

#[test]
fn faces_figure_has_a_row_per_attractor() {
    let dir = tempfile::tempdir().unwrap();
    let rest = |face| InitialCondition::Rest { face };
    let mut diverged = result(rest(5), None, 5, false, 0.0);
    diverged.diverged = Some(ClosedLoopDivergence {
        step: 123,
        reason: "|y| > max_output".into(),
    });
    diverged.tail.clear();
    let mut empty = result(rest(6), Some(AttractorClass::Periodic), 6, false, 0.0);
    empty.tail.clear();
    let results = vec![
        result(rest(17), Some(AttractorClass::A), 17, false, 0.0),
        result(rest(3), Some(AttractorClass::FixedPoint), 3, false, 0.0),
        result(rest(1), Some(AttractorClass::A), 1, false, 0.5),
        result(rest(2), Some(AttractorClass::B), 2, false, 0.0),
        result(rest(4), None, 4, false, 0.0),
        diverged,
        empty,
    ];
    let faces = [17, 3, 1, 2, 4, 5, 6];
    faces_figures(dir.path(), &faces, &results, &[], NOTE).unwrap();
    let svg = assert_written(dir.path(), "attractors");
    assert!(svg.contains("Attractor A: faces 17, 1"), "row title");
    assert!(svg.contains("Attractor B: face 2"));
    assert!(svg.contains("Fixed point @ face 3"));
    assert!(svg.contains("diverged at step 123"));
    assert!(svg.contains("no outputs"));
    assert!(svg.contains(NOTE));
    // A first, then B, then the rest.
    let pos = |s: &str| svg.find(s).unwrap();
    assert!(pos("Attractor A:") < pos("Attractor B:"));
    assert!(pos("Attractor B:") < pos("Fixed point @ face 3"));

    assert!(faces_figures(dir.path(), &faces[..2], &results, &[], NOTE).is_err());
    // With a catalogue, each row names its loops' numbers; a wrong count is refused.
    let catalog = [Some(1), Some(4), Some(2), Some(3), None, None, None];
    let numbered = tempfile::tempdir().unwrap();
    faces_figures(numbered.path(), &faces, &results, &catalog, NOTE).unwrap();
    let svg = assert_written(numbered.path(), "attractors");
    assert!(svg.contains("Attractor A #1 #2: faces 17, 1"), "row title");
    assert!(svg.contains("Attractor B #3: face 2"));
    assert!(svg.contains("Fixed point @ face 3 #4"));
    assert!(faces_figures(dir.path(), &faces, &results, &catalog[..2], NOTE).is_err());
    let empty_dir = tempfile::tempdir().unwrap();
    faces_figures(empty_dir.path(), &[], &[], &[], NOTE).unwrap();
    assert_written(empty_dir.path(), "attractors");
}

#[test]
fn persistence_figures_with_and_without_trace() {
    let a = InitialCondition::Trained {
        target: TargetId::A,
    };
    let b = InitialCondition::Trained {
        target: TargetId::B,
    };
    let dir = tempfile::tempdir().unwrap();
    let results = vec![
        result(a, Some(AttractorClass::A), 1, true, 0.0),
        result(b, Some(AttractorClass::B), 2, true, 1.0),
    ];
    persistence_figures(dir.path(), &results, &[], NOTE).unwrap();
    let svg = assert_written(dir.path(), "persistence_outputs");
    assert!(svg.contains("s_A^I") && svg.contains("s_B^I"));
    assert_written(dir.path(), "persistence_plane");
    assert_written(dir.path(), "persistence_com");

    let dir = tempfile::tempdir().unwrap();
    let results = vec![
        result(a, Some(AttractorClass::A), 1, false, 0.0),
        result(b, Some(AttractorClass::FixedPoint), 2, false, 1.0),
    ];
    persistence_figures(dir.path(), &results, &[], NOTE).unwrap();
    assert_written(dir.path(), "persistence_outputs");
    assert_written(dir.path(), "persistence_plane");
    assert!(!dir.path().join("persistence_com.png").exists());
}

fn level(n: usize, with_faces: bool, next_box: bool) -> BasinLevel {
    let coords: Vec<f64> = (0..n)
        .map(|i| {
            if n == 1 {
                0.5
            } else {
                i as f64 / (n - 1) as f64
            }
        })
        .collect();
    let classes = (0..n)
        .map(|qi| {
            (0..n)
                .map(|pi| ((qi + 2 * pi + 1) % 8) as i64 - 1)
                .collect()
        })
        .collect();
    let faces = if with_faces {
        (0..n)
            .map(|qi| {
                (0..n)
                    .map(|pi| ((qi * n + pi) % 22 != 5).then_some(((qi + pi) % 20 + 1) as u8))
                    .collect()
            })
            .collect()
    } else {
        Vec::new()
    };
    BasinLevel {
        ps: coords.clone(),
        qs: coords,
        classes,
        faces,
        next_box: next_box.then_some(([0.2, 0.4], [0.6, 0.8])),
        targets: Vec::new(),
        catalog: crate::ClassIds::new(),
    }
}

#[test]
fn basin_figure_levels_of_any_size() {
    let dir = tempfile::tempdir().unwrap();
    let levels = vec![
        level(1, true, false),
        level(8, true, true),
        level(120, true, true),
        level(5, false, false),
    ];
    basin_figures(dir.path(), &levels, NOTE).unwrap();
    let svg = assert_written(dir.path(), "basin");
    assert!(svg.contains("level 2: attractor class (120 x 120)"));
    assert!(svg.contains("fixed point") && svg.contains("unclassified"));

    let mut bad = level(4, true, false);
    bad.classes[2].pop();
    assert!(basin_figures(dir.path(), &[bad], NOTE).is_err());
    let mut bad = level(4, true, false);
    bad.faces.pop();
    assert!(basin_figures(dir.path(), &[bad], NOTE).is_err());

    let dir = tempfile::tempdir().unwrap();
    basin_figures(dir.path(), &[], NOTE).unwrap();
    assert_written(dir.path(), "basin");
}

#[test]
fn basin_cell_extents_are_midpoints() {
    assert_eq!(
        cell_extents(&[0.0, 1.0, 3.0]),
        vec![(-0.5, 0.5), (0.5, 2.0), (2.0, 4.0)]
    );
    assert_eq!(cell_extents(&[2.0]), vec![(1.5, 2.5)]);
    assert!(cell_extents(&[]).is_empty());
}

#[test]
fn switch_figures_with_and_without_trace() {
    let a = InitialCondition::Trained {
        target: TargetId::A,
    };
    let dir = tempfile::tempdir().unwrap();
    let results = vec![
        result(a, Some(AttractorClass::A), 1, true, 0.0),
        result(a, Some(AttractorClass::B), 2, true, 0.3),
    ];
    switch_figures(dir.path(), &results, &[1000, 2500], NOTE).unwrap();
    let svg = assert_written(dir.path(), "switch");
    assert!(svg.contains("unperturbed") && svg.contains("perturbed"));
    assert_written(dir.path(), "switch_com");

    let dir = tempfile::tempdir().unwrap();
    let results = vec![
        result(a, Some(AttractorClass::A), 1, false, 0.0),
        result(a, None, 2, false, 0.3),
    ];
    switch_figures(dir.path(), &results, &[1000], NOTE).unwrap();
    assert_written(dir.path(), "switch");
    assert!(!dir.path().join("switch_com.svg").exists());
}

#[test]
fn touch_masks_name_faces() {
    for face in Face::all() {
        let mask = face.nodes().iter().fold(0u64, |m, &n| m | (1 << n));
        assert_eq!(touch_face(mask), Some(face.label()));
    }
    assert_eq!(touch_face(0b11), None);
    assert_eq!(touch_face(0b1111), None);
    assert_eq!(touch_face(0b1000_0000_0000_0011), None);
}

#[test]
fn touch_figure_has_a_row_per_window() {
    let dir = tempfile::tempdir().unwrap();
    let (ps, qs) = (vec![0.67, 0.675, 0.68], vec![0.34, 0.35]);
    let windows = vec![[0, 50], [50, 600], [19_000, 20_000]];
    let rates = (0..3)
        .map(|w| {
            (0..2)
                .map(|q| {
                    (0..3)
                        .map(|p| {
                            // One missing grid point; otherwise rates from 0 to 1.
                            (!(w == 1 && q == 1 && p == 2))
                                .then(|| (0..12).map(|s| (s + p + q) as f64 / 14.0).collect())
                        })
                        .collect()
                })
                .collect()
        })
        .collect();
    let faces = vec![vec![vec![Some(6), None, Some(17)]; 2]; 3];
    let grid = TouchGrid {
        ps,
        qs,
        windows,
        rates,
        faces,
    };
    touch_figures(dir.path(), &grid, NOTE).unwrap();
    let svg = assert_written(dir.path(), "touch");
    assert!(svg.contains("steps 50..600: bottom face"));
    assert!(svg.contains("steps 19000..20000: touch rate per sensor"));
    let mut bad = grid.clone();
    bad.faces.pop();
    assert!(touch_figures(dir.path(), &bad, NOTE).is_err());
}

#[test]
fn spectra_and_bifurcation_example_figures() {
    let dir = tempfile::tempdir().unwrap();
    let sine: Vec<[f64; 2]> = (0..2000)
        .map(|t| {
            let s = t as f64 * 0.01;
            [(std::f64::consts::TAU * 3.0 * s).sin(), (0.7 * s).cos()]
        })
        .collect();
    let mut scratch = mfprc_reservoir::MetricScratch::default();
    let periodic = mfprc_attractor::output_spectra(&sine, 51, 1000, 0.01, &mut scratch).unwrap();
    let constant =
        mfprc_attractor::output_spectra(&[[1.0, 1.0]; 500], 51, 250, 0.01, &mut scratch).unwrap();
    let cases = vec![
        AttractorSpectra {
            label: "A".into(),
            job: 0,
            spectra: periodic,
        },
        AttractorSpectra {
            label: "fixed_point@4".into(),
            job: 7,
            spectra: constant,
        },
    ];
    spectra_figures(dir.path(), &cases, 0.95, 51, NOTE).unwrap();
    let svg = assert_written(dir.path(), "spectra");
    assert!(svg.contains("Attractor A (job 0)"));
    assert!(svg.contains("above delta_ACF 0.95"));
    assert!(svg.contains("constant (no ACF)"));
    assert!(svg.contains("dominant 3.00 Hz"));

    let a = result(
        InitialCondition::Trained {
            target: TargetId::A,
        },
        Some(AttractorClass::A),
        6,
        false,
        0.0,
    );
    let examples = vec![
        BifurcationExample {
            k_act: 360.0,
            results: [Some(a.clone()), None],
        },
        BifurcationExample {
            k_act: 390.5,
            results: [Some(a), None],
        },
    ];
    bifurcation_example_figures(dir.path(), 375.0, &examples, NOTE).unwrap();
    let svg = assert_written(dir.path(), "bifurcation-examples");
    assert!(svg.contains("k_act = 390.5 N/m"));
    assert!(svg.contains("from s_B^I: no result"));
}

#[test]
fn a_sweep_names_a_plans_targets() {
    let dir = tempfile::tempdir().unwrap();
    let dir = dir.path();
    // Three values of gravity, two faces: C (code 7) on the Moon, A then B on Earth.
    let map = crate::SweepMap {
        param: "gravity".into(),
        unit: "m/s^2".into(),
        values: vec![1.62, 5.0, 9.81],
        faces: vec![1, 8],
        classes: vec![vec![7, 7], vec![3, 6], vec![0, 1]],
        extrema: vec![
            vec![vec![0.5, 0.9], vec![0.4]],
            vec![vec![0.6], vec![]],
            vec![vec![0.2, 1.1], vec![0.7, 0.8]],
        ],
        targets: vec!["crawl".into(), "rock".into(), "moonwalk".into()],
        catalog: crate::ClassIds::new(),
    };
    crate::sweep_figures(dir, &map, "test").unwrap();
    let svg = assert_written(dir, "sweep");
    for name in ["crawl", "rock", "moonwalk", "periodic", "unclassified"] {
        assert!(svg.contains(name), "legend names {name}");
    }
    assert!(
        !svg.contains(">A<"),
        "no A and B for a plan with other names"
    );
}

#[test]
fn class_legends_name_the_catalogue_numbers() {
    assert_eq!(crate::with_ids("periodic", &[]), "periodic");
    assert_eq!(crate::with_ids("periodic", &[3, 5]), "periodic #3 #5");
    assert_eq!(crate::with_ids("A", &[1, 2, 4, 6, 9]), "A #1 #2 #4 +2");
    let dir = tempfile::tempdir().unwrap();
    let dir = dir.path();
    let map = crate::SweepMap {
        param: "gravity".into(),
        unit: "m/s^2".into(),
        values: vec![1.62, 9.81],
        faces: vec![1, 8],
        classes: vec![vec![3, 3], vec![0, 1]],
        extrema: vec![vec![vec![0.5], vec![0.4]], vec![vec![0.2], vec![0.7]]],
        targets: Vec::new(),
        catalog: crate::ClassIds::from([(0, vec![1]), (1, vec![2]), (3, vec![3, 7])]),
    };
    crate::sweep_figures(dir, &map, "test").unwrap();
    let svg = assert_written(dir, "sweep");
    for name in ["A #1", "B #2", "periodic #3 #7"] {
        assert!(svg.contains(name), "legend names {name}");
    }
    // A basin map's legend too, its levels' numbers together.
    let mut first = level(4, true, true);
    first.catalog = crate::ClassIds::from([(0, vec![1])]);
    let mut second = level(4, true, false);
    second.catalog = crate::ClassIds::from([(0, vec![6]), (2, vec![4])]);
    crate::basin_figures(dir, &[first, second], "test").unwrap();
    let svg = assert_written(dir, "basin");
    assert!(svg.contains("A #1 #6"), "levels' numbers merged");
    assert!(svg.contains("fixed point #4"));
}

/// Faces beyond the six-bar's 20 (a structure's hull) get colours of their own, distinct from
/// their neighbours' and from white (no face); the six-bar's 20 keep the palette.
#[test]
fn faces_beyond_twenty_have_colours_of_their_own() {
    use crate::style::face_color;
    let colours: Vec<_> = (21..=44).map(|f| face_color(Some(f))).collect();
    for pair in colours.windows(2) {
        assert_ne!(pair[0], pair[1]);
    }
    assert!(colours.iter().all(|c| *c != plotters::style::WHITE));
    assert_eq!(face_color(None), plotters::style::WHITE);
    assert_eq!(face_color(Some(7)), crate::style::FACE_PALETTE[6]);
}

#[test]
fn an_output_figure_names_a_flat_channel() {
    let target =
        mfprc_reservoir::Target::from_phenotype(&mfprc_reservoir::Phenotype::table2(), TargetId::A);
    let offset = target.channels[1].offset;
    let trace = |flat: bool| {
        let mut t = EvaluationTrace::default();
        for step in 20_000..26_000u64 {
            let d = target.at_step(step as i64 - 50);
            let y = [d[0], if flat { offset + 0.01 * d[1] } else { d[1] }];
            t.push(step, [0.0; 3], &[0.0], y, y);
        }
        t
    };
    assert_eq!(crate::reproduce::flat_note(&trace(false), &target), "");
    let note = crate::reproduce::flat_note(&trace(true), &target);
    assert!(note.starts_with(" (y2 flat: range "), "{note}");
    assert!(!note.contains("y1"), "{note}");
}
