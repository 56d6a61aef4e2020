//! The three fitness objectives of the genetic algorithm (paper Sec. III C), all maximised:
//! `F1` locomotion, `F2` behaviour difference, `F3` reconstruction; and the one definition of
//! the worst-case values given to failed or diverged evaluations.
//!
//! * `F1 = dist_A + dist_B`: the xy distance of the centre of mass between the first and last
//!   of the final 5000 open-loop steps, summed over simulations A and B
//!   ([`crate::metrics::locomotion_distance`]).
//! * `F2`: the behaviour difference of the open-loop reservoir records
//!   ([`crate::metrics::behavior_difference`], RMSE normalisation by default).
//! * `F3 = -(F3A + F3B)`: `F3X` is the shifted NRMSE ([`crate::metrics::shifted_nrmse`], shifts
//!   `0..=500`) of the closed-loop output `y_X` over its final 5000 steps against `d_X`, each
//!   capped at [`RECONSTRUCTION_ERROR_CAP`]. With [`FitnessConfig::strict_reconstruction`]
//!   `F3X` is instead the larger channel's error at that shift, `max(E_1, E_2)`, so a
//!   channel that does nothing cannot hide behind the other (off by default: the paper's).
//!
//! # Worst-case values
//!
//! [`Fitness::WORST`] is `(F1, F2, F3) = (0, 0, -2 * RECONSTRUCTION_ERROR_CAP) = (0, 0, -20)`:
//!
//! * 0 is the smallest possible distance and the smallest possible error, so `F1 = F2 = 0`
//!   is never better than any real evaluation.
//! * `F3` errors are not bounded above, so they are capped. `10` is well beyond every failure
//!   mode that still means something: an output sitting at the target's offset scores about
//!   0.35 per channel, an output in anti-phase about 0.7, and the reference's worst finite
//!   failures (fixed points far from the target offset) score 5 to 10. Beyond the cap the
//!   ordering carries no information about learnability, and an uncapped error (e.g. 1e6 from
//!   an output that ran away without tripping the blow-up check) would dominate NSGA-II's
//!   crowding distances. Any error that is larger, NaN or infinite is replaced by the cap, so a
//!   diverged closed loop gets exactly the worst `F3` and no fitness is ever NaN or infinite.
//!
//! All values are finite, so NSGA-II can compare and crowd them without special cases.

use serde::{Deserialize, Serialize};

use crate::metrics::{
    BehaviorDifferenceConfig, MetricError, MetricScratch, ShiftedNrmse, final_window,
    locomotion_distance, shifted_nrmse,
};
use crate::target::Target;

/// Largest per-target reconstruction error `F3A`, `F3B` that counts (module docs).
pub const RECONSTRUCTION_ERROR_CAP: f64 = 10.0;

/// The three objectives, all to be maximised.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fitness {
    /// `F1`: summed open-loop locomotion distance in metres.
    pub locomotion: f64,
    /// `F2`: behaviour difference of the open-loop reservoir records.
    pub behavior_difference: f64,
    /// `F3 = -(F3A + F3B)`, in `[-2 * RECONSTRUCTION_ERROR_CAP, 0]`.
    pub reconstruction: f64,
}

impl Fitness {
    /// The value of a failed evaluation (module docs): `(0, 0, -20)`.
    pub const WORST: Fitness = Fitness {
        locomotion: 0.0,
        behavior_difference: 0.0,
        reconstruction: -2.0 * RECONSTRUCTION_ERROR_CAP,
    };

    /// Builds a fitness, replacing any non-finite or out-of-range component by its worst value
    /// (negative or non-finite `F1`/`F2` become 0; `F3` is clamped to `[-20, 0]`, NaN gives -20).
    pub fn new(locomotion: f64, behavior_difference: f64, reconstruction: f64) -> Self {
        let non_negative = |x: f64| if x.is_finite() && x > 0.0 { x } else { 0.0 };
        let reconstruction = if reconstruction.is_nan() {
            Self::WORST.reconstruction
        } else {
            reconstruction.clamp(Self::WORST.reconstruction, 0.0)
        };
        Fitness {
            locomotion: non_negative(locomotion),
            behavior_difference: non_negative(behavior_difference),
            reconstruction,
        }
    }

    /// `[F1, F2, F3]`, the objective vector for the optimiser.
    pub fn to_array(&self) -> [f64; 3] {
        [
            self.locomotion,
            self.behavior_difference,
            self.reconstruction,
        ]
    }
}

/// Windows and shifts of the objectives; `Default` is the paper's (and the reference's).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FitnessConfig {
    /// Final open-loop steps over which `F1` measures the distance (5000).
    pub locomotion_window: usize,
    /// `F2` settings (final 5000 steps, shifts 0..=500, RMSE).
    pub behavior: BehaviorDifferenceConfig,
    /// Final closed-loop steps over which `F3` compares output and target (5000).
    pub reconstruction_window: usize,
    /// Largest time shift of `F3` (500).
    pub reconstruction_max_shift: usize,
    /// `F3X = max(E_1, E_2)` at the best shift instead of their mean (module docs; false).
    #[serde(skip_serializing_if = "is_false")]
    pub strict_reconstruction: bool,
}

fn is_false(b: &bool) -> bool {
    !b
}

impl Default for FitnessConfig {
    fn default() -> Self {
        FitnessConfig {
            locomotion_window: 5000,
            behavior: BehaviorDifferenceConfig::default(),
            reconstruction_window: 5000,
            reconstruction_max_shift: 500,
            strict_reconstruction: false,
        }
    }
}

/// `F1 = dist_A + dist_B` over the final `locomotion_window` steps of each centre-of-mass track
/// (0 if the sum is not finite).
pub fn locomotion_fitness(com_a: &[[f64; 3]], com_b: &[[f64; 3]], config: &FitnessConfig) -> f64 {
    let f1 = locomotion_distance(com_a, config.locomotion_window)
        + locomotion_distance(com_b, config.locomotion_window);
    if f1.is_finite() {
        f1
    } else {
        Fitness::WORST.locomotion
    }
}

/// `F3X`: the shifted NRMSE of the final `reconstruction_window` samples of the closed-loop
/// output `y` (whose first sample is at global step `first_step`) against `target`.
pub fn reconstruction_error(
    y: &[[f64; 2]],
    first_step: i64,
    target: &Target,
    config: &FitnessConfig,
    scratch: &mut MetricScratch,
) -> Result<ShiftedNrmse, MetricError> {
    let (window, start) = final_window(y, first_step, config.reconstruction_window);
    shifted_nrmse(
        window,
        start,
        target,
        config.reconstruction_max_shift,
        scratch,
    )
}

impl FitnessConfig {
    /// `F3X` from a target's shifted NRMSE: its mean error (the paper's) or, with
    /// `strict_reconstruction`, its worse channel's; capped, a NaN or infinity scoring the cap.
    pub fn reconstruction_term(&self, error: &ShiftedNrmse) -> f64 {
        let e = if self.strict_reconstruction {
            error.worst_channel()
        } else {
            error.error
        };
        if e.is_finite() {
            e.min(RECONSTRUCTION_ERROR_CAP)
        } else {
            RECONSTRUCTION_ERROR_CAP
        }
    }
}

/// `min(error, cap)`, with `None` (no usable closed loop), NaN and infinities mapped to the cap.
pub fn capped_reconstruction_error(error: Option<f64>) -> f64 {
    match error {
        Some(e) if e.is_finite() => e.clamp(0.0, RECONSTRUCTION_ERROR_CAP),
        _ => RECONSTRUCTION_ERROR_CAP,
    }
}

/// `F3 = -(cap(F3A) + cap(F3B))` (see [`capped_reconstruction_error`]); always in `[-20, 0]`.
pub fn reconstruction_fitness(error_a: Option<f64>, error_b: Option<f64>) -> f64 {
    -(capped_reconstruction_error(error_a) + capped_reconstruction_error(error_b))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::phenotype::Phenotype;
    use crate::target::TargetId;

    #[test]
    fn worst_is_finite_and_dominated() {
        let w = Fitness::WORST.to_array();
        assert!(w.iter().all(|x| x.is_finite()));
        assert_eq!(w, [0.0, 0.0, -20.0]);
        assert_eq!(
            reconstruction_fitness(None, None),
            Fitness::WORST.reconstruction
        );
        assert_eq!(
            reconstruction_fitness(Some(f64::NAN), Some(f64::INFINITY)),
            -20.0
        );
        assert_eq!(reconstruction_fitness(Some(1e300), Some(0.25)), -10.25);
        assert_eq!(
            reconstruction_fitness(Some(0.28846651057063977), Some(0.2944607294915732)),
            -0.582927240062213
        );
        let f = Fitness::new(f64::NAN, f64::INFINITY, f64::NAN);
        assert_eq!(f, Fitness::WORST);
        let f = Fitness::new(2.657, 1.4121, -100.0);
        assert_eq!(f.to_array(), [2.657, 1.4121, -20.0]);
    }

    #[test]
    fn locomotion_and_reconstruction() {
        let config = FitnessConfig::default();
        let line =
            |v: f64| -> Vec<[f64; 3]> { (0..20_000).map(|k| [v * k as f64, 0.0, 0.3]).collect() };
        let f1 = locomotion_fitness(&line(1e-3), &line(-2e-4), &config);
        assert!((f1 - 4999.0 * 1.2e-3).abs() < 1e-9);
        let mut bad = line(1e-3);
        bad[19_999][0] = f64::NAN;
        assert_eq!(locomotion_fitness(&bad, &line(1e-3), &config), 0.0);

        let target = Target::from_phenotype(&Phenotype::table2(), TargetId::B);
        // Closed loop from global step 20000, 20000 steps, lagging by 274 steps.
        let y: Vec<[f64; 2]> = (0..20_000)
            .map(|k| target.at_step(20_000 + k - 274))
            .collect();
        let mut scratch = MetricScratch::default();
        let e = reconstruction_error(&y, 20_000, &target, &config, &mut scratch).unwrap();
        assert_eq!((e.error, e.shift), (0.0, 274));

        // A flat second channel: the paper's F3X is the mean, the strict one the worse channel.
        let offset = target.channels[1].offset;
        let flat: Vec<[f64; 2]> = y.iter().map(|v| [v[0], offset]).collect();
        let e = reconstruction_error(&flat, 20_000, &target, &config, &mut scratch).unwrap();
        let strict = FitnessConfig {
            strict_reconstruction: true,
            ..config
        };
        assert_eq!(config.reconstruction_term(&e), e.error);
        assert_eq!(strict.reconstruction_term(&e), e.per_channel[1]);
        assert!(strict.reconstruction_term(&e) > 0.30 && e.error < 0.30);
    }
}
