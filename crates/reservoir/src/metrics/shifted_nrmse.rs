//! The time-shifted, range-normalised RMSE between a readout output and a target (Appendix C;
//! reference `nrmse_shift`), used for `F3` and for the A/B attractor test.
//!
//! # Definition (as implemented, following the reference)
//!
//! For a window `y(t_0 + k)`, `k = 0..n`, and shifts `s = 0..=S`:
//!
//! ```text
//! E_i(s) = sqrt( (1/n) sum_k (y_i(t_0+k) - d_i(t_0+k-s))^2 ) / |max_k d_i(t_0+k-s) - min_k d_i(t_0+k-s)|
//! E(s)   = (E_1(s) + E_2(s)) / 2,      result = min_s E(s)   (smallest s on ties)
//! ```
//!
//! The target is evaluated at the *shifted global steps* `t_0 + k - s` and the range is taken
//! over those shifted samples, exactly as the reference does (it builds `target(tw - s)` for
//! every shift). The paper writes the same comparison as `y(t + s)` against `d(t)`; the two
//! differ only in which `n` samples of `y` enter, and the reference's reading is the one
//! reproduced here.
//!
//! # Cost
//!
//! The direct search costs `(S+1) * n * 2` sine evaluations and subtractions (2.5 M for
//! `S = 500`, `n = 5000`). Because each target channel is a pure sinusoid
//! `d(t) = a sin(theta_t) + b`, shifting it by `s` is a rotation of the phase by
//! `psi_s = omega tau s`, and the squared error expands into window sums that do not depend on
//! `s`. With `u_k = y(t_0+k) - b` (centred on the offset, which keeps the sums small and limits
//! cancellation) and `theta_k = omega tau (t_0+k) + phi`:
//!
//! ```text
//! sum_k e_k(s)^2 = Suu - 2a (cos psi_s * Sus - sin psi_s * Suc)
//!                  + a^2 (n/2 - (cos 2psi_s * Sc2 + sin 2psi_s * Ss2) / 2)
//! Suu = sum u_k^2,  Sus = sum u_k sin theta_k,  Suc = sum u_k cos theta_k,
//! Sc2 = sum cos 2theta_k,  Ss2 = sum sin 2theta_k
//! ```
//!
//! (from `sin(theta - psi) = sin theta cos psi - cos theta sin psi` and
//! `sin^2 x = (1 - cos 2x) / 2`). So one pass over the window plus O(1) per shift. The per-shift
//! range is a sliding-window maximum/minimum over the `n + S` target samples, done with two
//! monotone queues in O(n + S). The whole search is O(n + S) with `n + S` sines per channel:
//! in the benches about 0.5 ms against 120 ms for the direct loop (5000 samples, 501 shifts).
//!
//! The expanded form loses a little accuracy to cancellation when the error is tiny (about
//! `1e-8` relative), which matters only for ranking shifts whose errors agree to 8 digits.
//! The reported error and per-channel errors are therefore recomputed directly (plain sum of
//! squared differences against the stored target samples) at the chosen shift, so a perfect
//! match reports exactly 0.
//!
//! # Each channel alone
//!
//! The mean can hide a channel that does nothing: an output whose `y_2` barely moves scores
//! `E_2` near 0.35 (an output at the target's offset), and with `E_1` near 0.05 the mean is
//! still under Appendix C's 0.30. So the result also judges each channel alone
//! ([`ChannelError`]): `min_s E_i(s)` at its own best shift, the output's range over the
//! window and the target's (the normaliser of `E_i` at the mean's best shift).
//! [`ShiftedNrmse::worst_channel`] is the larger `E_i` at the mean's shift (the strict
//! rule's), [`ShiftedNrmse::flat_channels`] the channels whose output range is below half the
//! target's.

use crate::metrics::{MetricError, MetricScratch, first_non_finite};
use crate::target::{RESERVOIR_STEP_SECONDS, Target};

/// Result of the shifted-NRMSE search.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ShiftedNrmse {
    /// `min_s E(s)`, recomputed directly at the best shift.
    pub error: f64,
    /// The minimising shift `s` (output lags the target by `s` steps).
    pub shift: usize,
    /// `[E_1(s), E_2(s)]` at the best shift.
    pub per_channel: [f64; 2],
    /// Each channel judged alone (module docs); None in results stored before it was
    /// computed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub channels: Option<[ChannelError; 2]>,
}

/// One output channel against its target, alone.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ChannelError {
    /// `min_s E_i(s)`: the channel's error at its own best shift (recomputed directly).
    pub error: f64,
    /// That shift (smallest on ties).
    pub shift: usize,
    /// `max y_i - min y_i` over the window.
    pub output_range: f64,
    /// The target's range over the window at the mean's best shift (`E_i`'s normaliser).
    pub target_range: f64,
}

/// Below this fraction of the target's range, a channel counts as flat.
pub const FLAT_CHANNEL_FRACTION: f64 = 0.5;

impl ShiftedNrmse {
    /// `max(E_1, E_2)` at the mean's best shift: what the strict rule holds under the
    /// threshold.
    pub fn worst_channel(&self) -> f64 {
        self.per_channel[0].max(self.per_channel[1])
    }

    /// Whether each channel's output range is below [`FLAT_CHANNEL_FRACTION`] of the
    /// target's (both false when the channels were not judged).
    pub fn flat_channels(&self) -> [bool; 2] {
        self.channels.map_or([false; 2], |channels| {
            channels.map(|c| c.output_range < FLAT_CHANNEL_FRACTION * c.target_range.abs())
        })
    }
}

/// `min_s E(s)` over `s = 0..=max_shift` (see the module docs) of the window `y`, whose first
/// sample is at global reservoir step `first_step`, against `target`.
///
/// Errors: empty `y`, non-finite `y` (index reported), a target that is non-finite or constant
/// over some shifted window.
pub fn shifted_nrmse(
    y: &[[f64; 2]],
    first_step: i64,
    target: &Target,
    max_shift: usize,
    scratch: &mut MetricScratch,
) -> Result<ShiftedNrmse, MetricError> {
    if y.is_empty() {
        return Err(MetricError::Empty { series: "output" });
    }
    if let Some(index) = first_non_finite(y) {
        return Err(MetricError::NonFinite {
            series: "output",
            index,
        });
    }
    let buffers = &mut scratch.nrmse;
    let n = y.len();
    let shifts = max_shift + 1;
    let mut sums = [WindowSums::default(); 2];
    for (c, sinusoid) in target.channels.iter().enumerate() {
        let samples = &mut buffers.target_samples[c];
        samples.clear();
        let (a, b) = (sinusoid.amplitude, sinusoid.offset);
        let first = first_step - max_shift as i64;
        let sum = &mut sums[c];
        for j in 0..n + max_shift {
            let step = first + j as i64;
            // Same expression as `Sinusoid::at_step`, so the stored samples are the target's.
            let theta = sinusoid.angular_frequency * (step as f64 * RESERVOIR_STEP_SECONDS)
                + sinusoid.phase;
            let (sin, cos) = theta.sin_cos();
            samples.push(a * sin + b);
            if j >= max_shift {
                let u = y[j - max_shift][c] - b;
                sum.uu += u * u;
                sum.us += u * sin;
                sum.uc += u * cos;
                sum.s2 += 2.0 * sin * cos;
                sum.c2 += (cos - sin) * (cos + sin);
            }
        }
        sliding_ranges(
            samples,
            n,
            &mut buffers.max_queue,
            &mut buffers.min_queue,
            &mut buffers.ranges[c],
        );
        // ranges[c][w] is for window start w, i.e. shift s = max_shift - w.
        for &range in &buffers.ranges[c] {
            if range.is_nan() || range.is_infinite() {
                return Err(MetricError::NonFiniteTarget { channel: c });
            }
            if range == 0.0 {
                return Err(MetricError::ConstantTarget { channel: c });
            }
        }
    }
    let nf = n as f64;
    let mut best = (f64::INFINITY, 0usize);
    // Each channel's own best shift, ranked by the same expanded terms as the mean.
    let mut own = [(f64::INFINITY, 0usize); 2];
    for s in 0..shifts {
        let mut total = 0.0;
        for (c, sinusoid) in target.channels.iter().enumerate() {
            let a = sinusoid.amplitude;
            let psi = sinusoid.radians_per_step() * s as f64;
            let (sin_psi, cos_psi) = psi.sin_cos();
            let (sin_2psi, cos_2psi) = (
                2.0 * sin_psi * cos_psi,
                (cos_psi - sin_psi) * (cos_psi + sin_psi),
            );
            let w = &sums[c];
            let squared = w.uu - 2.0 * a * (cos_psi * w.us - sin_psi * w.uc)
                + a * a * (0.5 * nf - 0.5 * (cos_2psi * w.c2 + sin_2psi * w.s2));
            let range = buffers.ranges[c][max_shift - s];
            let term = (squared.max(0.0) / nf).sqrt() / range.abs();
            total += term;
            if term < own[c].0 {
                own[c] = (term, s);
            }
        }
        let error = 0.5 * total;
        if error < best.0 {
            best = (error, s);
        }
    }
    let shift = best.1;
    // E_i at shift s, directly.
    let direct = |c: usize, s: usize| {
        let shifted = &buffers.target_samples[c][max_shift - s..max_shift - s + n];
        let squared: f64 = y
            .iter()
            .zip(shifted)
            .map(|(yk, d)| (yk[c] - d).powi(2))
            .sum();
        (squared / nf).sqrt() / buffers.ranges[c][max_shift - s].abs()
    };
    let per_channel = [direct(0, shift), direct(1, shift)];
    let channels = [0, 1].map(|c| {
        let (low, high) = y
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                (l.min(v[c]), h.max(v[c]))
            });
        ChannelError {
            error: direct(c, own[c].1),
            shift: own[c].1,
            output_range: high - low,
            target_range: buffers.ranges[c][max_shift - shift],
        }
    });
    Ok(ShiftedNrmse {
        error: 0.5 * (per_channel[0] + per_channel[1]),
        shift,
        per_channel,
        channels: Some(channels),
    })
}

/// Shift-independent window sums of one channel (see the module docs).
#[derive(Clone, Copy, Debug, Default)]
struct WindowSums {
    uu: f64,
    us: f64,
    uc: f64,
    s2: f64,
    c2: f64,
}

/// `ranges[w] = max(values[w..w+len]) - min(values[w..w+len])` for every window start `w`,
/// in O(values.len()) with two monotone queues (stored in `Vec`s with a moving head, since
/// indices only ever enter at the back).
fn sliding_ranges(
    values: &[f64],
    len: usize,
    max_queue: &mut Vec<usize>,
    min_queue: &mut Vec<usize>,
    ranges: &mut Vec<f64>,
) {
    max_queue.clear();
    min_queue.clear();
    ranges.clear();
    let (mut max_head, mut min_head) = (0usize, 0usize);
    for (j, &v) in values.iter().enumerate() {
        while max_queue.len() > max_head && values[max_queue[max_queue.len() - 1]] <= v {
            max_queue.pop();
        }
        max_queue.push(j);
        while min_queue.len() > min_head && values[min_queue[min_queue.len() - 1]] >= v {
            min_queue.pop();
        }
        min_queue.push(j);
        if j + 1 >= len {
            let start = j + 1 - len;
            if max_queue[max_head] < start {
                max_head += 1;
            }
            if min_queue[min_head] < start {
                min_head += 1;
            }
            ranges.push(values[max_queue[max_head]] - values[min_queue[min_head]]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::phenotype::Phenotype;
    use crate::target::{Sinusoid, TargetId};

    /// The reference's `nrmse_shift`, literally: rebuild the shifted target for every shift.
    fn direct(
        y: &[[f64; 2]],
        first_step: i64,
        target: &Target,
        max_shift: usize,
    ) -> (f64, usize, [f64; 2]) {
        let n = y.len();
        let mut best = (f64::INFINITY, 0, [0.0; 2]);
        for s in 0..=max_shift {
            let mut e = [0.0; 2];
            for (c, ec) in e.iter_mut().enumerate() {
                let d: Vec<f64> = (0..n)
                    .map(|k| target.at_step(first_step + k as i64 - s as i64)[c])
                    .collect();
                let range = d.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
                    - d.iter().cloned().fold(f64::INFINITY, f64::min);
                let sq: f64 = y.iter().zip(&d).map(|(yk, dk)| (yk[c] - dk).powi(2)).sum();
                *ec = (sq / n as f64).sqrt() / range.abs();
            }
            let m = 0.5 * (e[0] + e[1]);
            if m < best.0 {
                best = (m, s, e);
            }
        }
        best
    }

    /// Small deterministic PRNG (SplitMix64) for test noise.
    fn noise(state: &mut u64) -> f64 {
        *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = *state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }

    #[test]
    fn finds_the_phase_shift_and_is_zero_there() {
        let target = Target::from_phenotype(&Phenotype::table2(), TargetId::A);
        let first_step = 20_000 + 15_000;
        // y lags the target by 137 steps: y(t) = d(t - 137).
        let y: Vec<[f64; 2]> = (0..5000)
            .map(|k| target.at_step(first_step + k - 137))
            .collect();
        let mut scratch = MetricScratch::default();
        let r = shifted_nrmse(&y, first_step, &target, 500, &mut scratch).unwrap();
        assert_eq!(r.shift, 137);
        assert_eq!(r.error, 0.0);
        assert_eq!(r.per_channel, [0.0, 0.0]);
    }

    #[test]
    fn each_channel_is_judged_alone() {
        let target = Target::from_phenotype(&Phenotype::table2(), TargetId::A);
        let first_step = 35_000;
        let mut scratch = MetricScratch::default();
        // y1 lags by 100 steps, y2 by 300: each channel's own shift is its lag, error 0.
        let y: Vec<[f64; 2]> = (0..5000)
            .map(|k| {
                [
                    target.at_step(first_step + k - 100)[0],
                    target.at_step(first_step + k - 300)[1],
                ]
            })
            .collect();
        let r = shifted_nrmse(&y, first_step, &target, 500, &mut scratch).unwrap();
        let [c1, c2] = r.channels.unwrap();
        assert_eq!((c1.shift, c2.shift), (100, 300));
        assert_eq!((c1.error, c2.error), (0.0, 0.0));
        assert!(r.per_channel[0] > 0.0 || r.per_channel[1] > 0.0);
        assert_eq!(r.flat_channels(), [false, false]);

        // A flat y2 at the target's offset: its E_2 is about 1/(2 sqrt 2) = 0.354 at any
        // shift, its range 0, and the mean of E_1 = 0 and E_2 is under 0.30.
        let offset = target.channels[1].offset;
        let y: Vec<[f64; 2]> = (0..5000)
            .map(|k| [target.at_step(first_step + k - 137)[0], offset])
            .collect();
        let r = shifted_nrmse(&y, first_step, &target, 500, &mut scratch).unwrap();
        let [c1, c2] = r.channels.unwrap();
        assert_eq!((r.shift, r.per_channel[0]), (137, 0.0));
        assert!((r.per_channel[1] - 0.3536).abs() < 0.01, "{r:?}");
        assert!(r.error < 0.30);
        assert_eq!(r.worst_channel(), r.per_channel[1]);
        assert_eq!(c2.output_range, 0.0);
        assert!((c1.output_range - c1.target_range).abs() < 1e-3);
        assert_eq!(r.flat_channels(), [false, true]);
    }

    #[test]
    fn matches_the_direct_search_on_noisy_output() {
        let p = Phenotype::table2();
        let mut state = 7u64;
        let mut scratch = MetricScratch::default();
        for id in TargetId::BOTH {
            let target = Target::from_phenotype(&p, id);
            let first_step = 300; // shifted steps go negative: allowed
            let y: Vec<[f64; 2]> = (0..1200)
                .map(|k| {
                    let d = target.at_step(first_step + k - 40);
                    [
                        0.9 * d[0] + 0.05 + 0.1 * noise(&mut state),
                        d[1] + 0.02 * noise(&mut state),
                    ]
                })
                .collect();
            let (e, s, pc) = direct(&y, first_step, &target, 120);
            let r = shifted_nrmse(&y, first_step, &target, 120, &mut scratch).unwrap();
            assert_eq!(r.shift, s, "{id:?}");
            assert!((r.error - e).abs() <= 1e-12 * e, "{} vs {e}", r.error);
            for (got, want) in r.per_channel.iter().zip(&pc) {
                assert!((got - want).abs() <= 1e-12 * want);
            }
        }
    }

    #[test]
    fn constant_output_error_is_rms_over_range() {
        // y at the offset: E_i = rms(a sin) / range ~ (a / sqrt 2) / (2a) = 0.3536 for every s.
        let target = Target {
            channels: [Sinusoid {
                amplitude: 0.2,
                angular_frequency: 2.0 * std::f64::consts::PI,
                phase: 0.0,
                offset: 0.5,
            }; 2],
        };
        let y = vec![[0.5, 0.5]; 1000]; // 10 whole periods of 100 steps
        let r = shifted_nrmse(&y, 0, &target, 50, &mut MetricScratch::default()).unwrap();
        assert!((r.error - 0.5f64.sqrt() / 2.0).abs() < 1e-12, "{}", r.error);
    }

    #[test]
    fn errors() {
        let target = Target::from_phenotype(&Phenotype::table2(), TargetId::B);
        let mut scratch = MetricScratch::default();
        assert_eq!(
            shifted_nrmse(&[], 0, &target, 5, &mut scratch),
            Err(MetricError::Empty { series: "output" })
        );
        let mut y = vec![[0.5, 0.5]; 10];
        y[3][1] = f64::NAN;
        let err = shifted_nrmse(&y, 0, &target, 5, &mut scratch).unwrap_err();
        assert_eq!(
            err,
            MetricError::NonFinite {
                series: "output",
                index: 3
            }
        );
        assert_eq!(err.to_string(), "output sample 3 is not finite");
        let mut flat = target;
        flat.channels[1].amplitude = 0.0;
        assert_eq!(
            shifted_nrmse(&[[0.5, 0.5]; 10], 0, &flat, 5, &mut scratch),
            Err(MetricError::ConstantTarget { channel: 1 })
        );
    }

    #[test]
    fn sliding_ranges_match_naive() {
        let mut state = 3u64;
        let values: Vec<f64> = (0..300).map(|_| noise(&mut state)).collect();
        let (mut a, mut b, mut r) = (Vec::new(), Vec::new(), Vec::new());
        for len in [1, 2, 7, 100, 300] {
            sliding_ranges(&values, len, &mut a, &mut b, &mut r);
            assert_eq!(r.len(), values.len() - len + 1);
            for (w, range) in r.iter().enumerate() {
                let win = &values[w..w + len];
                let naive = win.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
                    - win.iter().cloned().fold(f64::INFINITY, f64::min);
                assert_eq!(*range, naive);
            }
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(24))]
        #[test]
        fn agrees_with_direct_search(
            seed in 0u64..1000,
            lag in 0i64..60,
            n in 50usize..400,
            first_step in -100i64..10_000,
        ) {
            let target = Target::from_phenotype(&Phenotype::table2(), TargetId::A);
            let mut state = seed;
            let y: Vec<[f64; 2]> = (0..n as i64)
                .map(|k| {
                    let d = target.at_step(first_step + k - lag);
                    [d[0] + 0.3 * noise(&mut state), 1.1 * d[1] + 0.1 * noise(&mut state)]
                })
                .collect();
            let (e, _, _) = direct(&y, first_step, &target, 60);
            let r = shifted_nrmse(&y, first_step, &target, 60, &mut MetricScratch::default()).unwrap();
            // The chosen shift may differ only between shifts whose errors agree to ~1e-9.
            proptest::prop_assert!((r.error - e).abs() <= 1e-9 * e.max(1e-12), "{} vs {}", r.error, e);
        }
    }
}
