//! The behaviour difference `F2` between the open-loop reservoir records `r_A` and `r_B`
//! (paper Sec. III C; reference `behavior_difference`).
//!
//! # Definition (as implemented, following the reference)
//!
//! 1. Take the final `W = min(window, len_A, len_B)` samples of each record (default 5000) and
//!    set `S = min(max_shift, W / 2)` (default 500) and `n = W - S` (default 4500).
//! 2. z-score each of the 48 dimensions (another body's own number, through
//!    [`behavior_difference_columns`]) of each record separately over its `W` samples:
//!    `z(t) = (r(t) - mean) / std` with the population standard deviation. A dimension that is
//!    constant over the window (std = 0) has `z = 0` (the reference would produce NaN).
//! 3. For `s = 0..=S` compare `z_A(t)` with `z_B(t + s)`, `t = 0..n`:
//!    * `rmse(s) = sqrt( (1 / (48 n)) sum_j sum_t (z_Aj(t) - z_Bj(t+s))^2 )`;
//!    * `range_norm(s) = mean_j sqrt( (1/n) sum_t (z_Aj(t) - z_Bj(t+s))^2 ) / range_j`, with
//!      `range_j = max_t z_Aj(t) - min_t z_Aj(t)` over the same `t = 0..n` (Appendix C style).
//!      Dimensions with `range_j = 0` (constant in A) are left out of the mean; if all are, 0.
//! 4. Each normalisation is minimised over `s` separately (smallest `s` on ties).
//!
//! The paper does not say which normalisation `F2` uses. The default is [`BehaviorNormalisation::Rmse`]:
//! z-scores already normalise every dimension by its spread, so a further division by the
//! z-range (which for a z-score is just a shape factor, about 2 sqrt 2 for a sinusoid and larger
//! for spiky signals) adds no information, while it down-weights exactly the dimensions with
//! sharp transients (contacts) that distinguish gaits; the plain RMSE of z-scores is also the
//! reading closest to the paper's "NRMSE between z_A(t) and z_B(t + dt)". The reference
//! reports both for the paper's Table 1 phenotype (`rmse` 1.4121, `range_norm` 0.3310, both at shift 152), and both
//! are always computed here.
//!
//! # Computation
//!
//! Expanding `sum_t (a(t) - b(t+s))^2 = sum_t a(t)^2 + sum_t b(t+s)^2 - 2 c(s)` leaves the cross
//! term `c_j(s) = sum_{t<n} z_Aj(t) z_Bj(t+s)` as the only O(n) work per shift and dimension
//! (501 x 4500 x 48 = 1.1e8 products done directly). The cross terms are cross-correlations,
//! computed by FFT of length `N`, the smallest `2^a 3^b 5^c >= W` (5000 itself): with `z_Aj` zero-padded beyond `n` and
//! `z_Bj` beyond `W`, `t + s <= W - 1 < N`, so the circular correlation equals the linear one.
//! Per pair of dimensions (j, j'): one forward FFT of `z_Aj + i z_Bj` yields both spectra
//! (`A(k) = (U(k) + conj U(-k)) / 2`, `B(k) = (U(k) - conj U(-k)) / 2i`), the same for `j'`, and
//! since `c_j` and `c_j'` are real, a single inverse FFT of `conj(A_j) B_j + i conj(A_j') B_j'`
//! returns `c_j + i c_j'`: 72 transforms of 5000 points for all 48 dimensions. The
//! `sum_t z_Bj(t+s)^2` are sliding sums.
//!
//! The FFT and the expanded form carry a rounding error of about `1e-12` of the z-score energy,
//! which only affects which of two near-equal shifts is chosen; the reported values are
//! recomputed directly (plain sums of squared differences) at the chosen shifts, so identical
//! series give exactly 0.

use std::sync::Arc;

use rustfft::Fft;
use rustfft::num_complex::Complex;
use serde::{Deserialize, Serialize};

use crate::metrics::scratch::BehaviorBuffers;
use crate::metrics::{MetricError, MetricScratch, min_max, squared_distance, sum_of_squares};
use crate::{RESERVOIR_DIM, ReservoirSample};

/// How the shifted difference of the z-scored records is normalised (module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BehaviorNormalisation {
    /// RMSE over all dimensions and time of the z-score difference (default).
    #[default]
    Rmse,
    /// Per-dimension RMSE divided by the z-range of A, averaged over dimensions.
    RangeNorm,
}

/// Settings of `F2`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BehaviorDifferenceConfig {
    /// Final samples of each record used (paper: 5000 steps).
    pub window: usize,
    /// Largest shift `s` (reference: 500; also capped at `window / 2`).
    pub max_shift: usize,
    /// Which value [`BehaviorDifference::value`] reports (default RMSE, see module docs).
    pub normalisation: BehaviorNormalisation,
}

impl Default for BehaviorDifferenceConfig {
    fn default() -> Self {
        BehaviorDifferenceConfig {
            window: 5000,
            max_shift: 500,
            normalisation: BehaviorNormalisation::Rmse,
        }
    }
}

/// A minimised error and the shift that minimises it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShiftedError {
    /// The minimum.
    pub value: f64,
    /// The minimising shift.
    pub shift: usize,
}

/// Both normalisations of the behaviour difference, with the window actually used.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BehaviorDifference {
    /// `min_s rmse(s)`.
    pub rmse: ShiftedError,
    /// `min_s range_norm(s)`.
    pub range_norm: ShiftedError,
    /// Samples per record used (`W`).
    pub window: usize,
    /// Largest shift searched (`S`).
    pub max_shift: usize,
}

impl BehaviorDifference {
    /// The value under `normalisation`.
    pub fn value(&self, normalisation: BehaviorNormalisation) -> f64 {
        match normalisation {
            BehaviorNormalisation::Rmse => self.rmse.value,
            BehaviorNormalisation::RangeNorm => self.range_norm.value,
        }
    }
}

/// `F2` of the two open-loop records (module docs). The records may differ in length; each
/// contributes its final `window` samples.
pub fn behavior_difference(
    r_a: &[ReservoirSample],
    r_b: &[ReservoirSample],
    config: &BehaviorDifferenceConfig,
    scratch: &mut MetricScratch,
) -> Result<BehaviorDifference, MetricError> {
    behavior_difference_columns(
        r_a.as_flattened(),
        r_b.as_flattened(),
        RESERVOIR_DIM,
        config,
        scratch,
    )
}

/// [`behavior_difference`] for another body's reservoir: each record holds its samples of
/// `dim` channels one after the other. At `dim` = 48 this is the six-bar's computation, bit
/// for bit. Panics if `dim` is 0 or does not divide a record's length.
pub fn behavior_difference_columns(
    r_a: &[f64],
    r_b: &[f64],
    dim: usize,
    config: &BehaviorDifferenceConfig,
    scratch: &mut MetricScratch,
) -> Result<BehaviorDifference, MetricError> {
    assert!(
        dim > 0 && r_a.len().is_multiple_of(dim) && r_b.len().is_multiple_of(dim),
        "records of whole {dim}-channel samples"
    );
    let (len_a, len_b) = (r_a.len() / dim, r_b.len() / dim);
    if len_a == 0 {
        return Err(MetricError::Empty {
            series: "reservoir A",
        });
    }
    if len_b == 0 {
        return Err(MetricError::Empty {
            series: "reservoir B",
        });
    }
    let window = config.window.min(len_a).min(len_b);
    if window == 0 {
        return Err(MetricError::Empty {
            series: "behaviour window",
        });
    }
    let max_shift = config.max_shift.min(window / 2);
    let n = window - max_shift;
    let shifts = max_shift + 1;
    let buffers = &mut scratch.behavior;
    z_score(r_a, dim, window, "reservoir A", buffers, Side::A)?;
    z_score(r_b, dim, window, "reservoir B", buffers, Side::B)?;

    buffers.cross.clear();
    buffers.cross.resize(dim * shifts, 0.0);
    buffers.energy_b.clear();
    buffers.energy_b.resize(dim * shifts, 0.0);
    let fft_len = crate::metrics::fast_fft_len(window);
    let (forward, inverse) = scratch.fft.get(fft_len);
    for j in (0..dim).step_by(2) {
        let paired = j + 1 < dim;
        cross_correlate_pair(buffers, j, paired, window, n, shifts, &forward, &inverse);
    }
    let (energy_a, range) = (&mut buffers.energy_a, &mut buffers.range);
    energy_a.clear();
    energy_a.resize(dim, 0.0);
    range.clear();
    range.resize(dim, 0.0);
    for j in 0..dim {
        let a = &buffers.z_a[j * window..j * window + n];
        let b = &buffers.z_b[j * window..(j + 1) * window];
        energy_a[j] = sum_of_squares(a);
        let (low, high) = min_max(a);
        range[j] = high - low;
        let energy = &mut buffers.energy_b[j * shifts..(j + 1) * shifts];
        let mut sliding = sum_of_squares(&b[..n]);
        for (s, e) in energy.iter_mut().enumerate() {
            *e = sliding;
            if s + 1 < shifts {
                sliding += b[s + n] * b[s + n] - b[s] * b[s];
            }
        }
    }
    let ranged_dims = range.iter().filter(|&&r| r > 0.0).count();
    let nf = n as f64;
    let mut best_rmse = (f64::INFINITY, 0usize);
    let mut best_range_norm = (f64::INFINITY, 0usize);
    for s in 0..shifts {
        let mut total = 0.0;
        let mut normalised = 0.0;
        for j in 0..dim {
            let k = j * shifts + s;
            let squared = (energy_a[j] + buffers.energy_b[k] - 2.0 * buffers.cross[k]).max(0.0);
            total += squared;
            if range[j] > 0.0 {
                normalised += (squared / nf).sqrt() / range[j];
            }
        }
        let rmse = (total / (dim as f64 * nf)).sqrt();
        let range_norm = if ranged_dims > 0 {
            normalised / ranged_dims as f64
        } else {
            0.0
        };
        if rmse < best_rmse.0 {
            best_rmse = (rmse, s);
        }
        if range_norm < best_range_norm.0 {
            best_range_norm = (range_norm, s);
        }
    }

    // Exact values at the chosen shifts.
    let squared_difference = |j: usize, s: usize| -> f64 {
        let a = &buffers.z_a[j * window..j * window + n];
        let b = &buffers.z_b[j * window + s..j * window + s + n];
        squared_distance(a, b)
    };
    let s = best_rmse.1;
    let total: f64 = (0..dim).map(|j| squared_difference(j, s)).sum();
    let rmse = (total / (dim as f64 * nf)).sqrt();
    let s = best_range_norm.1;
    let range_norm = if ranged_dims > 0 {
        (0..dim)
            .filter(|&j| range[j] > 0.0)
            .map(|j| (squared_difference(j, s) / nf).sqrt() / range[j])
            .sum::<f64>()
            / ranged_dims as f64
    } else {
        0.0
    };
    Ok(BehaviorDifference {
        rmse: ShiftedError {
            value: rmse,
            shift: best_rmse.1,
        },
        range_norm: ShiftedError {
            value: range_norm,
            shift: best_range_norm.1,
        },
        window,
        max_shift,
    })
}

/// Writes `c_d(s) = sum_{t<n} z_Ad(t) z_Bd(t+s)`, `s = 0..shifts`, for dimensions `d = j, j+1`
/// into `buffers.cross` (module docs, "Computation"); for `j` alone when not `paired` (the
/// last of an odd number of dimensions; its partner's spectrum is then zero).
#[allow(clippy::too_many_arguments)]
fn cross_correlate_pair(
    buffers: &mut BehaviorBuffers,
    j: usize,
    paired: bool,
    window: usize,
    n: usize,
    shifts: usize,
    forward: &Arc<dyn Fft<f64>>,
    inverse: &Arc<dyn Fft<f64>>,
) {
    let fft_len = forward.len();
    let zero = Complex::new(0.0, 0.0);
    let scratch_len = forward
        .get_inplace_scratch_len()
        .max(inverse.get_inplace_scratch_len());
    buffers.fft_scratch.resize(scratch_len, zero);
    for (d, spectrum) in [&mut buffers.spectrum_j, &mut buffers.spectrum_k]
        .into_iter()
        .enumerate()
    {
        if d == 1 && !paired {
            spectrum.clear();
            spectrum.resize(fft_len, zero);
            continue;
        }
        let a = &buffers.z_a[(j + d) * window..(j + d) * window + n];
        let b = &buffers.z_b[(j + d) * window..(j + d + 1) * window];
        spectrum.clear();
        spectrum.extend(a.iter().zip(b).map(|(&at, &bt)| Complex::new(at, bt)));
        spectrum.extend(b[n..].iter().map(|&bt| Complex::new(0.0, bt)));
        spectrum.resize(fft_len, zero);
        forward.process_with_scratch(spectrum, &mut buffers.fft_scratch);
    }
    // conj(A(k)) B(k) from the packed spectrum U: with p = U(k), q = conj U(-k),
    // A = (p + q) / 2 and B = (p - q) / 2i, so conj(A) B = -i conj(p + q) (p - q) / 4.
    let correlation = |p: Complex<f64>, minus: Complex<f64>| -> Complex<f64> {
        let q = minus.conj();
        (p + q).conj() * (p - q) * Complex::new(0.0, -0.25)
    };
    buffers.cross_spectrum.clear();
    buffers.cross_spectrum.extend((0..fft_len).map(|k| {
        let minus_k = (fft_len - k) % fft_len;
        let x_j = correlation(buffers.spectrum_j[k], buffers.spectrum_j[minus_k]);
        let x_k = correlation(buffers.spectrum_k[k], buffers.spectrum_k[minus_k]);
        x_j + Complex::new(0.0, 1.0) * x_k
    }));
    inverse.process_with_scratch(&mut buffers.cross_spectrum, &mut buffers.fft_scratch);
    let norm = 1.0 / fft_len as f64;
    for s in 0..shifts {
        let c = buffers.cross_spectrum[s];
        buffers.cross[j * shifts + s] = c.re * norm;
        if paired {
            buffers.cross[(j + 1) * shifts + s] = c.im * norm;
        }
    }
}

/// Which record a z-score is for.
#[derive(Clone, Copy)]
enum Side {
    A,
    B,
}

/// z-scores the final `window` samples of `record` (`dim` channels each) per dimension into
/// the side's buffer, dimension-major (`out[j * window + t]`); constant dimensions become 0.
fn z_score(
    record: &[f64],
    dim: usize,
    window: usize,
    series: &'static str,
    buffers: &mut BehaviorBuffers,
    side: Side,
) -> Result<(), MetricError> {
    let start = record.len() / dim - window;
    let samples = || record[start * dim..].chunks(dim);
    let w = window as f64;
    let (mean, spread) = (&mut buffers.mean, &mut buffers.spread);
    mean.clear();
    mean.resize(dim, 0.0);
    for r in samples() {
        for (m, x) in mean.iter_mut().zip(r) {
            *m += x;
        }
    }
    // A NaN or infinity anywhere makes its dimension's sum non-finite; only then scan for it.
    if mean.iter().any(|m| !m.is_finite()) {
        let k = samples()
            .position(|r| r.iter().any(|x| !x.is_finite()))
            .unwrap_or(0);
        return Err(MetricError::NonFinite {
            series,
            index: start + k,
        });
    }
    mean.iter_mut().for_each(|m| *m /= w);
    spread.clear();
    spread.resize(dim, 0.0);
    for r in samples() {
        for ((v, x), m) in spread.iter_mut().zip(r).zip(mean.iter()) {
            *v += (x - m) * (x - m);
        }
    }
    // The variance becomes the standard deviation in place.
    spread.iter_mut().for_each(|v| *v = (*v / w).sqrt());
    let (mean, std) = (&buffers.mean, &buffers.spread);
    let out = match side {
        Side::A => &mut buffers.z_a,
        Side::B => &mut buffers.z_b,
    };
    out.clear();
    out.resize(dim * window, 0.0);
    // Transpose in blocks of 8 dimensions (one cache line of a sample) so each pass reads every
    // sample's line once and writes 8 contiguous streams.
    for block in (0..dim).step_by(8) {
        let dims = block..(block + 8).min(dim);
        for (t, r) in samples().enumerate() {
            for j in dims.clone() {
                // A constant dimension has no spread to normalise by: z = 0 rather than 0/0.
                out[j * window + t] = if std[j] > 0.0 {
                    (r[j] - mean[j]) / std[j]
                } else {
                    0.0
                };
            }
        }
    }
    Ok(())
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

    /// The reference's algorithm, literally (NaN-free variant for constant dimensions).
    fn direct(
        ra: &[ReservoirSample],
        rb: &[ReservoirSample],
        window: usize,
        max_shift: usize,
    ) -> (f64, usize, f64, usize) {
        let columns = |r: &[ReservoirSample]| r.iter().map(|x| x.to_vec()).collect::<Vec<_>>();
        direct_of(&columns(ra), &columns(rb), RESERVOIR_DIM, window, max_shift)
    }

    /// `direct` for samples of `dim` channels.
    fn direct_of(
        ra: &[Vec<f64>],
        rb: &[Vec<f64>],
        dim: usize,
        window: usize,
        max_shift: usize,
    ) -> (f64, usize, f64, usize) {
        let window = window.min(ra.len()).min(rb.len());
        let max_shift = max_shift.min(window / 2);
        let z = |r: &[Vec<f64>]| -> Vec<Vec<f64>> {
            let r = &r[r.len() - window..];
            (0..dim)
                .map(|j| {
                    let m = r.iter().map(|x| x[j]).sum::<f64>() / window as f64;
                    let sd =
                        (r.iter().map(|x| (x[j] - m).powi(2)).sum::<f64>() / window as f64).sqrt();
                    r.iter()
                        .map(|x| if sd > 0.0 { (x[j] - m) / sd } else { 0.0 })
                        .collect()
                })
                .collect()
        };
        let (za, zb) = (z(ra), z(rb));
        let n = window - max_shift;
        let rng: Vec<f64> = za
            .iter()
            .map(|d| {
                let d = &d[..n];
                d.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
                    - d.iter().cloned().fold(f64::INFINITY, f64::min)
            })
            .collect();
        let (mut b1, mut b2) = ((f64::INFINITY, 0), (f64::INFINITY, 0));
        for s in 0..=max_shift {
            let per_dim: Vec<f64> = (0..dim)
                .map(|j| {
                    (0..n)
                        .map(|t| (za[j][t] - zb[j][t + s]).powi(2))
                        .sum::<f64>()
                })
                .collect();
            let e1 = (per_dim.iter().sum::<f64>() / (n * dim) as f64).sqrt();
            let dims: Vec<usize> = (0..dim).filter(|&j| rng[j] > 0.0).collect();
            let e2 = dims
                .iter()
                .map(|&j| (per_dim[j] / n as f64).sqrt() / rng[j])
                .sum::<f64>()
                / dims.len() as f64;
            if e1 < b1.0 {
                b1 = (e1, s);
            }
            if e2 < b2.0 {
                b2 = (e2, s);
            }
        }
        (b1.0, b1.1, b2.0, b2.1)
    }

    /// A smooth-ish periodic record with period `period`: a random table per dimension, summed
    /// with a sine so dimensions differ in shape.
    fn periodic_record(len: usize, period: usize, delay: usize, seed: u64) -> Vec<ReservoirSample> {
        let mut state = seed;
        let table: Vec<[f64; RESERVOIR_DIM]> = (0..period)
            .map(|_| std::array::from_fn(|_| noise(&mut state)))
            .collect();
        (0..len)
            .map(|t| {
                let phase = (t + period - delay % period) % period;
                std::array::from_fn(|j| table[phase][j] + (j as f64) * 0.01)
            })
            .collect()
    }

    #[test]
    fn identical_series_are_zero_at_shift_zero() {
        let r = periodic_record(5000, 777, 0, 1);
        let f2 = behavior_difference(
            &r,
            &r,
            &BehaviorDifferenceConfig::default(),
            &mut MetricScratch::default(),
        )
        .unwrap();
        assert_eq!(
            f2.rmse,
            ShiftedError {
                value: 0.0,
                shift: 0
            }
        );
        assert_eq!(
            f2.range_norm,
            ShiftedError {
                value: 0.0,
                shift: 0
            }
        );
        assert_eq!((f2.window, f2.max_shift), (5000, 500));
    }

    #[test]
    fn shifted_copy_is_zero_at_that_shift() {
        // Period 625 divides the 5000-sample window, so both windows hold the same values and
        // z-score identically; r_B(t) = r_A(t - 123) gives z_B(t + 123) = z_A(t).
        let ra = periodic_record(6000, 625, 0, 2);
        let rb = periodic_record(7000, 625, 123, 2);
        // The final windows start at step 1000 of r_A and step 2000 of r_B, so
        // z_B(k + s) = z_A(k) needs 2000 + s - 123 = 1000 (mod 625): s = 373.
        let expected = 373;
        let f2 = behavior_difference(
            &ra,
            &rb,
            &BehaviorDifferenceConfig::default(),
            &mut MetricScratch::default(),
        )
        .unwrap();
        assert_eq!(f2.rmse.shift, expected);
        assert!(f2.rmse.value < 1e-12, "{f2:?}");
        assert_eq!(f2.range_norm.shift, expected);
        assert!(f2.range_norm.value < 1e-12, "{f2:?}");
    }

    #[test]
    fn matches_the_reference_algorithm() {
        let mut state = 11u64;
        let ra: Vec<ReservoirSample> = (0..400)
            .map(|t| {
                std::array::from_fn(|j| {
                    ((t as f64) * 0.05 * (1.0 + j as f64 * 0.1)).sin() + 0.3 * noise(&mut state)
                })
            })
            .collect();
        let mut rb: Vec<ReservoirSample> = (0..350)
            .map(|t| {
                std::array::from_fn(|j| {
                    ((t as f64) * 0.07 + j as f64).cos() + 0.3 * noise(&mut state)
                })
            })
            .collect();
        for r in rb.iter_mut() {
            r[5] = 0.55; // a constant dimension in B: z = 0
        }
        let mut scratch = MetricScratch::default();
        let config = BehaviorDifferenceConfig {
            window: 300,
            max_shift: 60,
            ..Default::default()
        };
        let f2 = behavior_difference(&ra, &rb, &config, &mut scratch).unwrap();
        let (e1, s1, e2, s2) = direct(&ra, &rb, 300, 60);
        assert_eq!((f2.rmse.shift, f2.range_norm.shift), (s1, s2));
        assert!((f2.rmse.value - e1).abs() < 1e-12 * e1);
        assert!((f2.range_norm.value - e2).abs() < 1e-12 * e2);
        assert_eq!(
            f2.value(BehaviorNormalisation::RangeNorm),
            f2.range_norm.value
        );
        // Short records: window and shift shrink.
        let f2 = behavior_difference(
            &ra[..50],
            &rb,
            &BehaviorDifferenceConfig::default(),
            &mut scratch,
        )
        .unwrap();
        assert_eq!((f2.window, f2.max_shift), (50, 25));
        assert!(f2.rmse.value.is_finite() && f2.range_norm.value.is_finite());
    }

    /// Another body's reservoir (18 channels, and an odd 5, whose last dimension has no
    /// partner in the paired FFT) matches the reference algorithm at its own dimension, and
    /// the six-bar's 48 give the same bits through either entry point.
    #[test]
    fn any_dimension_matches_the_reference_algorithm() {
        let mut state = 23u64;
        for dim in [18, 5] {
            let mut record = |len: usize, f: f64| -> Vec<Vec<f64>> {
                (0..len)
                    .map(|t| {
                        (0..dim)
                            .map(|j| {
                                (t as f64 * f * (1.0 + 0.2 * j as f64)).sin()
                                    + 0.2 * noise(&mut state)
                            })
                            .collect()
                    })
                    .collect()
            };
            let (ra, rb) = (record(420, 0.05), record(380, 0.06));
            let config = BehaviorDifferenceConfig {
                window: 300,
                max_shift: 60,
                ..Default::default()
            };
            let mut scratch = MetricScratch::default();
            let f2 =
                behavior_difference_columns(&ra.concat(), &rb.concat(), dim, &config, &mut scratch)
                    .unwrap();
            let (e1, s1, e2, s2) = direct_of(&ra, &rb, dim, 300, 60);
            assert_eq!((f2.rmse.shift, f2.range_norm.shift), (s1, s2), "dim {dim}");
            assert!((f2.rmse.value - e1).abs() < 1e-12 * e1, "dim {dim}");
            assert!((f2.range_norm.value - e2).abs() < 1e-12 * e2, "dim {dim}");
        }
        let ra = periodic_record(900, 97, 0, 3);
        let rb = periodic_record(900, 89, 4, 7);
        let mut scratch = MetricScratch::default();
        let config = BehaviorDifferenceConfig::default();
        let arrays = behavior_difference(&ra, &rb, &config, &mut scratch).unwrap();
        let (a, b) = (ra.as_flattened(), rb.as_flattened());
        let columns =
            behavior_difference_columns(a, b, RESERVOIR_DIM, &config, &mut scratch).unwrap();
        assert_eq!(arrays.rmse.value.to_bits(), columns.rmse.value.to_bits());
        assert_eq!(
            arrays.range_norm.value.to_bits(),
            columns.range_norm.value.to_bits()
        );
    }

    #[test]
    fn constant_dimension_in_a_is_nan_free() {
        let mut ra = periodic_record(1000, 97, 0, 5);
        let rb = periodic_record(1000, 97, 10, 6);
        for r in ra.iter_mut() {
            r[0] = 1.0;
        }
        let config = BehaviorDifferenceConfig {
            window: 1000,
            max_shift: 100,
            ..Default::default()
        };
        let f2 = behavior_difference(&ra, &rb, &config, &mut MetricScratch::default()).unwrap();
        let (e1, _, e2, _) = direct(&ra, &rb, 1000, 100);
        assert!((f2.rmse.value - e1).abs() < 1e-12 * e1);
        assert!((f2.range_norm.value - e2).abs() < 1e-12 * e2);
    }

    #[test]
    fn errors() {
        let mut scratch = MetricScratch::default();
        let r = periodic_record(10, 5, 0, 1);
        let config = BehaviorDifferenceConfig::default();
        assert_eq!(
            behavior_difference(&[], &r, &config, &mut scratch),
            Err(MetricError::Empty {
                series: "reservoir A"
            })
        );
        let mut bad = r.clone();
        bad[7][40] = f64::INFINITY;
        assert_eq!(
            behavior_difference(&r, &bad, &config, &mut scratch),
            Err(MetricError::NonFinite {
                series: "reservoir B",
                index: 7
            })
        );
    }
}
