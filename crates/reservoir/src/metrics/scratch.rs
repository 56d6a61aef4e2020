//! The reusable scratch space of every metric ([`MetricScratch`]): each metric's buffers and
//! the FFT plans, which keep the metrics allocation-free after the first call.

use std::sync::Arc;

use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};

/// Reusable buffers for all metrics. Create one (`MetricScratch::default()`) per thread and pass
/// it to every call: buffers grow to the largest window seen and FFT plans are cached, so
/// repeated evaluations allocate nothing.
#[derive(Debug, Default)]
pub struct MetricScratch {
    pub(crate) fft: FftPlans,
    pub(crate) nrmse: NrmseBuffers,
    pub(crate) acf: AcfBuffers,
    pub(crate) behavior: BehaviorBuffers,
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

/// Reused buffers: target samples per channel, the two monotone queues, per-shift terms.
#[derive(Debug, Default)]
pub(crate) struct NrmseBuffers {
    /// `d_c(t_0 - S + j)`, `j = 0..n+S`, per channel.
    pub(crate) target_samples: [Vec<f64>; 2],
    /// Queue storage (indices into `target_samples`) for the sliding max and min.
    pub(crate) max_queue: Vec<usize>,
    pub(crate) min_queue: Vec<usize>,
    /// Per channel and shift: range of the shifted target samples.
    pub(crate) ranges: [Vec<f64>; 2],
}

/// Reused FFT buffers.
#[derive(Debug, Default)]
pub(crate) struct AcfBuffers {
    pub(crate) signal: Vec<Complex<f64>>,
    pub(crate) fft_scratch: Vec<Complex<f64>>,
    pub(crate) acf: Vec<f64>,
}

/// Reused buffers: dimension-major z-scores, cross terms and sliding sums per dimension and shift.
#[derive(Debug, Default)]
pub(crate) struct BehaviorBuffers {
    pub(crate) z_a: Vec<f64>,
    pub(crate) z_b: Vec<f64>,
    /// `c_j(s)` at `[j * (S+1) + s]`.
    pub(crate) cross: Vec<f64>,
    /// `sum_t z_Bj(t+s)^2` at `[j * (S+1) + s]`.
    pub(crate) energy_b: Vec<f64>,
    /// FFT work: the two packed spectra of a dimension pair, the combined cross spectrum.
    pub(crate) spectrum_j: Vec<Complex<f64>>,
    pub(crate) spectrum_k: Vec<Complex<f64>>,
    pub(crate) cross_spectrum: Vec<Complex<f64>>,
    pub(crate) fft_scratch: Vec<Complex<f64>>,
    /// Per dimension: `sum_t z_Aj(t)^2`, the z-range of A, a record's mean and its spread.
    pub(crate) energy_a: Vec<f64>,
    pub(crate) range: Vec<f64>,
    pub(crate) mean: Vec<f64>,
    pub(crate) spread: Vec<f64>,
}
