//! Analysis metrics of the paper (Sec. III C, Appendix C) on recorded time series: the
//! time-shifted NRMSE against a target, the autocorrelation function, the locomotion distance
//! and path length, and the behaviour difference `F2`; plus their shared error type and the
//! reusable scratch space that keeps them allocation-free after the first call.

use std::sync::Arc;

use rustfft::{Fft, FftPlanner};

pub mod autocorrelation;
pub mod behavior_difference;
pub mod locomotion;
pub mod shifted_nrmse;

pub use autocorrelation::{AcfPeak, acf_peak, mean_acf};
pub use behavior_difference::{
    BehaviorDifference, BehaviorDifferenceConfig, BehaviorNormalisation, ShiftedError,
    behavior_difference,
};
pub use locomotion::{locomotion_distance, path_length};
pub use shifted_nrmse::{ShiftedNrmse, shifted_nrmse};

/// Why a metric could not be computed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MetricError {
    /// The series (or window) has no samples.
    #[error("{series} is empty")]
    Empty {
        /// Which input.
        series: &'static str,
    },
    /// A sample holds NaN or an infinity.
    #[error("{series} sample {index} is not finite")]
    NonFinite {
        /// Which input.
        series: &'static str,
        /// Position of the first offending sample in the slice given.
        index: usize,
    },
    /// The target is NaN/infinite somewhere in the compared window.
    #[error("target channel {channel} is not finite")]
    NonFiniteTarget {
        /// 0-based channel.
        channel: usize,
    },
    /// A target channel is constant over the compared window, so range normalisation divides
    /// by zero.
    #[error("target channel {channel} is constant over the window")]
    ConstantTarget {
        /// 0-based channel.
        channel: usize,
    },
    /// The requested lags do not fit the series.
    #[error("lags {min_lag}..={max_lag} do not fit a series of {len} samples")]
    InvalidLagRange {
        /// First lag asked for.
        min_lag: usize,
        /// Last lag asked for.
        max_lag: usize,
        /// Series length.
        len: usize,
    },
}

/// Reusable buffers for all metrics. Create one (`MetricScratch::default()`) per thread and pass
/// it to every call: buffers grow to the largest window seen and FFT plans are cached, so
/// repeated evaluations allocate nothing.
#[derive(Debug, Default)]
pub struct MetricScratch {
    pub(crate) fft: FftPlans,
    pub(crate) nrmse: shifted_nrmse::Buffers,
    pub(crate) acf: autocorrelation::Buffers,
    pub(crate) behavior: behavior_difference::Buffers,
}

impl MetricScratch {
    /// Empty scratch; same as `Default`.
    pub fn new() -> Self {
        Self::default()
    }
}

/// FFT plans cached per transform length (the ACF and `F2` use different lengths, so a
/// single-entry cache would re-plan on every call).
#[derive(Default)]
pub(crate) struct FftPlans {
    planner: Option<FftPlanner<f64>>,
    plans: Vec<CachedPlan>,
}

/// Forward and inverse plans of one length.
struct CachedPlan {
    len: usize,
    forward: Arc<dyn Fft<f64>>,
    inverse: Arc<dyn Fft<f64>>,
}

impl std::fmt::Debug for FftPlans {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let lens: Vec<usize> = self.plans.iter().map(|p| p.len).collect();
        f.debug_struct("FftPlans").field("lengths", &lens).finish()
    }
}

impl FftPlans {
    /// Forward and (unnormalised) inverse plans of length `len`.
    pub(crate) fn get(&mut self, len: usize) -> (Arc<dyn Fft<f64>>, Arc<dyn Fft<f64>>) {
        if let Some(plan) = self.plans.iter().find(|p| p.len == len) {
            return (plan.forward.clone(), plan.inverse.clone());
        }
        let planner = self.planner.get_or_insert_with(FftPlanner::new);
        let forward = planner.plan_fft_forward(len);
        let inverse = planner.plan_fft_inverse(len);
        self.plans.push(CachedPlan {
            len,
            forward: forward.clone(),
            inverse: inverse.clone(),
        });
        (forward, inverse)
    }
}

/// Lanes of the reductions below: independent partial sums let the compiler vectorise them
/// (a single running sum is a serial chain of dependent adds, about 4x slower).
const LANES: usize = 8;

/// `sum_i x_i^2`, summed in `LANES` interleaved partial sums.
pub(crate) fn sum_of_squares(x: &[f64]) -> f64 {
    let mut acc = [0.0; LANES];
    let chunks = x.chunks_exact(LANES);
    let tail: f64 = chunks.remainder().iter().map(|v| v * v).sum();
    for chunk in chunks {
        for (a, v) in acc.iter_mut().zip(chunk) {
            *a += v * v;
        }
    }
    acc.iter().sum::<f64>() + tail
}

/// `sum_i (x_i - y_i)^2` over the common length, summed in `LANES` interleaved partial sums.
pub(crate) fn squared_distance(x: &[f64], y: &[f64]) -> f64 {
    let len = x.len().min(y.len());
    let (x, y) = (&x[..len], &y[..len]);
    let mut acc = [0.0; LANES];
    let (xc, yc) = (x.chunks_exact(LANES), y.chunks_exact(LANES));
    let tail: f64 = xc
        .remainder()
        .iter()
        .zip(yc.remainder())
        .map(|(a, b)| (a - b) * (a - b))
        .sum();
    for (cx, cy) in xc.zip(yc) {
        for ((a, u), v) in acc.iter_mut().zip(cx).zip(cy) {
            *a += (u - v) * (u - v);
        }
    }
    acc.iter().sum::<f64>() + tail
}

/// `(min, max)` of a non-empty slice (`(inf, -inf)` if empty), in `LANES` interleaved lanes.
pub(crate) fn min_max(x: &[f64]) -> (f64, f64) {
    let mut low = [f64::INFINITY; LANES];
    let mut high = [f64::NEG_INFINITY; LANES];
    let chunks = x.chunks_exact(LANES);
    let tail = chunks.remainder();
    for chunk in chunks {
        for ((l, h), &v) in low.iter_mut().zip(high.iter_mut()).zip(chunk) {
            *l = l.min(v);
            *h = h.max(v);
        }
    }
    let fold = |init: (f64, f64), v: &f64| (init.0.min(*v), init.1.max(*v));
    let lanes = low
        .iter()
        .zip(&high)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), (a, b)| {
            (l.min(*a), h.max(*b))
        });
    tail.iter().fold(lanes, fold)
}

/// The smallest `2^a 3^b 5^c >= min`: FFT lengths that rustfft transforms fastest, without
/// the up-to-2x padding of the next power of two.
pub(crate) fn fast_fft_len(min: usize) -> usize {
    let mut len = min.max(1);
    loop {
        let mut rest = len;
        for p in [2, 3, 5] {
            while rest.is_multiple_of(p) {
                rest /= p;
            }
        }
        if rest == 1 {
            return len;
        }
        len += 1;
    }
}

/// The final `len` samples of `series` (all of it if shorter) and the global step index of the
/// window's first sample, given that `series[0]` is at global step `first_step`.
pub fn final_window<T>(series: &[T], first_step: i64, len: usize) -> (&[T], i64) {
    let start = series.len().saturating_sub(len);
    (&series[start..], first_step + start as i64)
}

/// Index of the first non-finite value of a two-channel series.
pub(crate) fn first_non_finite(series: &[[f64; 2]]) -> Option<usize> {
    series
        .iter()
        .position(|v| !(v[0].is_finite() && v[1].is_finite()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reductions_match_plain_loops() {
        let x: Vec<f64> = (0..37)
            .map(|k| ((k * 7919) % 101) as f64 / 13.0 - 3.0)
            .collect();
        let y: Vec<f64> = (0..40).map(|k| (k as f64 * 0.37).sin()).collect();
        let plain: f64 = x.iter().map(|v| v * v).sum();
        assert!((sum_of_squares(&x) - plain).abs() < 1e-12 * plain);
        let plain: f64 = x.iter().zip(&y).map(|(a, b)| (a - b) * (a - b)).sum();
        assert!((squared_distance(&x, &y) - plain).abs() < 1e-12 * plain);
        let lo = x.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = x.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(min_max(&x), (lo, hi));
        assert_eq!(min_max(&x[..3]), min_max(&[x[0], x[1], x[2]]));
        assert_eq!(sum_of_squares(&[]), 0.0);
    }

    #[test]
    fn fast_fft_lengths() {
        assert_eq!(fast_fft_len(5000), 5000);
        assert_eq!(fast_fft_len(5001), 5120);
        assert_eq!(fast_fft_len(15_000), 15_000);
        assert_eq!(fast_fft_len(7), 8);
        assert_eq!(fast_fft_len(0), 1);
    }

    #[test]
    fn final_window_clips_and_offsets() {
        let v: Vec<u32> = (0..10).collect();
        let (w, s) = final_window(&v, 100, 4);
        assert_eq!(w, &[6, 7, 8, 9]);
        assert_eq!(s, 106);
        let (w, s) = final_window(&v, 100, 40);
        assert_eq!(w.len(), 10);
        assert_eq!(s, 100);
    }
}
