//! Reductions and window helpers the metrics share (lane-wise sums, min/max, FFT lengths, the
//! final window of a series, the first non-finite sample).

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
