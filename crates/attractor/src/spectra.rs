//! The autocorrelation function and power spectrum of a closed loop's output over its final
//! window (paper Appendix C and Fig. 10): what the periodicity test of the attractor
//! classifier sees, drawn for each distinct attractor of a study.
//!
//! The ACF is the classifier's own (`mfprc_reservoir::metrics::mean_acf`: both channels
//! averaged), so its peak over `lag > 50` is the number the `periodic` / `other` decision
//! compared with `delta_ACF`. The power spectrum is the periodogram of `y1` with its mean
//! removed, `P(f_k) = |sum_t (y1(t) - m) e^{-2 pi i k t / N}|^2 / N` at `f_k = k / (N tau)`,
//! `k = 0..=N/2` (no window function, as the paper does not name one).

use mfprc_reservoir::metrics::{AcfPeak, MetricError, MetricScratch, acf_peak, mean_acf};
use rustfft::FftPlanner;
use rustfft::num_complex::Complex;
use serde::{Deserialize, Serialize};

/// The ACF and `y1` power spectrum of one output window.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OutputSpectra {
    /// Samples analysed (`T'`).
    pub samples: usize,
    /// Mean ACF of `y` at lags `0..=max_lag` (empty when a channel is constant: a fixed point).
    pub acf: Vec<f64>,
    /// The ACF's maximum over `min_lag..=max_lag`, the classifier's periodicity number.
    pub acf_peak: AcfPeak,
    /// Frequencies of `power`, Hz.
    pub frequencies_hz: Vec<f64>,
    /// Periodogram of `y1` (module docs).
    pub power: Vec<f64>,
    /// The frequency of the largest non-zero-frequency peak of `power`, Hz (None: flat).
    pub dominant_hz: Option<f64>,
}

/// The spectra of `y` (the final `T'` outputs, oldest first), sampled every `step_seconds`,
/// with ACF lags up to `max_lag` and the peak searched from `min_lag`.
pub fn output_spectra(
    y: &[[f64; 2]],
    min_lag: usize,
    max_lag: usize,
    step_seconds: f64,
    scratch: &mut MetricScratch,
) -> Result<OutputSpectra, MetricError> {
    let max_lag = max_lag.min(y.len().saturating_sub(1));
    let acf = mean_acf(y, max_lag, scratch)?.map_or_else(Vec::new, <[f64]>::to_vec);
    let acf_peak = if min_lag <= max_lag {
        acf_peak(y, min_lag, max_lag, scratch)?
    } else {
        AcfPeak {
            value: 0.0,
            lag: None,
        }
    };
    let n = y.len();
    let constant = y.iter().all(|v| v[0] == y[0][0]);
    let mean = y.iter().map(|v| v[0]).sum::<f64>() / n as f64;
    // A constant y1 has no spectrum (its mean's rounding would otherwise leave noise).
    let mut signal: Vec<Complex<f64>> = y
        .iter()
        .map(|v| Complex::new(if constant { 0.0 } else { v[0] - mean }, 0.0))
        .collect();
    FftPlanner::new().plan_fft_forward(n).process(&mut signal);
    let half = n / 2;
    let power: Vec<f64> = signal[..=half]
        .iter()
        .map(|x| x.norm_sqr() / n as f64)
        .collect();
    let frequencies_hz: Vec<f64> = (0..=half)
        .map(|k| k as f64 / (n as f64 * step_seconds))
        .collect();
    let dominant_hz = power
        .iter()
        .enumerate()
        .skip(1)
        .filter(|(_, p)| **p > 0.0)
        .fold(None::<(usize, f64)>, |best, (k, &p)| match best {
            Some((_, b)) if b >= p => best,
            _ => Some((k, p)),
        })
        .map(|(k, _)| frequencies_hz[k]);
    Ok(OutputSpectra {
        samples: n,
        acf,
        acf_peak,
        frequencies_hz,
        power,
        dominant_hz,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sine_peaks_at_its_frequency_and_period() {
        // 2 Hz sampled at 100 Hz: period 50 steps; y2 at 0.5 Hz (period 200).
        let y: Vec<[f64; 2]> = (0..10_000)
            .map(|t| {
                let s = t as f64 * 0.01;
                [
                    (2.0 * std::f64::consts::TAU * s).sin(),
                    (0.5 * std::f64::consts::TAU * s).cos(),
                ]
            })
            .collect();
        let mut scratch = MetricScratch::default();
        let s = output_spectra(&y, 51, 5000, 0.01, &mut scratch).unwrap();
        assert_eq!(s.samples, 10_000);
        assert_eq!(s.acf.len(), 5001);
        assert!((s.acf[0] - 1.0).abs() < 1e-9);
        // Both channels repeat every 200 steps.
        assert_eq!(s.acf_peak.lag.map(|l| l % 200), Some(0));
        assert!(s.acf[200] > 0.999 && s.acf[25] < 0.0);
        assert!(s.acf_peak.value > 0.95);
        assert!((s.dominant_hz.unwrap() - 2.0).abs() < 1e-9);
        assert_eq!(s.frequencies_hz.len(), 5001);
        assert!((s.frequencies_hz[5000] - 50.0).abs() < 1e-9, "Nyquist");
        // Parseval: the periodogram sums to the variance times N / 2 (one-sided, no DC).
        let var = y.iter().map(|v| v[0] * v[0]).sum::<f64>() / 10_000.0;
        let total: f64 = s.power[1..5000].iter().sum::<f64>() * 2.0 + s.power[5000];
        assert!((total / 10_000.0 - var).abs() < 1e-6, "{total} vs {var}");
    }

    #[test]
    fn a_constant_output_has_no_acf() {
        let y = vec![[0.7, 1.1]; 3000];
        let s = output_spectra(&y, 51, 5000, 0.01, &mut MetricScratch::default()).unwrap();
        assert!(s.acf.is_empty());
        assert_eq!(s.acf_peak.lag, None);
        assert_eq!(s.dominant_hz, None);
        assert!(s.power.iter().all(|p| *p == 0.0));
    }
}
