//! The multifunctional readout: ridge regression `W = D R^T (R R^T + beta I)^-1` (paper
//! Sec. III B; reference `ridge`), its accumulation over several recorded segments, the
//! [`Readout`] applied at every closed-loop step, and the teacher-forced training error.
//!
//! `R` is 48 x N (one reservoir sample per column), `D` is 2 x N (the targets of the *next*
//! step, paired with the samples by the caller). Because `A = R R^T + beta I` is symmetric,
//! `W = D R^T A^-1` is computed as `W^T = A^-1 (R D^T)`: one 48 x 48 system with two right-hand
//! sides, never an explicit inverse. Any other body's reservoir works the same way at its own
//! dimension ([`RidgeAccumulator::with_dim`], [`RidgeAccumulator::add_columns`]): 48 is the
//! six-bar's, the default, and the dimension is a run-time number, so the six-bar's fits are
//! the same computation at 48 whichever entry point fed them. The segments of the multifunctional training set (`r_A`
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
    /// Rows of `W`, one weight per reservoir channel (48 for the six-bar): `weights[c][i]`
    /// multiplies `r_{i+1}` in output channel `c`. Both rows have the same length.
    #[serde(with = "weight_rows")]
    pub weights: [Vec<f64>; 2],
    /// The bias `c` (zero without a bias term).
    pub bias: [f64; 2],
}

impl Readout {
    /// The all-zero readout of the six-bar's 48 channels.
    pub fn zeros() -> Self {
        Readout::zeros_of(RESERVOIR_DIM)
    }

    /// The all-zero readout of `dim` reservoir channels.
    pub fn zeros_of(dim: usize) -> Self {
        Readout {
            weights: [vec![0.0; dim], vec![0.0; dim]],
            bias: [0.0; 2],
        }
    }

    /// Reservoir channels it reads.
    pub fn dim(&self) -> usize {
        self.weights[0].len()
    }

    /// `y = W r + c`; allocation-free, summed in index order. `r` has [`Readout::dim`]
    /// values.
    #[inline]
    pub fn apply(&self, r: &[f64]) -> [f64; 2] {
        let mut y = self.bias;
        for (out, row) in y.iter_mut().zip(&self.weights) {
            *out += row.iter().zip(r).map(|(w, x)| w * x).sum::<f64>();
        }
        y
    }

    /// Frobenius norm of `W` (bias excluded), as the reference's `W_fro_norm`.
    pub fn frobenius_norm(&self) -> f64 {
        self.weights
            .iter()
            .flatten()
            .map(|w| w * w)
            .sum::<f64>()
            .sqrt()
    }

    /// Largest `|W_ij|` (bias excluded), as the reference's `W_max_abs`.
    pub fn max_abs_weight(&self) -> f64 {
        self.weights
            .iter()
            .flatten()
            .fold(0.0, |m, w| m.max(w.abs()))
    }
}

/// Serialises the two weight rows as sequences (the bytes of the fixed 48-weight rows they
/// were before any other dimension existed); reading refuses rows of unequal or zero length.
mod weight_rows {
    use serde::{Deserialize, Deserializer, Serialize, Serializer, de::Error};

    pub fn serialize<S: Serializer>(rows: &[Vec<f64>; 2], s: S) -> Result<S::Ok, S::Error> {
        [&rows[0][..], &rows[1][..]].serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<[Vec<f64>; 2], D::Error> {
        let [r0, r1] = <[Vec<f64>; 2]>::deserialize(d)?;
        if r0.is_empty() || r0.len() != r1.len() {
            return Err(D::Error::custom(format!(
                "readout rows have {} and {} weights, expected the same number, at least one",
                r0.len(),
                r1.len()
            )));
        }
        Ok([r0, r1])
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
    /// Reservoir channels per sample.
    dim: usize,
    /// Lower triangle (diagonal included) of `sum_t r_t r_t^T`; the upper part is unused.
    gram: Mat<f64>,
    /// `sum_t r_t d_t^T` (48 x 2).
    cross: Mat<f64>,
    /// `sum_t r_t`, only maintained with a bias.
    sum_samples: Vec<f64>,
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
    /// An empty accumulator for `config` and the six-bar's 48 channels.
    pub fn new(config: RidgeConfig) -> Self {
        RidgeAccumulator::with_dim(config, RESERVOIR_DIM)
    }

    /// An empty accumulator for `config` and samples of `dim` channels (at least 1).
    pub fn with_dim(config: RidgeConfig, dim: usize) -> Self {
        assert!(dim > 0, "a reservoir has at least one channel");
        let p = dim + usize::from(config.bias);
        RidgeAccumulator {
            config,
            dim,
            gram: Mat::zeros(dim, dim),
            cross: Mat::zeros(dim, 2),
            sum_samples: vec![0.0; dim],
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
        self.sum_samples.fill(0.0);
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
        assert_eq!(
            self.dim, RESERVOIR_DIM,
            "48-channel samples need a 48-channel fit"
        );
        self.add_columns(samples.as_flattened(), targets)
    }

    /// [`RidgeAccumulator::add`] for samples of this accumulator's dimension, one after the
    /// other in `columns` (`R` column-major: `columns.len()` is `dim` times the number of
    /// targets).
    pub fn add_columns(&mut self, columns: &[f64], targets: &[[f64; 2]]) -> Result<(), RidgeError> {
        if let Some(err) = &self.poisoned {
            return Err(err.clone());
        }
        let dim = self.dim;
        if columns.len() != dim * targets.len() {
            return Err(RidgeError::LengthMismatch {
                samples: columns.len() / dim,
                targets: targets.len(),
            });
        }
        let n = targets.len();
        if n == 0 {
            return Ok(());
        }
        // Chunks small enough to stay in L2 between the two products, so R is read from
        // memory once (the 2-column product alone is memory-bound).
        for (samples, targets) in columns
            .chunks(GRAM_CHUNK * dim)
            .zip(targets.chunks(GRAM_CHUNK))
        {
            let k = targets.len();
            let r = MatRef::from_column_major_slice(samples, dim, k);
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
            for (sample, target) in columns.chunks(dim).zip(targets) {
                for (sum, x) in self.sum_samples.iter_mut().zip(sample) {
                    *sum += x;
                }
                self.sum_targets[0] += target[0];
                self.sum_targets[1] += target[1];
            }
        }
        let finite = (0..dim).all(|i| self.gram[(i, i)].is_finite())
            && (0..dim).all(|i| self.cross[(i, 0)].is_finite() && self.cross[(i, 1)].is_finite())
            && self
                .sum_samples
                .iter()
                .chain(&self.sum_targets)
                .all(|x| x.is_finite());
        if !finite {
            let err = self.culprit(columns, targets);
            self.poisoned = Some(err.clone());
            return Err(err);
        }
        self.count += n;
        Ok(())
    }

    /// Names the first non-finite input of a rejected segment (error path only).
    fn culprit(&self, columns: &[f64], targets: &[[f64; 2]]) -> RidgeError {
        if let Some(k) = columns
            .chunks(self.dim)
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
        let n = self.dim;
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
        let mut readout = Readout::zeros_of(n);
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
    teacher_forced_nrmse_columns(readout, samples.as_flattened(), targets)
}

/// [`teacher_forced_nrmse`] for samples of the readout's dimension, one after the other in
/// `columns`.
pub fn teacher_forced_nrmse_columns(
    readout: &Readout,
    columns: &[f64],
    targets: &[[f64; 2]],
) -> Result<[f64; 2], RidgeError> {
    let dim = readout.dim();
    if columns.len() != dim * targets.len() {
        return Err(RidgeError::LengthMismatch {
            samples: columns.len() / dim,
            targets: targets.len(),
        });
    }
    if targets.is_empty() {
        return Err(RidgeError::Empty);
    }
    let samples = columns.chunks(dim);
    let mut squared = [0.0; 2];
    let mut low = [f64::INFINITY; 2];
    let mut high = [f64::NEG_INFINITY; 2];
    for (k, (r, d)) in samples.zip(targets).enumerate() {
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
    let n = targets.len() as f64;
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
mod tests;
