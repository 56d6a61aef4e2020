//! Tests of `ridge`.

use super::*;

/// Small deterministic PRNG (SplitMix64) in [-0.5, 0.5).
fn noise(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64 - 0.5
}

fn random_samples(n: usize, seed: u64) -> Vec<ReservoirSample> {
    let mut state = seed;
    (0..n)
        .map(|_| std::array::from_fn(|i| noise(&mut state) + 0.01 * i as f64))
        .collect()
}

/// Independent solve: naive full normal equations, Gaussian elimination with partial pivoting.
fn normal_equation_solve(
    samples: &[ReservoirSample],
    targets: &[[f64; 2]],
    beta: f64,
) -> [[f64; RESERVOIR_DIM]; 2] {
    let n = RESERVOIR_DIM;
    let mut a = vec![vec![0.0; n + 2]; n];
    for (r, d) in samples.iter().zip(targets) {
        for i in 0..n {
            for j in 0..n {
                a[i][j] += r[i] * r[j];
            }
            a[i][n] += r[i] * d[0];
            a[i][n + 1] += r[i] * d[1];
        }
    }
    for (i, row) in a.iter_mut().enumerate() {
        row[i] += beta;
    }
    for col in 0..n {
        let pivot = (col..n)
            .max_by(|&x, &y| a[x][col].abs().total_cmp(&a[y][col].abs()))
            .unwrap();
        a.swap(col, pivot);
        let pivot_row = a[col].clone();
        for row in a.iter_mut().skip(col + 1) {
            let f = row[col] / pivot_row[col];
            for (x, p) in row[col..].iter_mut().zip(&pivot_row[col..]) {
                *x -= f * p;
            }
        }
    }
    let mut w = [[0.0; RESERVOIR_DIM]; 2];
    for c in 0..2 {
        for i in (0..n).rev() {
            let s: f64 = (i + 1..n).map(|k| a[i][k] * w[c][k]).sum();
            w[c][i] = (a[i][n + c] - s) / a[i][i];
        }
    }
    w
}

fn max_relative_error<R: AsRef<[f64]>>(w: &[Vec<f64>; 2], reference: &[R; 2]) -> f64 {
    let scale = reference
        .iter()
        .flat_map(|r| r.as_ref())
        .fold(0.0f64, |m, x| m.max(x.abs()));
    w.iter()
        .flatten()
        .zip(reference.iter().flat_map(|r| r.as_ref()))
        .map(|(a, b)| (a - b).abs() / scale)
        .fold(0.0, f64::max)
}

#[test]
fn matches_independent_normal_equation_solve() {
    let samples = random_samples(3000, 1);
    let mut state = 99u64;
    let targets: Vec<[f64; 2]> = (0..3000)
        .map(|_| [noise(&mut state) + 0.7, noise(&mut state)])
        .collect();
    let fit = fit_readout(&samples, &targets, &RidgeConfig::default()).unwrap();
    assert_eq!(fit.solver, RidgeSolver::Cholesky);
    assert!(fit.relative_residual < 1e-13, "{}", fit.relative_residual);
    let reference = normal_equation_solve(&samples, &targets, 0.01);
    let err = max_relative_error(&fit.readout.weights, &reference);
    assert!(err < 1e-9, "{err}");
    assert_eq!(fit.readout.bias, [0.0, 0.0]);
}

/// `R[i][t] = sin(0.37 (i+1)(t+1) + 0.1 i) + 0.5 cos(0.013 t (i+2))`, N = 1000, and
/// `D = [0.3 sin(0.05 t) + 0.6, 0.2 cos(0.021 t + 1) + 0.8]`: W from numpy 2
/// (`np.linalg.solve(R @ R.T + 0.01 I, R @ D.T).T`).
fn numpy_case() -> (Vec<ReservoirSample>, Vec<[f64; 2]>) {
    let samples = (0..1000)
        .map(|t| {
            let t = t as f64;
            std::array::from_fn(|i| {
                let i = i as f64;
                (0.37 * (i + 1.0) * (t + 1.0) + 0.1 * i).sin() + 0.5 * (0.013 * t * (i + 2.0)).cos()
            })
        })
        .collect();
    let targets = (0..1000)
        .map(|t| {
            let t = t as f64;
            [
                0.3 * (0.05 * t).sin() + 0.6,
                0.2 * (0.021 * t + 1.0).cos() + 0.8,
            ]
        })
        .collect();
    (samples, targets)
}

#[test]
fn matches_numpy() {
    let (samples, targets) = numpy_case();
    let fit = fit_readout(&samples, &targets, &RidgeConfig::default()).unwrap();
    let w = &fit.readout.weights;
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * 0.0763;
    for (got, want) in w[0][..4].iter().zip([
        0.01612665194646086,
        0.022712265419108722,
        -0.07620171252707875,
        -0.006627268668844382,
    ]) {
        assert!(close(*got, want), "{got} vs {want}");
    }
    for (got, want) in w[1][45..].iter().zip([
        0.0012008314672941334,
        0.0014863886603154921,
        0.0017434275441951547,
    ]) {
        assert!(close(*got, want), "{got} vs {want}");
    }
    assert!((fit.readout.frobenius_norm() - 0.14320667419721334).abs() < 1e-10);
    let e = teacher_forced_nrmse(&fit.readout, &samples, &targets).unwrap();
    assert!(
        (e[0] - 1.050687823558911).abs() < 1e-9 && (e[1] - 2.0020228876953206).abs() < 1e-9,
        "{e:?}"
    );

    let with_bias = RidgeConfig {
        bias: true,
        ..RidgeConfig::default()
    };
    let fit = fit_readout(&samples, &targets, &with_bias).unwrap();
    assert!((fit.readout.bias[0] - 0.6011284317952037).abs() < 1e-9);
    assert!((fit.readout.bias[1] - 0.7936194773688228).abs() < 1e-9);
    assert!((fit.readout.weights[0][0] - 0.004289172667132284).abs() < 1e-9);
}

#[test]
fn recovers_an_exact_linear_map() {
    let samples = random_samples(500, 7);
    let mut state = 3u64;
    let w0: [[f64; RESERVOIR_DIM]; 2] =
        std::array::from_fn(|_| std::array::from_fn(|_| 4.0 * noise(&mut state)));
    let readout0 = Readout {
        weights: w0.map(|row| row.to_vec()),
        bias: [0.0; 2],
    };
    let targets: Vec<[f64; 2]> = samples.iter().map(|r| readout0.apply(r)).collect();
    let config = RidgeConfig {
        beta: 1e-12,
        bias: false,
    };
    let fit = fit_readout(&samples, &targets, &config).unwrap();
    assert!(max_relative_error(&fit.readout.weights, &w0) < 1e-9);

    // With a bias: D = W0 R + c.
    let readout1 = Readout {
        weights: w0.map(|row| row.to_vec()),
        bias: [0.7, -0.3],
    };
    let targets: Vec<[f64; 2]> = samples.iter().map(|r| readout1.apply(r)).collect();
    let fit = fit_readout(
        &samples,
        &targets,
        &RidgeConfig {
            bias: true,
            ..config
        },
    )
    .unwrap();
    assert!(max_relative_error(&fit.readout.weights, &w0) < 1e-9);
    assert!((fit.readout.bias[0] - 0.7).abs() < 1e-9 && (fit.readout.bias[1] + 0.3).abs() < 1e-9);
}

#[test]
fn segments_accumulate_like_one_matrix() {
    let samples = random_samples(2000, 5);
    let targets: Vec<[f64; 2]> = samples
        .iter()
        .map(|r| [r[0] * 2.0 + r[3], r[47] - r[10]])
        .collect();
    let whole = fit_readout(&samples, &targets, &RidgeConfig::default()).unwrap();
    let mut acc = RidgeAccumulator::new(RidgeConfig::default());
    acc.add(&samples[..1200], &targets[..1200]).unwrap();
    acc.add(&samples[1200..], &targets[1200..]).unwrap();
    assert_eq!(acc.len(), 2000);
    let split = acc.fit().unwrap();
    assert!(max_relative_error(&split.readout.weights, &whole.readout.weights) < 1e-12);
    // Reuse after clear.
    acc.clear();
    assert!(acc.is_empty());
    assert_eq!(acc.fit(), Err(RidgeError::Empty));
    acc.add(&samples, &targets).unwrap();
    assert_eq!(acc.fit().unwrap().readout, whole.readout);
}

#[test]
fn non_finite_input_is_a_typed_error() {
    let mut samples = random_samples(100, 2);
    let targets = vec![[0.5, 0.5]; 100];
    samples[42][17] = f64::NAN;
    let mut acc = RidgeAccumulator::new(RidgeConfig::default());
    acc.add(&samples[..10], &targets[..10]).unwrap();
    let err = acc.add(&samples[10..], &targets[10..]).unwrap_err();
    assert_eq!(err, RidgeError::NonFiniteSample { index: 42 });
    assert_eq!(err.to_string(), "reservoir sample 42 is not finite");
    // Poisoned until cleared.
    assert_eq!(acc.fit(), Err(RidgeError::NonFiniteSample { index: 42 }));
    acc.clear();
    samples[42][17] = 0.0;
    let mut bad_targets = targets.clone();
    bad_targets[7][1] = f64::INFINITY;
    assert_eq!(
        acc.add(&samples, &bad_targets),
        Err(RidgeError::NonFiniteTarget { index: 7 })
    );
    samples[3][0] = 1e300;
    assert_eq!(
        fit_readout(&samples, &targets, &RidgeConfig::default()),
        Err(RidgeError::Overflow)
    );
    samples[3][0] = 0.0;
    assert_eq!(
        fit_readout(&samples[..3], &targets, &RidgeConfig::default()),
        Err(RidgeError::LengthMismatch {
            samples: 3,
            targets: 100
        })
    );
    assert_eq!(
        fit_readout(
            &samples,
            &targets,
            &RidgeConfig {
                beta: -1.0,
                bias: false
            }
        ),
        Err(RidgeError::InvalidBeta(-1.0))
    );
}

#[test]
fn singular_system_without_regularisation() {
    // Every sample is the same vector: R R^T has rank 1, beta = 0.
    let samples = vec![[0.5; RESERVOIR_DIM]; 100];
    let targets = vec![[1.0, 2.0]; 100];
    let result = fit_readout(
        &samples,
        &targets,
        &RidgeConfig {
            beta: 0.0,
            bias: false,
        },
    );
    match result {
        Err(RidgeError::IllConditioned { .. }) => {}
        // LU may still find an exact solution of the consistent rank-1 system.
        Ok(fit) => {
            assert_eq!(fit.solver, RidgeSolver::PartialPivotLu);
            let y = fit.readout.apply(&samples[0]);
            assert!((y[0] - 1.0).abs() < 1e-6 && (y[1] - 2.0).abs() < 1e-6);
        }
        Err(other) => panic!("{other}"),
    }
    // The same with the paper's beta is fine.
    let fit = fit_readout(&samples, &targets, &RidgeConfig::default()).unwrap();
    assert_eq!(fit.solver, RidgeSolver::Cholesky);
}

#[test]
fn readout_serde_round_trip() {
    let samples = random_samples(300, 9);
    let targets: Vec<[f64; 2]> = samples.iter().map(|r| [r[1], r[2]]).collect();
    let readout = fit_readout(&samples, &targets, &RidgeConfig::default())
        .unwrap()
        .readout;
    let json = serde_json::to_string(&readout).unwrap();
    assert_eq!(serde_json::from_str::<Readout>(&json).unwrap(), readout);
    // A readout of another dimension reads as such; where it meets a body, its dimension is
    // checked against the body's (a subject's readout: `Subject::decode`).
    let other: Readout = serde_json::from_str(r#"{"weights":[[1.0],[2.0]],"bias":[0,0]}"#).unwrap();
    assert_eq!(other.dim(), 1);
}

#[test]
fn teacher_forced_errors() {
    let readout = Readout::zeros();
    let samples = random_samples(10, 1);
    assert_eq!(
        teacher_forced_nrmse(&readout, &samples, &[[0.5, 0.5]; 10]),
        Err(RidgeError::ConstantTarget { channel: 0 })
    );
    let targets: Vec<[f64; 2]> = (0..10).map(|k| [k as f64, 1.0 - k as f64]).collect();
    let e = teacher_forced_nrmse(&readout, &samples, &targets).unwrap();
    // y = 0: rms(0..9) / 9 and rms(1..-8) / 9.
    let rms0 = ((0..10).map(|k| (k * k) as f64).sum::<f64>() / 10.0).sqrt() / 9.0;
    assert!((e[0] - rms0).abs() < 1e-15);
}

/// Another body's reservoir (18 channels: a triangular prism's 9 cables) is fitted at its own
/// dimension: an exact linear map is recovered, with and without a bias, across segments.
#[test]
fn any_dimension_recovers_an_exact_linear_map() {
    let dim = 18;
    let mut state = 11u64;
    let columns: Vec<f64> = (0..400 * dim)
        .map(|i| noise(&mut state) + 0.02 * (i % dim) as f64)
        .collect();
    let w0: [Vec<f64>; 2] = std::array::from_fn(|_| (0..dim).map(|_| noise(&mut state)).collect());
    for bias in [[0.0, 0.0], [0.4, -1.1]] {
        let truth = Readout {
            weights: w0.clone(),
            bias,
        };
        let targets: Vec<[f64; 2]> = columns.chunks(dim).map(|r| truth.apply(r)).collect();
        let config = RidgeConfig {
            beta: 1e-12,
            bias: bias != [0.0, 0.0],
        };
        let mut acc = RidgeAccumulator::with_dim(config, dim);
        acc.add_columns(&columns[..150 * dim], &targets[..150])
            .unwrap();
        acc.add_columns(&columns[150 * dim..], &targets[150..])
            .unwrap();
        let fit = acc.fit().unwrap();
        assert_eq!(fit.readout.dim(), dim);
        assert!(max_relative_error(&fit.readout.weights, &w0) < 1e-9);
        for c in 0..2 {
            assert!((fit.readout.bias[c] - bias[c]).abs() < 1e-8, "{bias:?}");
        }
        let teacher = teacher_forced_nrmse_columns(&fit.readout, &columns, &targets).unwrap();
        assert!(teacher.iter().all(|e| *e < 1e-9), "{teacher:?}");
    }
    let mut acc = RidgeAccumulator::with_dim(RidgeConfig::default(), dim);
    assert_eq!(
        acc.add_columns(&columns[..dim * 3 + 1], &[[0.0; 2]; 3]),
        Err(RidgeError::LengthMismatch {
            samples: 3,
            targets: 3
        })
    );
}

/// The six-bar's fit is the same computation whichever entry point feeds it: `add` on
/// 48-arrays and `add_columns` on their flat columns give the same bits.
#[test]
fn columns_and_arrays_fit_the_same_bits() {
    let samples = random_samples(2500, 5);
    let targets: Vec<[f64; 2]> = samples.iter().map(|r| [r[3] - r[40], r[7] * 0.5]).collect();
    let mut arrays = RidgeAccumulator::new(RidgeConfig::default());
    arrays.add(&samples, &targets).unwrap();
    let mut columns = RidgeAccumulator::with_dim(RidgeConfig::default(), RESERVOIR_DIM);
    columns
        .add_columns(samples.as_flattened(), &targets)
        .unwrap();
    let (a, b) = (arrays.fit().unwrap(), columns.fit().unwrap());
    let bits = |r: &Readout| {
        r.weights
            .iter()
            .flatten()
            .map(|w| w.to_bits())
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&a.readout), bits(&b.readout));
}

#[test]
fn readouts_with_unequal_rows_are_refused() {
    let json = r#"{"weights":[[1.0,2.0],[3.0]],"bias":[0.0,0.0]}"#;
    let err = serde_json::from_str::<Readout>(json)
        .unwrap_err()
        .to_string();
    assert!(err.contains("readout rows have 2 and 1 weights"), "{err}");
    let json = r#"{"weights":[[1.0,2.0],[3.0,4.0]],"bias":[0.0,0.5]}"#;
    let readout: Readout = serde_json::from_str(json).unwrap();
    assert_eq!(readout.apply(&[1.0, 1.0]), [3.0, 7.5]);
}
