//! The autocorrelation function of a two-channel output, averaged over the channels (Appendix C;
//! reference `acf_max`), and its maximum over a lag range: the periodicity test of the
//! attractor classifier.
//!
//! # Definition (as implemented)
//!
//! For a series `y_i(t)`, `t = 0..T`, with mean `m_i` and population variance
//! `v_i = (1/T) sum_t (y_i(t) - m_i)^2`:
//!
//! ```text
//! ACF_i(l) = sum_{t=0}^{T-l-1} (y_i(t) - m_i)(y_i(t+l) - m_i) / ((T - l) v_i)
//! ACF(l)   = (ACF_1(l) + ACF_2(l)) / 2
//! ```
//!
//! (the paper's denominator `(T - l)(y_i(t) - m_i)^2` is read as `(T - l)` times the variance,
//! as the reference does). If either channel is exactly constant (or its variance underflows to
//! 0) the ACF is undefined; like the reference, the peak is then reported as value 0 with no lag,
//! so such an output is never called periodic.
//!
//! # Computation
//!
//! By FFT, not the O(T * lags) double loop (10 000 x 5 000 = 5e7 products per channel): both
//! channels, each divided by its standard deviation, are packed into one complex signal
//! `w = z_1 + i z_2`, zero-padded to the smallest `N = 2^a 3^b 5^c >= T + max_lag` (15 000 for
//! the classifier): with `N >= T + max_lag` the circular correlation equals the linear one for
//! every lag asked for. The real part of
//! `IFFT(|FFT(w)|^2)` at lag `l` is `sum_t z_1(t) z_1(t+l) + z_2(t) z_2(t+l)`, so one forward and
//! one inverse transform give the sum of both normalised autocorrelations (in the benches about
//! 0.35 ms for 10 000 samples and lags up to 5000, against 70 ms for the double loop).

use rustfft::num_complex::Complex;

use crate::metrics::{MetricError, MetricScratch, first_non_finite};

/// Maximum of the mean ACF over a lag range.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AcfPeak {
    /// `max ACF(l)` over the lags searched (0 if the ACF is undefined).
    pub value: f64,
    /// The maximising lag (smallest on ties); `None` if the ACF is undefined.
    pub lag: Option<usize>,
}

/// The mean ACF (module docs) of `y` for lags `0..=max_lag`, or `Ok(None)` when a channel is
/// constant. Needs `max_lag < y.len()`.
pub fn mean_acf<'s>(
    y: &[[f64; 2]],
    max_lag: usize,
    scratch: &'s mut MetricScratch,
) -> Result<Option<&'s [f64]>, MetricError> {
    let len = y.len();
    if len == 0 {
        return Err(MetricError::Empty { series: "output" });
    }
    if max_lag >= len {
        return Err(MetricError::InvalidLagRange {
            min_lag: 0,
            max_lag,
            len,
        });
    }
    if let Some(index) = first_non_finite(y) {
        return Err(MetricError::NonFinite {
            series: "output",
            index,
        });
    }
    let mut mean = [0.0; 2];
    let mut scale = [0.0; 2];
    for c in 0..2 {
        let (low, high) = y
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                (l.min(v[c]), h.max(v[c]))
            });
        if low == high {
            return Ok(None);
        }
        mean[c] = y.iter().map(|v| v[c]).sum::<f64>() / len as f64;
        let variance = y.iter().map(|v| (v[c] - mean[c]).powi(2)).sum::<f64>() / len as f64;
        if variance <= 0.0 {
            return Ok(None);
        }
        scale[c] = 1.0 / variance.sqrt();
    }
    let buffers = &mut scratch.acf;
    let fft_len = crate::metrics::fast_fft_len(len + max_lag);
    let (forward, inverse) = scratch.fft.get(fft_len);
    buffers.signal.clear();
    buffers.signal.extend(
        y.iter()
            .map(|v| Complex::new((v[0] - mean[0]) * scale[0], (v[1] - mean[1]) * scale[1])),
    );
    buffers.signal.resize(fft_len, Complex::new(0.0, 0.0));
    let scratch_len = forward
        .get_inplace_scratch_len()
        .max(inverse.get_inplace_scratch_len());
    buffers
        .fft_scratch
        .resize(scratch_len, Complex::new(0.0, 0.0));
    forward.process_with_scratch(&mut buffers.signal, &mut buffers.fft_scratch);
    for x in buffers.signal.iter_mut() {
        *x = Complex::new(x.norm_sqr(), 0.0);
    }
    inverse.process_with_scratch(&mut buffers.signal, &mut buffers.fft_scratch);
    // rustfft's inverse is unnormalised: divide by N; then by 2 (T - l) for the channel mean.
    let norm = 1.0 / fft_len as f64;
    buffers.acf.clear();
    buffers.acf.extend(
        buffers.signal[..=max_lag]
            .iter()
            .enumerate()
            .map(|(lag, x)| x.re * norm / (2.0 * (len - lag) as f64)),
    );
    Ok(Some(&buffers.acf))
}

/// `max ACF(l)` over `l = min_lag..=max_lag` (module docs). Needs
/// `min_lag <= max_lag < y.len()`.
pub fn acf_peak(
    y: &[[f64; 2]],
    min_lag: usize,
    max_lag: usize,
    scratch: &mut MetricScratch,
) -> Result<AcfPeak, MetricError> {
    if min_lag > max_lag || max_lag >= y.len() {
        return Err(MetricError::InvalidLagRange {
            min_lag,
            max_lag,
            len: y.len(),
        });
    }
    let Some(acf) = mean_acf(y, max_lag, scratch)? else {
        return Ok(AcfPeak {
            value: 0.0,
            lag: None,
        });
    };
    let mut best = AcfPeak {
        value: f64::NEG_INFINITY,
        lag: None,
    };
    for (lag, &value) in acf.iter().enumerate().skip(min_lag) {
        if value > best.value {
            best = AcfPeak {
                value,
                lag: Some(lag),
            };
        }
    }
    Ok(best)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Appendix C formula as a double loop.
    fn direct_acf(y: &[[f64; 2]], max_lag: usize) -> Vec<f64> {
        let t = y.len();
        let mut out = vec![0.0; max_lag + 1];
        for c in 0..2 {
            let mean = y.iter().map(|v| v[c]).sum::<f64>() / t as f64;
            let var = y.iter().map(|v| (v[c] - mean).powi(2)).sum::<f64>() / t as f64;
            for (lag, o) in out.iter_mut().enumerate() {
                let s: f64 = (0..t - lag)
                    .map(|k| (y[k][c] - mean) * (y[k + lag][c] - mean))
                    .sum();
                *o += 0.5 * s / ((t - lag) as f64 * var);
            }
        }
        out
    }

    #[test]
    fn matches_the_direct_formula() {
        let y: Vec<[f64; 2]> = (0..700)
            .map(|k| {
                let t = k as f64;
                [
                    (0.3 * t).sin() + 0.2 * (0.011 * t * t).cos(),
                    (t * 0.05).cos().powi(3) + 0.01 * t,
                ]
            })
            .collect();
        let mut scratch = MetricScratch::default();
        let fast = mean_acf(&y, 400, &mut scratch).unwrap().unwrap().to_vec();
        let slow = direct_acf(&y, 400);
        for (f, s) in fast.iter().zip(&slow) {
            assert!((f - s).abs() < 1e-12, "{f} vs {s}");
        }
        assert!((fast[0] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn sine_peaks_near_one_at_its_period() {
        // Period 100 steps on channel 1, 250 steps on channel 2: the mean ACF first reaches ~1 at
        // the common period 500.
        let y: Vec<[f64; 2]> = (0..10_000)
            .map(|k| {
                let t = k as f64;
                [
                    (2.0 * std::f64::consts::PI * t / 100.0).sin(),
                    (2.0 * std::f64::consts::PI * t / 250.0).cos(),
                ]
            })
            .collect();
        let mut scratch = MetricScratch::default();
        let peak = acf_peak(&y, 51, 5000, &mut scratch).unwrap();
        assert!(peak.value > 0.999, "{peak:?}");
        assert_eq!(peak.lag.unwrap() % 500, 0, "{peak:?}");
        // A single sine: the first peak after lag 50 is its period (within 1 step).
        // 73 whole periods, so lag 137 pairs whole periods and the ACF there is exactly 1.
        let single: Vec<[f64; 2]> = (0..137 * 73)
            .map(|k| {
                let v = (2.0 * std::f64::consts::PI * k as f64 / 137.0).sin();
                [v, v]
            })
            .collect();
        let acf = mean_acf(&single, 200, &mut scratch).unwrap().unwrap();
        let lag = (51..=200)
            .max_by(|&a, &b| acf[a].total_cmp(&acf[b]))
            .unwrap();
        assert_eq!(lag, 137);
        assert!(acf[137] > 0.999);
    }

    #[test]
    fn constant_channel_gives_no_peak() {
        let y: Vec<[f64; 2]> = (0..200).map(|k| [(k as f64).sin(), 0.75]).collect();
        let peak = acf_peak(&y, 51, 100, &mut MetricScratch::default()).unwrap();
        assert_eq!(
            peak,
            AcfPeak {
                value: 0.0,
                lag: None
            }
        );
    }

    #[test]
    fn lag_range_errors() {
        let y = vec![[0.0, 1.0]; 10];
        let mut scratch = MetricScratch::default();
        assert!(matches!(
            acf_peak(&y, 5, 10, &mut scratch),
            Err(MetricError::InvalidLagRange { .. })
        ));
        assert!(matches!(
            acf_peak(&y, 6, 5, &mut scratch),
            Err(MetricError::InvalidLagRange { .. })
        ));
    }
}
