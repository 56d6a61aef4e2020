//! Attractor classification of a closed-loop output (Appendix C; reference `classify`):
//! Attractor A or B (reconstructed target), fixed point, periodic / quasi-periodic, or other.
//!
//! # Rules (checked in this order, as in the paper)
//!
//! 1. **A / B**: `E_X = min_s E(s)` is the shifted NRMSE ([`crate::metrics::shifted_nrmse`],
//!    shifts `0..=max_shift`) of the final `T' = 6000` outputs against target X. If
//!    `min(E_A, E_B) < 0.30`, the class is the target with the smaller error (A on a tie).
//! 2. **Fixed point**: `E = max_i (max_t y_i - min_t y_i)` over the final 2000 outputs;
//!    `E < 0.01`.
//! 3. **Periodic or quasi-periodic**: the channel-mean ACF
//!    ([`crate::metrics::autocorrelation`]) of the final `T' = 10 000` outputs exceeds 0.95 at
//!    some lag in `51..=L`, with `L = min(5000, T' / 2)`.
//! 4. Otherwise **other**.
//!
//! All diagnostics are computed whatever the class (as the reference reports them).
//!
//! # The strict rule
//!
//! Rule 1 holds the *mean* of the two channels' errors under 0.30, so an output whose second
//! channel barely moves can still be "A" (`E_1` 0.05, `E_2` 0.35). The strict rule asks each
//! channel's error, at the mean's best shift, to be under the threshold: among the targets
//! that pass, the one with the smaller mean error wins (the first on a tie); rules 2-4 are
//! unchanged. Every classification reports the strict class beside the paper's
//! ([`Classification::strict_class`]); [`ClassifierConfig::strict`] makes it the class
//! (default off, so every stored class keeps its bits).
//!
//! Short series (test runs): each window is `min(configured length, available samples)`, and
//! the ACF's largest lag is capped at half the ACF window (the reference's default
//! `max_lag = T // 2`, which is 5000 for `T' = 10 000`). If that leaves no lag `>= 51`, the ACF
//! peak is reported as 0 with no lag and the series is not called periodic.

use serde::{Deserialize, Serialize};

use crate::metrics::{
    AcfPeak, MetricError, MetricScratch, ShiftedNrmse, acf_peak, final_window, shifted_nrmse,
};

fn is_false(b: &bool) -> bool {
    !b
}
use crate::target::Target;

/// The five attractor groups of Appendix C.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AttractorClass {
    /// Reconstructs target A.
    A,
    /// Reconstructs target B.
    B,
    /// Settles to a fixed point.
    FixedPoint,
    /// Periodic or quasi-periodic, but neither target.
    Periodic,
    /// Anything else (e.g. chaotic).
    Other,
}

impl std::fmt::Display for AttractorClass {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            AttractorClass::A => "A",
            AttractorClass::B => "B",
            AttractorClass::FixedPoint => "fixed point",
            AttractorClass::Periodic => "periodic",
            AttractorClass::Other => "other",
        })
    }
}

/// Thresholds and windows of the classifier; `Default` is Appendix C.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ClassifierConfig {
    /// `T'` of the A/B test: final outputs compared with each target (6000).
    pub reconstruction_window: usize,
    /// `delta_E` of the A/B test (0.30); strict `<`.
    pub reconstruction_threshold: f64,
    /// Largest time shift of the A/B test (500, as for `F3`).
    pub max_shift: usize,
    /// `T'` of the fixed-point test (2000).
    pub fixed_point_window: usize,
    /// `delta_E` of the fixed-point test (0.01); strict `<`.
    pub fixed_point_threshold: f64,
    /// `T'` of the periodicity test (10 000).
    pub acf_window: usize,
    /// `delta_ACF` (0.95); strict `>`.
    pub acf_threshold: f64,
    /// Smallest lag searched (51, i.e. `lag > 50`).
    pub acf_min_lag: usize,
    /// Largest lag searched (5000), further capped at half the ACF window.
    pub acf_max_lag: usize,
    /// Classify by the strict rule (module docs: each channel under the threshold) instead
    /// of the paper's mean (false).
    #[serde(skip_serializing_if = "is_false")]
    pub strict: bool,
}

impl Default for ClassifierConfig {
    fn default() -> Self {
        ClassifierConfig {
            reconstruction_window: 6000,
            reconstruction_threshold: 0.30,
            max_shift: 500,
            fixed_point_window: 2000,
            fixed_point_threshold: 0.01,
            acf_window: 10_000,
            acf_threshold: 0.95,
            acf_min_lag: 51,
            acf_max_lag: 5000,
            strict: false,
        }
    }
}

/// The class with every quantity that decided it.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Classification {
    /// Shifted NRMSE against target A over the reconstruction window.
    pub error_a: ShiftedNrmse,
    /// Shifted NRMSE against target B over the reconstruction window.
    pub error_b: ShiftedNrmse,
    /// `max_i range(y_i)` over the fixed-point window.
    pub output_range: f64,
    /// ACF peak over the periodicity window and lags.
    pub acf: AcfPeak,
    /// The resulting class (the strict rule's with [`ClassifierConfig::strict`]).
    pub class: AttractorClass,
    /// The class by the strict rule (module docs); None in results stored before it was
    /// computed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub strict_class: Option<AttractorClass>,
}

/// Classifies the closed-loop output `y`, whose first sample is at global reservoir step
/// `first_step`, against the two training targets (module docs for the rules).
pub fn classify(
    y: &[[f64; 2]],
    first_step: i64,
    target_a: &Target,
    target_b: &Target,
    config: &ClassifierConfig,
    scratch: &mut MetricScratch,
) -> Result<Classification, MetricError> {
    let among = classify_among(y, first_step, &[*target_a, *target_b], config, scratch)?;
    let [error_a, error_b] = [among.errors[0], among.errors[1]];
    // Rule 1 exactly as it has always been written (a NaN error compares as here).
    let paper = if error_a.error.min(error_b.error) < config.reconstruction_threshold {
        if error_a.error <= error_b.error {
            AttractorClass::A
        } else {
            AttractorClass::B
        }
    } else if among.output_range < config.fixed_point_threshold {
        AttractorClass::FixedPoint
    } else if among.acf.value > config.acf_threshold {
        AttractorClass::Periodic
    } else {
        AttractorClass::Other
    };
    let strict = match among.strict_class.expect("classify_among judges strictly") {
        ClassAmong::Target { index: 0 } => AttractorClass::A,
        ClassAmong::Target { .. } => AttractorClass::B,
        ClassAmong::FixedPoint => AttractorClass::FixedPoint,
        ClassAmong::Periodic => AttractorClass::Periodic,
        ClassAmong::Other => AttractorClass::Other,
    };
    Ok(Classification {
        error_a,
        error_b,
        output_range: among.output_range,
        acf: among.acf,
        class: if config.strict { strict } else { paper },
        strict_class: Some(strict),
    })
}

/// The class of an output among any number of targets (a training plan's K): rule 1 of the
/// module docs against each target, the nearest under the threshold winning (the first on a
/// tie), then rules 2-4 unchanged.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "class")]
pub enum ClassAmong {
    /// Reconstructs the target at `index` (in the plan's target order).
    Target {
        /// Position of the target.
        index: usize,
    },
    /// Settles to a fixed point.
    FixedPoint,
    /// Periodic or quasi-periodic, but no target.
    Periodic,
    /// Anything else.
    Other,
}

/// [`classify_among`]'s class with every quantity that decided it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClassificationAmong {
    /// Shifted NRMSE against each target, in target order.
    pub errors: Vec<ShiftedNrmse>,
    /// `max_i range(y_i)` over the fixed-point window.
    pub output_range: f64,
    /// ACF peak over the periodicity window and lags.
    pub acf: AcfPeak,
    /// The resulting class (the strict rule's with [`ClassifierConfig::strict`]).
    pub class: ClassAmong,
    /// The class by the strict rule; None in results stored before it was computed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub strict_class: Option<ClassAmong>,
}

/// Classifies `y` (first sample at global step `first_step`) among `targets`; with the two
/// targets of a phenotype it is [`classify`], bit for bit (the same windows, in the same order).
pub fn classify_among(
    y: &[[f64; 2]],
    first_step: i64,
    targets: &[Target],
    config: &ClassifierConfig,
    scratch: &mut MetricScratch,
) -> Result<ClassificationAmong, MetricError> {
    if y.is_empty() {
        return Err(MetricError::Empty { series: "output" });
    }
    let (window, start) = final_window(y, first_step, config.reconstruction_window);
    let errors = targets
        .iter()
        .map(|target| shifted_nrmse(window, start, target, config.max_shift, scratch))
        .collect::<Result<Vec<_>, _>>()?;

    let (window, _) = final_window(y, first_step, config.fixed_point_window);
    let output_range = (0..2)
        .map(|c| {
            let (low, high) = window
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                    (l.min(v[c]), h.max(v[c]))
                });
            high - low
        })
        .fold(0.0, f64::max);

    let (window, _) = final_window(y, first_step, config.acf_window);
    let max_lag = config.acf_max_lag.min(window.len() / 2);
    let acf = if config.acf_min_lag <= max_lag {
        acf_peak(window, config.acf_min_lag, max_lag, scratch)?
    } else {
        AcfPeak {
            value: 0.0,
            lag: None,
        }
    };

    // The first strictly smallest error (A on a tie with B, as before).
    let nearest = errors
        .iter()
        .enumerate()
        .fold(None, |best: Option<(usize, f64)>, (k, e)| match best {
            Some((_, b)) if b <= e.error => best,
            _ => Some((k, e.error)),
        });
    let threshold = config.reconstruction_threshold;
    let otherwise = || {
        if output_range < config.fixed_point_threshold {
            ClassAmong::FixedPoint
        } else if acf.value > config.acf_threshold {
            ClassAmong::Periodic
        } else {
            ClassAmong::Other
        }
    };
    let paper = match nearest {
        Some((index, error)) if error < threshold => ClassAmong::Target { index },
        _ => otherwise(),
    };
    // The strict rule: the nearest of the targets whose every channel is under the threshold.
    let strict = errors
        .iter()
        .enumerate()
        .filter(|(_, e)| e.worst_channel() < threshold)
        .fold(None, |best: Option<(usize, f64)>, (k, e)| match best {
            Some((_, b)) if b <= e.error => best,
            _ => Some((k, e.error)),
        })
        .map_or_else(otherwise, |(index, _)| ClassAmong::Target { index });
    Ok(ClassificationAmong {
        errors,
        output_range,
        acf,
        class: if config.strict { strict } else { paper },
        strict_class: Some(strict),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::phenotype::Phenotype;

    /// Small deterministic PRNG (SplitMix64) in [-0.5, 0.5).
    fn noise(state: &mut u64) -> f64 {
        *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = *state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }

    const T0: i64 = 20_000;
    const LEN: usize = 20_000;

    fn run(y: &[[f64; 2]]) -> Classification {
        let [a, b] = Target::pair(&Phenotype::table2());
        classify(
            y,
            T0,
            &a,
            &b,
            &ClassifierConfig::default(),
            &mut MetricScratch::default(),
        )
        .unwrap()
    }

    fn series(f: impl FnMut(f64) -> [f64; 2]) -> Vec<[f64; 2]> {
        (0..LEN).map(|k| k as f64).map(f).collect()
    }

    #[test]
    fn reconstructed_targets_are_a_and_b() {
        let [a, b] = Target::pair(&Phenotype::table2());
        for (target, class) in [(a, AttractorClass::A), (b, AttractorClass::B)] {
            // Lagging by 200 steps with a little noise.
            let mut state = 1u64;
            let y: Vec<[f64; 2]> = (0..LEN as i64)
                .map(|k| {
                    let d = target.at_step(T0 + k - 200);
                    [
                        d[0] + 0.01 * noise(&mut state),
                        d[1] + 0.001 * noise(&mut state),
                    ]
                })
                .collect();
            let c = run(&y);
            assert_eq!(c.class, class, "{c:?}");
        }
    }

    #[test]
    fn among_three_targets_the_nearest_under_the_threshold_wins() {
        let [a, b] = Target::pair(&Phenotype::table2());
        let mut c = a;
        c.channels[0].angular_frequency = 20.0;
        c.channels[1].offset = 0.9;
        let config = ClassifierConfig::default();
        let mut scratch = MetricScratch::default();
        for (k, target) in [a, b, c].iter().enumerate() {
            let y: Vec<[f64; 2]> = (0..LEN as i64).map(|t| target.at_step(T0 + t)).collect();
            let among = classify_among(&y, T0, &[a, b, c], &config, &mut scratch).unwrap();
            assert_eq!(among.class, ClassAmong::Target { index: k }, "{among:?}");
            assert_eq!(among.errors.len(), 3);
            // With A and B alone it is `classify`, quantity for quantity.
            let two = classify(&y, T0, &a, &b, &config, &mut scratch).unwrap();
            let pair = classify_among(&y, T0, &[a, b], &config, &mut scratch).unwrap();
            assert_eq!((two.error_a, two.error_b), (pair.errors[0], pair.errors[1]));
            assert_eq!(two.acf, pair.acf);
        }
        let mut state = 7u64;
        let y = series(|_| [0.5 + 0.3 * noise(&mut state), 0.6 + 0.3 * noise(&mut state)]);
        let among = classify_among(&y, T0, &[a, b, c], &config, &mut scratch).unwrap();
        assert_eq!(among.class, ClassAmong::Other);
    }

    #[test]
    fn a_flat_channel_is_a_by_the_papers_rule_and_not_by_the_strict_one() {
        let [a, b] = Target::pair(&Phenotype::table2());
        // y1 follows A with a lag; y2 sits at A's offset with a tiny wobble: E_1 = 0,
        // E_2 about 0.35, their mean under 0.30.
        let offset = a.channels[1].offset;
        let y = series(|t| {
            [
                a.at_step(T0 + t as i64 - 120)[0],
                offset + 1e-3 * (t / 7.0).sin(),
            ]
        });
        let paper = run(&y);
        assert_eq!(paper.class, AttractorClass::A, "{paper:?}");
        assert!(paper.error_a.per_channel[1] > 0.30);
        assert_eq!(paper.error_a.flat_channels(), [false, true]);
        let strict = paper.strict_class.unwrap();
        assert_ne!(strict, AttractorClass::A);
        assert_ne!(strict, AttractorClass::B);
        let config = ClassifierConfig {
            strict: true,
            ..ClassifierConfig::default()
        };
        let mut scratch = MetricScratch::default();
        let c = classify(&y, T0, &a, &b, &config, &mut scratch).unwrap();
        assert_eq!((c.class, c.strict_class), (strict, Some(strict)));
        // Everything but the class is the same quantities.
        assert_eq!(
            (c.error_a, c.error_b, c.acf),
            (paper.error_a, paper.error_b, paper.acf)
        );
        // Among the pair, classify_among says the same.
        let among = classify_among(&y, T0, &[a, b], &config, &mut scratch).unwrap();
        assert!(!matches!(among.class, ClassAmong::Target { .. }));
        let among =
            classify_among(&y, T0, &[a, b], &ClassifierConfig::default(), &mut scratch).unwrap();
        assert_eq!(among.class, ClassAmong::Target { index: 0 });

        // Both channels following: A by either rule.
        let y = series(|t| a.at_step(T0 + t as i64 - 120));
        let c = classify(&y, T0, &a, &b, &config, &mut scratch).unwrap();
        assert_eq!(
            (c.class, c.strict_class),
            (AttractorClass::A, Some(AttractorClass::A))
        );
    }

    #[test]
    fn fixed_point() {
        // Decays onto (0.4, 0.7): the final 2000 steps vary by far less than 0.01.
        let y = series(|t| {
            let e = (-t / 500.0).exp();
            [0.4 + 0.3 * e * (0.3 * t).sin(), 0.7 + 0.2 * e]
        });
        let c = run(&y);
        assert_eq!(c.class, AttractorClass::FixedPoint, "{c:?}");
        assert!(c.output_range < 1e-10);
    }

    #[test]
    fn periodic() {
        // A non-sinusoidal periodic orbit with period 300 steps, unrelated to either target.
        let y = series(|t| {
            let p = 2.0 * std::f64::consts::PI * t / 300.0;
            [
                0.5 + 0.3 * p.sin() + 0.1 * (3.0 * p).cos(),
                0.8 + 0.2 * (2.0 * p).sin(),
            ]
        });
        let c = run(&y);
        assert_eq!(c.class, AttractorClass::Periodic, "{c:?}");
        assert!(c.acf.value > 0.999);
        assert_eq!(c.acf.lag.unwrap() % 300, 0);
    }

    #[test]
    fn quasi_periodic() {
        // Two incommensurate frequencies (ratio the golden mean): some lag up to 5000 brings both
        // channels back close to their phase, so the ACF exceeds 0.95.
        let golden = (1.0 + 5f64.sqrt()) / 2.0;
        let y = series(|t| {
            let p = 2.0 * std::f64::consts::PI * t / 130.0;
            [
                0.5 + 0.2 * p.sin() + 0.1 * (golden * p).sin(),
                0.6 + 0.2 * (golden * p).cos(),
            ]
        });
        let c = run(&y);
        assert_eq!(c.class, AttractorClass::Periodic, "{c:?}");
        assert!(c.acf.lag.unwrap() > 50);
    }

    #[test]
    fn noise_is_other() {
        let mut state = 42u64;
        let y = series(|_| [0.5 + 0.3 * noise(&mut state), 0.6 + 0.3 * noise(&mut state)]);
        let c = run(&y);
        assert_eq!(c.class, AttractorClass::Other, "{c:?}");
        assert!(c.acf.value < 0.2);
        assert!(c.error_a.error > 0.3 && c.error_b.error > 0.3);
    }

    #[test]
    fn short_series_use_what_is_available() {
        let y = series(|t| [0.5 + 0.3 * (t / 20.0).sin(), 0.6]);
        let [a, b] = Target::pair(&Phenotype::table2());
        let mut scratch = MetricScratch::default();
        let config = ClassifierConfig::default();
        let c = classify(&y[..300], T0, &a, &b, &config, &mut scratch).unwrap();
        // Channel 2 is constant: the ACF is undefined, so the peak is 0 without a lag.
        assert_eq!(
            c.acf,
            AcfPeak {
                value: 0.0,
                lag: None
            }
        );
        assert_eq!(c.class, AttractorClass::Other);
        let c = classify(&y[..80], T0, &a, &b, &config, &mut scratch).unwrap();
        assert_eq!(c.acf.lag, None, "max lag 40 < 51: nothing searched");
        assert!(classify(&[], T0, &a, &b, &config, &mut scratch).is_err());
    }
}
