//! The multifunctional readout: ridge regression `W = D R^T (R R^T + beta I)^-1` (paper
//! Sec. III B; reference `ridge`), its accumulation over several recorded segments, the
//! [`Readout`] applied at every closed-loop step, and the teacher-forced training error.
//!
//! `R` is 48 x N (one reservoir sample per column), `D` is 2 x N (the targets of the *next*
//! step, paired with the samples by the caller). Because `A = R R^T + beta I` is symmetric,
//! `W = D R^T A^-1` is computed as `W^T = A^-1 (R D^T)`: one 48 x 48 system with two right-hand
//! sides, never an explicit inverse. The segments of the multifunctional training set (`r_A`
//! then `r_B`) are added one after the other, so the two open-loop records are never copied
//! into one matrix.

use faer::linalg::matmul::matmul;
use faer::linalg::matmul::triangular::{self, BlockStructure};
use faer::linalg::solvers::Solve;
use faer::{Accum, Mat, MatRef, Par, Side};
use serde::{Deserialize, Serialize};

use crate::{RESERVOIR_DIM, ReservoirSample};

/// Largest accepted relative residual `||A x - b||_F / (||A||_F ||x||_F + ||b||_F)` of the
/// solved normal equations. A backward-stable solve of a 49 x 49 system gives about
/// `49 * 2^-52 = 1e-14`; anything above `1e-8` means the factorisation broke down.
const MAX_RELATIVE_RESIDUAL: f64 = 1e-8;

/// Samples per accumulation chunk: 1024 x 48 x 8 B = 384 KiB, within L2.
const GRAM_CHUNK: usize = 1024;

/// Ridge-regression settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RidgeConfig {
    /// Regularisation `beta`; the paper uses `0.01` (the default). Must be finite and `>= 0`.
    pub beta: f64,
    /// Fit an affine readout `y = W r + c` (default `false`, as in the paper and the
    /// reference). With a bias the regression runs on the augmented samples `[r; 1]`, so `W` is
    /// 2 x 49, and the same `beta I` (49 x 49) regularises the bias weight too: the formula is
    /// applied literally to the augmented `R`. With N = 40 000 samples the bias entry of the
    /// Gram matrix is N, so the shrinkage of the bias is negligible.
    pub bias: bool,
}

impl Default for RidgeConfig {
    fn default() -> Self {
        RidgeConfig {
            beta: 0.01,
            bias: false,
        }
    }
}

/// Why a ridge fit (or a training diagnostic) failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RidgeError {
    /// `samples.len() != targets.len()` in one segment.
    #[error("{samples} reservoir samples but {targets} targets")]
    LengthMismatch {
        /// Number of reservoir samples given.
        samples: usize,
        /// Number of targets given.
        targets: usize,
    },
    /// Nothing was accumulated.
    #[error("no training samples")]
    Empty,
    /// A reservoir sample holds NaN or an infinity; `index` counts over all added segments.
    #[error("reservoir sample {index} is not finite")]
    NonFiniteSample {
        /// Position of the first offending sample, over all segments added so far.
        index: usize,
    },
    /// A target holds NaN or an infinity; `index` counts over all added segments.
    #[error("target {index} is not finite")]
    NonFiniteTarget {
        /// Position of the first offending target, over all segments added so far.
        index: usize,
    },
    /// All inputs are finite but the Gram matrix overflowed.
    #[error("gram matrix overflowed (reservoir values too large)")]
    Overflow,
    /// `beta` is negative or not finite.
    #[error("ridge parameter beta = {0} must be finite and non-negative")]
    InvalidBeta(f64),
    /// Neither Cholesky nor pivoted LU gave an accurate solution.
    #[error("ridge system is ill-conditioned (relative residual {residual:e})")]
    IllConditioned {
        /// The relative residual reached (may be NaN or infinite).
        residual: f64,
    },
    /// A target channel is constant, so its range-normalised error is undefined.
    #[error("target channel {channel} is constant, its range is zero")]
    ConstantTarget {
        /// 0-based channel.
        channel: usize,
    },
}

/// Which factorisation solved the normal equations.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum RidgeSolver {
    /// `A = L L^T`: the normal case (`A` is symmetric positive definite whenever `beta > 0`).
    Cholesky,
    /// LU with partial pivoting: used when Cholesky meets a non-positive pivot (`beta = 0`
    /// with rank-deficient `R`, or rounding on a nearly singular `A`).
    PartialPivotLu,
}

/// A linear readout `y = W r + c` (`c = 0` unless fitted with a bias).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Readout {
    /// Rows of `W`: `weights[c][i]` multiplies `r_{i+1}` in output channel `c`.
    #[serde(with = "weight_rows")]
    pub weights: [[f64; RESERVOIR_DIM]; 2],
    /// The bias `c` (zero without a bias term).
    pub bias: [f64; 2],
}

impl Readout {
    /// The all-zero readout.
    pub fn zeros() -> Self {
        Readout {
            weights: [[0.0; RESERVOIR_DIM]; 2],
            bias: [0.0; 2],
        }
    }

    /// `y = W r + c`; allocation-free, summed in index order.
    #[inline]
    pub fn apply(&self, r: &ReservoirSample) -> [f64; 2] {
        let mut y = self.bias;
        for (out, row) in y.iter_mut().zip(&self.weights) {
            *out += row.iter().zip(r).map(|(w, x)| w * x).sum::<f64>();
        }
        y
    }

    /// Frobenius norm of `W` (bias excluded), as the reference's `W_fro_norm`.
    pub fn frobenius_norm(&self) -> f64 {
        self.weights
            .as_flattened()
            .iter()
            .map(|w| w * w)
            .sum::<f64>()
            .sqrt()
    }

    /// Largest `|W_ij|` (bias excluded), as the reference's `W_max_abs`.
    pub fn max_abs_weight(&self) -> f64 {
        self.weights
            .as_flattened()
            .iter()
            .fold(0.0, |m, w| m.max(w.abs()))
    }
}

/// Serialises the two 48-weight rows as sequences (serde's array impls stop at 32).
mod weight_rows {
    use serde::{Deserialize, Deserializer, Serialize, Serializer, de::Error};

    use crate::RESERVOIR_DIM;

    pub fn serialize<S: Serializer>(
        rows: &[[f64; RESERVOIR_DIM]; 2],
        s: S,
    ) -> Result<S::Ok, S::Error> {
        [&rows[0][..], &rows[1][..]].serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(
        d: D,
    ) -> Result<[[f64; RESERVOIR_DIM]; 2], D::Error> {
        let [r0, r1] = <[Vec<f64>; 2]>::deserialize(d)?;
        let row = |v: Vec<f64>| -> Result<[f64; RESERVOIR_DIM], D::Error> {
            let n = v.len();
            v.try_into().map_err(|_| {
                D::Error::custom(format!(
                    "readout row has {n} weights, expected {RESERVOIR_DIM}"
                ))
            })
        };
        Ok([row(r0)?, row(r1)?])
    }
}

/// The result of a fit: the readout plus how it was obtained.
#[derive(Clone, Debug, PartialEq)]
pub struct RidgeFit {
    /// The fitted readout.
    pub readout: Readout,
    /// The factorisation that produced it.
    pub solver: RidgeSolver,
    /// `||A x - b||_F / (||A||_F ||x||_F + ||b||_F)` of the solved system.
    pub relative_residual: f64,
    /// Number of training samples N.
    pub samples: usize,
}

/// Accumulates `R R^T` and `R D^T` over any number of segments, then solves.
///
/// Reusable: [`RidgeAccumulator::clear`] keeps all buffers, so repeated fits allocate only inside
/// the 49 x 49 factorisation.
///
/// Cost: the Gram matrix is accumulated with faer's triangular matrix product, which computes
/// only the lower triangle of `R R^T` (48 * 49 / 2 = 1176 instead of 2304 products per sample);
/// `R D^T` is a second, 2-column product over the same segment. Finiteness is checked on the
/// results, not on the inputs: a NaN or infinity anywhere in `r_t` makes `sum_t r_ti^2` on the
/// Gram diagonal NaN or infinite, and one in `d_t` makes `sum_t r_ti d_tj` NaN (`0 * inf` is NaN
/// too), so the check costs 48 + 96 comparisons instead of a pass over the data; only on failure
/// are the inputs scanned to name the offending sample.
#[derive(Clone, Debug)]
pub struct RidgeAccumulator {
    config: RidgeConfig,
    /// Lower triangle (diagonal included) of `sum_t r_t r_t^T`; the upper part is unused.
    gram: Mat<f64>,
    /// `sum_t r_t d_t^T` (48 x 2).
    cross: Mat<f64>,
    /// `sum_t r_t`, only maintained with a bias.
    sum_samples: [f64; RESERVOIR_DIM],
    /// `sum_t d_t`, only maintained with a bias.
    sum_targets: [f64; 2],
    count: usize,
    /// Set when a segment was rejected after being accumulated; cleared by `clear`.
    poisoned: Option<RidgeError>,
    system: Mat<f64>,
    rhs: Mat<f64>,
    solution: Mat<f64>,
    residual: Mat<f64>,
}

impl RidgeAccumulator {
    /// An empty accumulator for `config`.
    pub fn new(config: RidgeConfig) -> Self {
        let p = RESERVOIR_DIM + usize::from(config.bias);
        RidgeAccumulator {
            config,
            gram: Mat::zeros(RESERVOIR_DIM, RESERVOIR_DIM),
            cross: Mat::zeros(RESERVOIR_DIM, 2),
            sum_samples: [0.0; RESERVOIR_DIM],
            sum_targets: [0.0; 2],
            count: 0,
            poisoned: None,
            system: Mat::zeros(p, p),
            rhs: Mat::zeros(p, 2),
            solution: Mat::zeros(p, 2),
            residual: Mat::zeros(p, 2),
        }
    }

    /// The configuration this accumulator fits with.
    pub fn config(&self) -> &RidgeConfig {
        &self.config
    }

    /// Number of samples accumulated so far.
    pub fn len(&self) -> usize {
        self.count
    }

    /// Whether nothing has been accumulated.
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// Forgets all samples (and a previous rejection), keeping the buffers.
    pub fn clear(&mut self) {
        self.gram.fill(0.0);
        self.cross.fill(0.0);
        self.sum_samples = [0.0; RESERVOIR_DIM];
        self.sum_targets = [0.0; 2];
        self.count = 0;
        self.poisoned = None;
    }

    /// Adds one segment: `samples[k]` is a column of `R`, `targets[k]` the matching column of
    /// `D`. After an error other than [`RidgeError::LengthMismatch`] the accumulator is
    /// poisoned (every later call returns that error) until [`RidgeAccumulator::clear`].
    pub fn add(
        &mut self,
        samples: &[ReservoirSample],
        targets: &[[f64; 2]],
    ) -> Result<(), RidgeError> {
        if let Some(err) = &self.poisoned {
            return Err(err.clone());
        }
        if samples.len() != targets.len() {
            return Err(RidgeError::LengthMismatch {
                samples: samples.len(),
                targets: targets.len(),
            });
        }
        let n = samples.len();
        if n == 0 {
            return Ok(());
        }
        // Chunks small enough to stay in L2 between the two products, so R is read from
        // memory once (the 2-column product alone is memory-bound).
        for (samples, targets) in samples.chunks(GRAM_CHUNK).zip(targets.chunks(GRAM_CHUNK)) {
            let k = samples.len();
            let r = MatRef::from_column_major_slice(samples.as_flattened(), RESERVOIR_DIM, k);
            let d = MatRef::from_column_major_slice(targets.as_flattened(), 2, k);
            triangular::matmul(
                self.gram.as_mut(),
                BlockStructure::TriangularLower,
                Accum::Add,
                r,
                BlockStructure::Rectangular,
                r.transpose(),
                BlockStructure::Rectangular,
                1.0,
                Par::Seq,
            );
            matmul(
                self.cross.as_mut(),
                Accum::Add,
                r,
                d.transpose(),
                1.0,
                Par::Seq,
            );
        }
        if self.config.bias {
            for (sample, target) in samples.iter().zip(targets) {
                for (sum, x) in self.sum_samples.iter_mut().zip(sample) {
                    *sum += x;
                }
                self.sum_targets[0] += target[0];
                self.sum_targets[1] += target[1];
            }
        }
        let finite = (0..RESERVOIR_DIM).all(|i| self.gram[(i, i)].is_finite())
            && (0..RESERVOIR_DIM)
                .all(|i| self.cross[(i, 0)].is_finite() && self.cross[(i, 1)].is_finite())
            && self
                .sum_samples
                .iter()
                .chain(&self.sum_targets)
                .all(|x| x.is_finite());
        if !finite {
            let err = self.culprit(samples, targets);
            self.poisoned = Some(err.clone());
            return Err(err);
        }
        self.count += n;
        Ok(())
    }

    /// Names the first non-finite input of a rejected segment (error path only).
    fn culprit(&self, samples: &[ReservoirSample], targets: &[[f64; 2]]) -> RidgeError {
        if let Some(k) = samples
            .iter()
            .position(|s| s.iter().any(|x| !x.is_finite()))
        {
            RidgeError::NonFiniteSample {
                index: self.count + k,
            }
        } else if let Some(k) = targets
            .iter()
            .position(|t| t.iter().any(|x| !x.is_finite()))
        {
            RidgeError::NonFiniteTarget {
                index: self.count + k,
            }
        } else {
            RidgeError::Overflow
        }
    }

    /// Solves `(R R^T + beta I) W^T = R D^T` for everything accumulated: Cholesky of the
    /// (augmented) Gram matrix, falling back to partial-pivot LU if Cholesky meets a
    /// non-positive pivot. The solution is accepted only if it is finite and its relative
    /// residual is at most `1e-8`; otherwise [`RidgeError::IllConditioned`]. Never panics.
    pub fn fit(&mut self) -> Result<RidgeFit, RidgeError> {
        if let Some(err) = &self.poisoned {
            return Err(err.clone());
        }
        let beta = self.config.beta;
        if !(beta.is_finite() && beta >= 0.0) {
            return Err(RidgeError::InvalidBeta(beta));
        }
        if self.count == 0 {
            return Err(RidgeError::Empty);
        }
        let n = RESERVOIR_DIM;
        let p = n + usize::from(self.config.bias);
        // Full symmetric system from the lower triangle (LU and the residual need both halves).
        for j in 0..n {
            for i in j..n {
                let g = self.gram[(i, j)];
                self.system[(i, j)] = g;
                self.system[(j, i)] = g;
            }
            self.system[(j, j)] += beta;
            self.rhs[(j, 0)] = self.cross[(j, 0)];
            self.rhs[(j, 1)] = self.cross[(j, 1)];
        }
        if self.config.bias {
            for i in 0..n {
                self.system[(n, i)] = self.sum_samples[i];
                self.system[(i, n)] = self.sum_samples[i];
            }
            self.system[(n, n)] = self.count as f64 + beta;
            self.rhs[(n, 0)] = self.sum_targets[0];
            self.rhs[(n, 1)] = self.sum_targets[1];
        }
        self.solution.copy_from(&self.rhs);
        let solver = match self.system.llt(Side::Lower) {
            Ok(llt) => {
                llt.solve_in_place(self.solution.as_mut());
                RidgeSolver::Cholesky
            }
            Err(_) => {
                self.system
                    .partial_piv_lu()
                    .solve_in_place(self.solution.as_mut());
                RidgeSolver::PartialPivotLu
            }
        };
        self.residual.copy_from(&self.rhs);
        matmul(
            self.residual.as_mut(),
            Accum::Add,
            self.system.as_ref(),
            self.solution.as_ref(),
            -1.0,
            Par::Seq,
        );
        let scale = self.system.norm_l2() * self.solution.norm_l2() + self.rhs.norm_l2();
        let relative_residual = self.residual.norm_l2() / scale;
        let solution_finite =
            (0..p).all(|i| self.solution[(i, 0)].is_finite() && self.solution[(i, 1)].is_finite());
        if !(solution_finite && relative_residual <= MAX_RELATIVE_RESIDUAL) {
            return Err(RidgeError::IllConditioned {
                residual: relative_residual,
            });
        }
        let mut readout = Readout::zeros();
        for (c, row) in readout.weights.iter_mut().enumerate() {
            for (i, w) in row.iter_mut().enumerate() {
                *w = self.solution[(i, c)];
            }
        }
        if self.config.bias {
            readout.bias = [self.solution[(n, 0)], self.solution[(n, 1)]];
        }
        Ok(RidgeFit {
            readout,
            solver,
            relative_residual,
            samples: self.count,
        })
    }
}

/// One-segment convenience: `W = D R^T (R R^T + beta I)^-1` for `R = samples`, `D = targets`.
pub fn fit_readout(
    samples: &[ReservoirSample],
    targets: &[[f64; 2]],
    config: &RidgeConfig,
) -> Result<RidgeFit, RidgeError> {
    let mut acc = RidgeAccumulator::new(*config);
    acc.add(samples, targets)?;
    acc.fit()
}

/// Teacher-forced one-step error per channel, as the reference's training diagnostic:
/// `E_c = sqrt(mean_t (y_c(t) - d_c(t))^2) / (max_t d_c - min_t d_c)` with `y(t) = W r(t) + c`
/// on the given samples (the reference reports it separately for the A and B halves).
pub fn teacher_forced_nrmse(
    readout: &Readout,
    samples: &[ReservoirSample],
    targets: &[[f64; 2]],
) -> Result<[f64; 2], RidgeError> {
    if samples.len() != targets.len() {
        return Err(RidgeError::LengthMismatch {
            samples: samples.len(),
            targets: targets.len(),
        });
    }
    if samples.is_empty() {
        return Err(RidgeError::Empty);
    }
    let mut squared = [0.0; 2];
    let mut low = [f64::INFINITY; 2];
    let mut high = [f64::NEG_INFINITY; 2];
    for (k, (r, d)) in samples.iter().zip(targets).enumerate() {
        let y = readout.apply(r);
        for c in 0..2 {
            if !d[c].is_finite() {
                return Err(RidgeError::NonFiniteTarget { index: k });
            }
            squared[c] += (y[c] - d[c]).powi(2);
            low[c] = low[c].min(d[c]);
            high[c] = high[c].max(d[c]);
        }
        if !(y[0].is_finite() && y[1].is_finite()) {
            return Err(RidgeError::NonFiniteSample { index: k });
        }
    }
    let n = samples.len() as f64;
    let mut out = [0.0; 2];
    for c in 0..2 {
        let range = high[c] - low[c];
        if range == 0.0 {
            return Err(RidgeError::ConstantTarget { channel: c });
        }
        out[c] = (squared[c] / n).sqrt() / range;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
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

    fn max_relative_error(
        w: &[[f64; RESERVOIR_DIM]; 2],
        reference: &[[f64; RESERVOIR_DIM]; 2],
    ) -> f64 {
        let scale = reference
            .as_flattened()
            .iter()
            .fold(0.0f64, |m, x| m.max(x.abs()));
        w.as_flattened()
            .iter()
            .zip(reference.as_flattened())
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
                    (0.37 * (i + 1.0) * (t + 1.0) + 0.1 * i).sin()
                        + 0.5 * (0.013 * t * (i + 2.0)).cos()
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
            weights: w0,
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
            weights: w0,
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
        assert!(
            (fit.readout.bias[0] - 0.7).abs() < 1e-9 && (fit.readout.bias[1] + 0.3).abs() < 1e-9
        );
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
        let err = serde_json::from_str::<Readout>(r#"{"weights":[[1.0],[2.0]],"bias":[0,0]}"#)
            .unwrap_err();
        assert!(
            err.to_string()
                .contains("readout row has 1 weights, expected 48"),
            "{err}"
        );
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
}
