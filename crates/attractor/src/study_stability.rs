//! Basin stability (the `stability` study, after Attractors.jl's `basins_fractions` with
//! random sampling, Datseris et al. 2023): the initial conditions it draws, and the basin
//! fractions with their 95 % Wilson intervals.
//!
//! **The distribution.** Sample `i` is an open-loop drive `u_{p,q}` of `drive_steps` steps
//! (the paper's Eqs. basin_input and basin_param) from rest on a bottom face, with `p`, `q`
//! uniform in the study's `p` and `q` ranges (default `[0, 1]^2`, every mixture of the two
//! targets) and the face uniform over the study's `faces` (default all 20): the union of the
//! paper's two families of initial conditions, the bottom faces (Fig. 5) and the drives
//! (Fig. 7). Draws come from SplitMix64 keyed by `(seed, i)` alone, so the first `n` samples
//! of a study of `N > n` are the samples of a study of `n` (the fractions at 100, 400 and 1 600
//! samples come from one study of 1 600).
//!
//! **The interval.** For `k` of `n` samples in a basin, the Wilson score interval at
//! `z = 1.96` (Wilson 1927): unlike the normal approximation it stays inside `[0, 1]` and is
//! not empty at `k = 0` or `k = n`, which small basins need.

use crate::closed_loop_spec::BodyBounds;
use crate::splitmix::{splitmix64, unit};
use crate::study::{StudyError, StudySpec, bad};

/// The normal quantile of a two-sided 95 % interval.
pub const Z95: f64 = 1.959_963_984_540_054;

/// Most samples of one `stability` study.
pub const MAX_STABILITY_SAMPLES: usize = 100_000;

/// The sample sizes at which a `stability` study reports its fractions: 100, 400, 1 600, ...
/// (each four times the last, so the interval halves) below `samples`, then `samples`.
pub fn stability_prefixes(samples: usize) -> Vec<usize> {
    let mut out = Vec::new();
    let mut n = 100;
    while n < samples {
        out.push(n);
        n *= 4;
    }
    out.push(samples);
    out
}

/// One drawn initial condition of a `stability` study.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StabilityDraw {
    /// The drive's mixture of channel 1.
    pub p: f64,
    /// The drive's mixture of channel 2.
    pub q: f64,
    /// The rest face the drive starts from.
    pub face: u8,
}

impl StudySpec {
    /// Sample `index` of this `stability` study (module docs): a function of `seed`, `index`
    /// and the ranges only.
    pub fn stability_draw(&self, index: usize) -> StabilityDraw {
        // Three independent streams per sample: the key spreads (seed, index) over the state.
        let key = splitmix64(self.seed ^ splitmix64(index as u64));
        let draw = |k: u64| unit(splitmix64(key.wrapping_add(k)));
        let within = |r: [f64; 2], u: f64| r[0] + (r[1] - r[0]) * u;
        let faces = self.faces.len().max(1);
        let pick = ((draw(3) * faces as f64) as usize).min(faces - 1);
        StabilityDraw {
            p: within(self.p, draw(1)),
            q: within(self.q, draw(2)),
            face: self.faces.get(pick).copied().unwrap_or(1),
        }
    }
}

/// The 95 % Wilson score interval of `k` successes in `n` trials (module docs); `(0, 1)` for
/// `n = 0`.
pub fn wilson_interval(k: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    // The exact ends at k = 0 and k = n (the formula gives them only up to rounding).
    let (at_zero, at_all) = (k == 0, k == n);
    let (k, n) = (k as f64, n as f64);
    let z2 = Z95 * Z95;
    let p = k / n;
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = Z95 * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt() / (1.0 + z2 / n);
    let low = if at_zero {
        0.0
    } else {
        (centre - half).max(0.0)
    };
    let high = if at_all {
        1.0
    } else {
        (centre + half).min(1.0)
    };
    (low, high)
}

/// One attractor's share of the first `samples` samples.
#[derive(Clone, Debug, PartialEq)]
pub struct BasinFraction {
    /// The sample size.
    pub samples: usize,
    /// The attractor (`attractor_label`).
    pub attractor: String,
    /// Samples that reached it.
    pub count: usize,
    /// `count / samples`.
    pub fraction: f64,
    /// The 95 % Wilson interval's ends.
    pub low: f64,
    /// See `low`.
    pub high: f64,
}

/// The basin fractions of `labels` (one per sample, in sample order) at each of `prefixes`,
/// attractors in the order of `order` (those absent from a prefix have count 0).
pub fn basin_fractions(
    labels: &[String],
    prefixes: &[usize],
    order: &[String],
) -> Vec<BasinFraction> {
    let mut out = Vec::new();
    for &n in prefixes {
        let n = n.min(labels.len());
        for attractor in order {
            let count = labels[..n].iter().filter(|l| *l == attractor).count();
            let (low, high) = wilson_interval(count, n);
            out.push(BasinFraction {
                samples: n,
                attractor: attractor.clone(),
                count,
                fraction: if n == 0 { 0.0 } else { count as f64 / n as f64 },
                low,
                high,
            });
        }
    }
    out
}

impl StudySpec {
    /// The fields a `stability` study uses: `samples` (at least one), `faces`, the drives'
    /// ranges and length; `drive_face` is refused (the face is drawn).
    pub(crate) fn validate_stability(&self, body: BodyBounds) -> Result<(), StudyError> {
        self.validate_draws(1, body)
    }

    /// The sampler's fields, for `stability` and `continuation`: `samples` in
    /// `least..=`[`MAX_STABILITY_SAMPLES`], no `drive_face` (the face is drawn from `faces`),
    /// the faces and the drives.
    pub(crate) fn validate_draws(&self, least: usize, body: BodyBounds) -> Result<(), StudyError> {
        if !(least..=MAX_STABILITY_SAMPLES).contains(&self.samples) {
            return Err(bad(
                "samples",
                format!(
                    "must be in {least}..={MAX_STABILITY_SAMPLES}, got {}",
                    self.samples
                ),
            ));
        }
        if self.drive_face.is_some() {
            return Err(bad(
                "drive_face",
                format!(
                    "is drawn by a `{}` study from `faces`: leave it out",
                    self.kind.as_str()
                ),
            ));
        }
        self.validate_faces(body)?;
        self.validate_drive()
    }
}
