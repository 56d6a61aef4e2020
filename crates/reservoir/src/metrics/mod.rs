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
    plans: Vec<(usize, Arc<dyn Fft<f64>>, Arc<dyn Fft<f64>>)>,
}

impl std::fmt::Debug for FftPlans {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let lens: Vec<usize> = self.plans.iter().map(|p| p.0).collect();
        f.debug_struct("FftPlans").field("lengths", &lens).finish()
    }
}

impl FftPlans {
    /// Forward and (unnormalised) inverse plans of length `len`.
    pub(crate) fn get(&mut self, len: usize) -> (Arc<dyn Fft<f64>>, Arc<dyn Fft<f64>>) {
        if let Some((_, forward, inverse)) = self.plans.iter().find(|p| p.0 == len) {
            return (forward.clone(), inverse.clone());
        }
        let planner = self.planner.get_or_insert_with(FftPlanner::new);
        let forward = planner.plan_fft_forward(len);
        let inverse = planner.plan_fft_inverse(len);
        self.plans.push((len, forward.clone(), inverse.clone()));
        (forward, inverse)
    }
}

/// The smallest `2^a 3^b 5^c >= min`: FFT lengths that rustfft transforms fastest, without
/// the up-to-2x padding of the next power of two.
pub(crate) fn fast_fft_len(min: usize) -> usize {
    let mut len = min.max(1);
    loop {
        let mut rest = len;
        for p in [2, 3, 5] {
            while rest % p == 0 {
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
