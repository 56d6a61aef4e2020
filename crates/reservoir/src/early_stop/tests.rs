//! The detector on synthetic bodies: a stopped state, a turning and drifting orbit of
//! non-integer period, a quasi-periodic signal, a decaying oscillation, bad parameters.

use super::*;

/// A body whose shape follows `phase` (and `phase2`), on the floor at `com_x`, turned by `yaw`.
fn observation(phase: f64, phase2: f64, com_x: f64, yaw: f64) -> Observation {
    let mut o = Observation {
        com: [com_x, 0.0, 0.1],
        ..Observation::default()
    };
    for n in 0..NODE_COUNT {
        let a = n as f64 * 0.5 + 0.05 * phase.sin() + 0.02 * phase2.sin();
        let (x, y) = (0.1 * a.cos(), 0.1 * a.sin());
        o.nodes[n] = [
            o.com[0] + yaw.cos() * x - yaw.sin() * y,
            o.com[1] + yaw.sin() * x + yaw.cos() * y,
            0.1 + 0.01 * (phase + n as f64).cos(),
        ];
    }
    o
}

fn output(phase: f64, phase2: f64) -> [f64; 2] {
    [
        1.0 + 0.3 * phase.sin() + 0.3 * phase2.sin(),
        1.0 + 0.2 * phase.cos(),
    ]
}

#[test]
fn a_stopped_state_is_a_fixed_point() {
    let mut d = Detector::new(EarlyStop::default());
    let o = observation(0.0, 0.0, 0.0, 0.0);
    for _ in 0..2500 {
        d.record(&o, [1.0, 1.2]);
    }
    let found = d.identify().expect("a fixed point");
    assert_eq!(found.record.kind, IdentifiedKind::FixedPoint);
    assert_eq!(found.at(79_999).y, [1.0, 1.2]);
    assert_eq!(found.at(79_999).com, o.com);
}

#[test]
fn a_non_integer_period_with_drift_and_yaw_is_found_and_continued() {
    let (period, drift, yaw_rate) = (137.3, 1e-4, 2e-4);
    let omega = std::f64::consts::TAU / period;
    let mut d = Detector::new(EarlyStop::default());
    for i in 0..3000 {
        let t = i as f64;
        // A circle: the body turns with its heading, and moves along it.
        let o = observation(omega * t, 0.0, 0.0, yaw_rate * t);
        let mut o2 = o;
        let r = drift / yaw_rate;
        let (cx, cy) = (r * (yaw_rate * t).sin(), r * (1.0 - (yaw_rate * t).cos()));
        for n in &mut o2.nodes {
            n[0] += cx;
            n[1] += cy;
        }
        o2.com = [cx, cy, o.com[2]];
        d.record(&o2, output(omega * t, 0.0));
    }
    let found = d.identify().expect("a periodic orbit");
    assert_eq!(found.record.kind, IdentifiedKind::Periodic);
    assert!(
        (found.record.period - period).abs() < 0.02,
        "{:?}",
        found.record
    );
    assert!((found.record.yaw_per_period - yaw_rate * period).abs() < 1e-4);
    for s in [5000usize, 20_000, 79_999] {
        let c = found.at(s);
        let t = s as f64;
        // The phase drifts with the period's error; the amplitude does not.
        let y = output(omega * t, 0.0);
        let amp = |v: [f64; 2]| ((v[0] - 1.0) / 0.3).hypot((v[1] - 1.0) / 0.2);
        assert!((amp(c.y) - amp(y)).abs() < 1e-3, "{s}: {:?} vs {y:?}", c.y);
        // The centre of mass stays on the circle of radius drift / yaw rate.
        let r = drift / yaw_rate;
        let on_circle = c.com[0].hypot(c.com[1] - r);
        assert!((on_circle - r).abs() < 1e-3 * r, "{s}: {:?}", c.com);
    }
}

#[test]
fn a_quasi_periodic_signal_is_not_identified() {
    let mut d = Detector::new(EarlyStop::default());
    // Two incommensurate frequencies (their ratio is the golden mean).
    let golden = (1.0 + 5f64.sqrt()) / 2.0;
    for i in 0..12_000 {
        let t = i as f64;
        let w = t * std::f64::consts::TAU / 101.0;
        let v = w / golden;
        d.record(&observation(w, 3.0 * v, 0.0, 0.0), output(w, 3.0 * v));
    }
    assert!(d.identify().is_none());
}

#[test]
fn a_slowly_decaying_oscillation_is_not_identified() {
    // Its periods agree within the tolerances, but it is on its way to a fixed point.
    let mut d = Detector::new(EarlyStop::default());
    let omega = std::f64::consts::TAU / 80.0;
    for i in 0..4000 {
        let t = i as f64;
        let a = 0.05 * (-t / 40_000.0).exp();
        let y = [1.0 + a * (omega * t).sin(), 1.0 + a * (omega * t).cos()];
        d.record(&observation(0.0, 0.0, 0.0, 0.0), y);
    }
    assert!(d.identify().is_none());
}

#[test]
fn bad_parameters_name_their_field() {
    let e = EarlyStop {
        min_period: 3000,
        ..EarlyStop::default()
    };
    assert_eq!(e.validate().unwrap_err().0, "early_stop.min_period");
    let e = EarlyStop {
        output_tolerance: f64::NAN,
        ..EarlyStop::default()
    };
    assert_eq!(e.validate().unwrap_err().0, "early_stop.output_tolerance");
}

/// A structure's detector (room for `MAX_NODES`, its own nodes first, the rest zero) finds
/// what the six-bar's finds on the same 12 nodes, bit for bit: the padding changes no
/// mismatch, yaw or interpolation. A 6-node body's orbit is found too.
#[test]
fn a_structures_detector_finds_the_same_orbit() {
    let (period, yaw_rate) = (137.3, 2e-4);
    let omega = std::f64::consts::TAU / period;
    let mut six: Detector = Detector::new(EarlyStop::default());
    let mut wide: Detector<MAX_NODES> = Detector::new(EarlyStop::default());
    let mut small: Detector<MAX_NODES> = Detector::new(EarlyStop::default());
    for i in 0..3000 {
        let t = i as f64;
        let o = observation(omega * t, 0.0, 0.0, yaw_rate * t);
        let y = output(omega * t, 0.0);
        six.record(&o, y);
        wide.record_nodes(&o.nodes, o.com, &o.touch, y);
        small.record_nodes(&o.nodes[..6], o.com, &o.touch[..6], y);
    }
    let (a, b) = (six.identify().unwrap(), wide.identify().unwrap());
    assert_eq!(a.record, b.record);
    for s in [5000usize, 79_999] {
        let (ca, cb) = (a.at(s), b.at(s));
        assert_eq!((ca.y, ca.com), (cb.y, cb.com));
        assert_eq!(&ca.touch[..], &cb.touch[..NODE_COUNT]);
    }
    let c = small.identify().expect("a 6-node orbit");
    assert_eq!(c.record.kind, IdentifiedKind::Periodic);
    assert!((c.record.period - period).abs() < 0.02, "{:?}", c.record);
}
