//! The statistical rule of early identification: a closed loop whose orbit repeats only in
//! distribution (a crawl whose contacts never repeat exactly) stops once the statistics of its
//! final windows have stopped changing and sit clear of every threshold the classifier
//! compares them with.
//!
//! Every [`crate::EarlyStop::check_every`] steps, once the output ring holds the classifier's
//! longest window, the loop computes the statistics its result would carry if it ended there
//! ([`WindowStatistics`]: the class among the subject's targets and the strict class, the
//! final bottom face, each target's shifted NRMSE, the output range, the ACF peak and the
//! final-window speed), exactly as a loop of that length would. It stops when the last
//! [`Stationary::checks`] of them agree: the same class, strict class and face at every one,
//! each statistic within its tolerance of itself over the checks, and at every check each
//! statistic the classifier compares at least that tolerance away from the threshold it is
//! compared with (so that no fluctuation of the size the checks allow could flip the label).
//! The result is then the loop's own: its final windows are the simulated steps before the
//! stop, not a continued orbit, so the values a study writes are values the loop produced.
//!
//! Why it is safe where it stops: the windows overlap the ones before, so a loop that is
//! still on its way somewhere shows it as a trend in the statistics over the checks; one that
//! is near a class boundary is left to the full length by the margins. What it cannot see is
//! an intermittent orbit whose laminar phases outlast the checks (measured in
//! docs/studies.md).

use serde::{Deserialize, Serialize};

use crate::classify::{ClassAmong, ClassificationAmong, ClassifierConfig};

/// The statistical rule's parameters; every field has the documented default.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Stationary {
    /// Consecutive checks whose statistics must agree (5, spanning 4 check intervals);
    /// 0 turns the rule off.
    pub checks: usize,
    /// Each target's shifted NRMSE: its largest change over the checks, and its least
    /// distance from the classifier's `delta_E` (and from the other target's error where
    /// both are under it) (0.02).
    pub error_tolerance: f64,
    /// The ACF peak: change, and distance from `delta_ACF` where it decides the class (0.02:
    /// a noisy crawl's ACF peak over 10 000 steps wanders by that much over a run, so a
    /// margin of 0.01 let three crawls near 0.95 stop on the wrong side of it, docs/studies.md).
    pub acf_tolerance: f64,
    /// The output range, as a fraction of the larger of its mean over the checks and the
    /// fixed-point threshold: change, and distance from the threshold where it decides
    /// the class (0.05).
    pub range_tolerance: f64,
    /// The final-window speed, m/s: its largest change over the checks (0.01).
    pub speed_tolerance: f64,
}

impl Default for Stationary {
    fn default() -> Self {
        Stationary {
            checks: 5,
            error_tolerance: 0.02,
            acf_tolerance: 0.02,
            range_tolerance: 0.05,
            speed_tolerance: 0.01,
        }
    }
}

/// The statistics a loop's result would carry if it ended at `step`.
#[derive(Clone, Debug, PartialEq)]
pub struct WindowStatistics {
    /// Closed-loop steps done.
    pub step: usize,
    /// The class among the subject's targets (the pair's `Target { 0 }` is A).
    pub class: ClassAmong,
    /// The class by the strict rule.
    pub strict_class: Option<ClassAmong>,
    /// The final window's bottom face.
    pub face: Option<u8>,
    /// Each target's shifted NRMSE, in target order.
    pub errors: Vec<f64>,
    /// `max_i range(y_i)` over the fixed-point window.
    pub output_range: f64,
    /// The ACF peak.
    pub acf: f64,
    /// The final window's speed, m/s.
    pub speed: f64,
}

impl WindowStatistics {
    /// The statistics of a classification and a final window at `step`.
    pub fn new(
        step: usize,
        classification: &ClassificationAmong,
        face: Option<u8>,
        speed: f64,
    ) -> WindowStatistics {
        WindowStatistics {
            step,
            class: classification.class,
            strict_class: classification.strict_class,
            face,
            errors: classification.errors.iter().map(|e| e.error).collect(),
            output_range: classification.output_range,
            acf: classification.acf.value,
            speed,
        }
    }
}

impl Stationary {
    /// Checks every field; `Err((field, reason))` names the field under
    /// `early_stop.stationary`.
    pub fn validate(&self) -> Result<(), (String, String)> {
        let field = |f: &str| format!("early_stop.stationary.{f}");
        if self.checks == 1 || self.checks > 100 {
            return Err((
                field("checks"),
                format!("must be 0 (off) or in 2..=100, got {}", self.checks),
            ));
        }
        for (name, v) in [
            ("error_tolerance", self.error_tolerance),
            ("acf_tolerance", self.acf_tolerance),
            ("range_tolerance", self.range_tolerance),
            ("speed_tolerance", self.speed_tolerance),
        ] {
            if !(v.is_finite() && v > 0.0 && v <= 1.0) {
                return Err((field(name), format!("must be in (0, 1], got {v}")));
            }
        }
        Ok(())
    }

    /// Whether the rule is on.
    pub fn enabled(&self) -> bool {
        self.checks >= 2
    }

    /// Whether the last [`Stationary::checks`] of `recent` (oldest first) are stationary and
    /// clear of the classifier's thresholds; `Some(worst)` gives the largest change or
    /// margin use as a fraction of its tolerance (below 1).
    pub fn holds(&self, recent: &[WindowStatistics], classifier: &ClassifierConfig) -> Option<f64> {
        if !self.enabled() || recent.len() < self.checks {
            return None;
        }
        let recent = &recent[recent.len() - self.checks..];
        let first = &recent[0];
        first.face?;
        if recent.iter().any(|s| {
            s.class != first.class
                || s.strict_class != first.strict_class
                || s.face != first.face
                || s.errors.len() != first.errors.len()
        }) {
            return None;
        }
        let mut worst = 0.0f64;
        let mut spread = |values: &mut dyn Iterator<Item = f64>, tolerance: f64| {
            let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            });
            worst = worst.max((hi - lo) / tolerance);
        };
        for k in 0..first.errors.len() {
            spread(
                &mut recent.iter().map(|s| s.errors[k]),
                self.error_tolerance,
            );
        }
        spread(&mut recent.iter().map(|s| s.acf), self.acf_tolerance);
        spread(&mut recent.iter().map(|s| s.speed), self.speed_tolerance);
        let range_mean = recent.iter().map(|s| s.output_range).sum::<f64>() / recent.len() as f64;
        let range_scale = range_mean.max(classifier.fixed_point_threshold);
        spread(
            &mut recent.iter().map(|s| s.output_range),
            self.range_tolerance * range_scale,
        );
        for s in recent {
            worst = worst.max(self.margin_use(s, classifier));
        }
        // NaN (an undefined statistic) compares false and stops nothing.
        (worst < 1.0).then_some(worst)
    }

    /// How close `s`'s deciding statistics come to the thresholds they are compared with, as
    /// a fraction of their tolerances (1 or more: within a tolerance of flipping the label).
    fn margin_use(&self, s: &WindowStatistics, c: &ClassifierConfig) -> f64 {
        let near = |value: f64, threshold: f64, tolerance: f64| {
            let d = (value - threshold).abs();
            if d.is_nan() {
                f64::INFINITY
            } else {
                tolerance / d.max(1e-300)
            }
        };
        let mut sorted = s.errors.clone();
        sorted.sort_by(f64::total_cmp);
        let best = sorted.first().copied().unwrap_or(f64::NAN);
        let mut worst = near(best, c.reconstruction_threshold, self.error_tolerance);
        if best < c.reconstruction_threshold {
            // Which target is reconstructed: decided against the runner-up under the threshold.
            if let Some(&second) = sorted.get(1)
                && second < c.reconstruction_threshold + self.error_tolerance
            {
                worst = worst.max(near(best, second, self.error_tolerance));
            }
            return worst;
        }
        let range_tolerance = self.range_tolerance * c.fixed_point_threshold;
        worst = worst.max(near(
            s.output_range,
            c.fixed_point_threshold,
            range_tolerance,
        ));
        if s.output_range < c.fixed_point_threshold {
            return worst;
        }
        worst.max(near(s.acf, c.acf_threshold, self.acf_tolerance))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stats(step: usize, class: ClassAmong, errors: [f64; 2], acf: f64) -> WindowStatistics {
        WindowStatistics {
            step,
            class,
            strict_class: Some(class),
            face: Some(3),
            errors: errors.to_vec(),
            output_range: 0.6,
            acf,
            speed: 0.4,
        }
    }

    fn periodic(step: usize) -> WindowStatistics {
        stats(step, ClassAmong::Periodic, [0.40, 0.90], 0.99)
    }

    #[test]
    fn steady_statistics_clear_of_the_thresholds_stop() {
        let rule = Stationary::default();
        let c = ClassifierConfig::default();
        let run: Vec<_> = (0..5).map(|k| periodic(10_000 + 1000 * k)).collect();
        let worst = rule.holds(&run, &c).expect("stationary");
        assert!(worst < 1.0);
        // Too few checks yet.
        assert_eq!(rule.holds(&run[1..], &c), None);
        // Off.
        let off = Stationary { checks: 0, ..rule };
        assert_eq!(off.holds(&run, &c), None);
    }

    #[test]
    fn a_trend_a_changed_label_or_a_near_threshold_does_not_stop() {
        let rule = Stationary::default();
        let c = ClassifierConfig::default();
        let base: Vec<_> = (0..5).map(|k| periodic(1000 * k)).collect();
        // E_A falling by 0.01 a check: 0.04 over the checks, twice the tolerance.
        let mut trend = base.clone();
        for (k, s) in trend.iter_mut().enumerate() {
            s.errors[0] = 0.40 - 0.01 * k as f64;
        }
        assert_eq!(rule.holds(&trend, &c), None);
        // The face changes at the last check.
        let mut rolled = base.clone();
        rolled[4].face = Some(7);
        assert_eq!(rule.holds(&rolled, &c), None);
        // The strict class differs.
        let mut strict = base.clone();
        strict[2].strict_class = Some(ClassAmong::Other);
        assert_eq!(rule.holds(&strict, &c), None);
        // Steady, but E_A within 0.02 of delta_E = 0.30.
        let mut near = base.clone();
        for s in &mut near {
            s.errors[0] = 0.31;
        }
        assert_eq!(rule.holds(&near, &c), None);
        // Steady, but the ACF peak within 0.02 of delta_ACF = 0.95.
        let mut acf = base.clone();
        for s in &mut acf {
            s.acf = 0.955;
        }
        assert_eq!(rule.holds(&acf, &c), None);
        // The speed wanders by more than 0.01 m/s.
        let mut speed = base.clone();
        speed[3].speed = 0.42;
        assert_eq!(rule.holds(&speed, &c), None);
        // An undefined statistic stops nothing.
        let mut nan = base;
        nan[1].acf = f64::NAN;
        assert_eq!(rule.holds(&nan, &c), None);
    }

    #[test]
    fn a_trained_attractor_needs_a_margin_from_the_other_target_only_when_both_are_under() {
        let rule = Stationary::default();
        let c = ClassifierConfig::default();
        let close: Vec<_> = (0..5)
            .map(|k| {
                stats(
                    1000 * k,
                    ClassAmong::Target { index: 0 },
                    [0.10, 0.11],
                    0.99,
                )
            })
            .collect();
        assert_eq!(rule.holds(&close, &c), None, "A against B within 0.01");
        let clear: Vec<_> = (0..5)
            .map(|k| {
                stats(
                    1000 * k,
                    ClassAmong::Target { index: 0 },
                    [0.10, 0.90],
                    0.99,
                )
            })
            .collect();
        assert!(rule.holds(&clear, &c).is_some());
        // A fixed point's ACF is not what decides it.
        let still: Vec<_> = (0..5)
            .map(|k| WindowStatistics {
                output_range: 0.002,
                ..stats(1000 * k, ClassAmong::FixedPoint, [0.6, 0.9], 0.951)
            })
            .collect();
        assert!(rule.holds(&still, &c).is_some());
    }

    #[test]
    fn validation_names_the_field() {
        let bad = Stationary {
            checks: 1,
            ..Stationary::default()
        };
        assert_eq!(
            bad.validate().unwrap_err().0,
            "early_stop.stationary.checks"
        );
        let bad = Stationary {
            speed_tolerance: 0.0,
            ..Stationary::default()
        };
        assert_eq!(
            bad.validate().unwrap_err().0,
            "early_stop.stationary.speed_tolerance"
        );
    }
}
