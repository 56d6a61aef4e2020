//! Finite-time Lyapunov exponents (Benettin et al. 1980): of a closed loop on its attractor,
//! and the conditional exponent of an open-loop drive (the reservoir's memory of its initial
//! state fading, which training relies on; Flynn et al., "Seeing double", Chaos 2023).
//!
//! **How.** From one state (where a closed loop ended, on its attractor, or the end of a
//! drive) a reference and `directions` perturbed copies run side by side, each copy under the
//! same rule as the reference: its own readout feedback `u = clip(W r)` in a closed loop, the
//! same `u_{p,q}(t)` in a drive. Every `every` control steps the distance `d` between a copy
//! and the reference is measured, `ln(d / d_start)` summed, and the copy is set back to the
//! reference displaced by its deviation scaled to `size`. The exponent is the sum over the
//! time, per second; its running value at each renormalisation shows its convergence, and the
//! directions' spread its finite-time uncertainty.
//!
//! **The distance** is that of the reservoir states `r` (the six-bar's 24 tendon lengths, m,
//! and their 24 rates, m/s, or a structure's every cable's: what the readout sees). It is blind to the motions that change no tendon: a
//! shift or turn of the whole robot on the floor, and a bar's spin about its own axis (the
//! tendons end on the axis). Those are neutral (exponent 0: a robot at rest, moved, still
//! rests), so they are projected out of each perturbation ([`project_neutral`]); otherwise the
//! rescaling would inflate them without bound while the visible part decays, and a fixed
//! point would read 0 instead of its negative rate.
//!
//! **A copy is the reference's snapshot displaced**, not the copy of the interval before
//! rescaled: rapier keeps contact state (warm-start impulses) beside the poses, and a copy
//! with its own would differ from the reference by more than the perturbation (tested in
//! `mfprc-tensegrity`). The closed loop's one-step readout delay (`previous`, the sample the
//! next output reads) is displaced with the same scale.
//!
//! **Any body.** The twins are `mfprc_tensegrity::Body`s, and the tangent has 12 entries per bar of
//! whichever body the subject has; the six-bar's numbers are the ones its fixed-size
//! `BodyState` gave, in the same order, so its exponents keep their bits.

use serde::{Deserialize, Serialize};

use mfprc_reservoir::Target;
use mfprc_reservoir::plan::offset_command;
use mfprc_tensegrity::body_state::{BAR_TANGENT_DIM, deviation_into, displace};
use mfprc_tensegrity::{BarState, BodyState, Tangent};

use crate::feedback::feedback;
use crate::splitmix::{splitmix64, unit};
use crate::subject::Subject;
use mfprc_tensegrity::{Body, BodyObservation};

/// Most renormalised steps of one measurement.
pub const MAX_LYAPUNOV_STEPS: usize = 1_000_000;

/// Most perturbation directions.
pub const MAX_PERTURBATIONS: usize = 64;

/// Running values kept per direction.
const CHECKPOINTS: usize = 50;

/// How an exponent is measured. Defaults in brackets.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Lyapunov {
    /// Control steps measured (4 000: 40 s, tens of periods of the paper's orbits).
    pub steps: usize,
    /// Control steps between renormalisations (50: 0.5 s, a few periods of the paper's
    /// orbits).
    pub every: usize,
    /// Perturbed copies, each from its own random direction (4).
    pub directions: usize,
    /// Distance a copy is set back to, in `r` units (1e-2: above the floor of the contacts'
    /// non-smooth events, which kick a copy by ~1e-4 to 1e-2 at random steps whatever its
    /// distance; docs/studies.md shows the exponents against this size).
    pub size: f64,
}

impl Default for Lyapunov {
    fn default() -> Self {
        Lyapunov {
            steps: 4000,
            every: 50,
            directions: 4,
            size: 1e-2,
        }
    }
}

impl Lyapunov {
    /// Checks every field; the error is `(field, reason)`.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        if !(1..=MAX_LYAPUNOV_STEPS).contains(&self.steps) {
            return Err((
                "steps",
                format!("must be in 1..={MAX_LYAPUNOV_STEPS}, got {}", self.steps),
            ));
        }
        if !(1..=self.steps).contains(&self.every) {
            return Err((
                "every",
                format!(
                    "must be in 1..={} (the steps measured), got {}",
                    self.steps, self.every
                ),
            ));
        }
        if !(1..=MAX_PERTURBATIONS).contains(&self.directions) {
            return Err((
                "directions",
                format!(
                    "must be in 1..={MAX_PERTURBATIONS}, got {}",
                    self.directions
                ),
            ));
        }
        if !(self.size.is_finite() && self.size >= 1e-7 && self.size <= 1e-1) {
            return Err(("size", format!("must be in [1e-7, 0.1], got {}", self.size)));
        }
        Ok(())
    }
}

/// What was measured: a closed loop or a drive.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LyapunovOf {
    /// The closed loop on its attractor.
    ClosedLoop,
    /// The open-loop drive (the conditional exponent).
    Drive,
}

impl LyapunovOf {
    /// `closed_loop` or `drive`.
    pub fn as_str(self) -> &'static str {
        match self {
            LyapunovOf::ClosedLoop => "closed_loop",
            LyapunovOf::Drive => "drive",
        }
    }
}

/// One direction's exponent.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LyapunovDirection {
    /// The exponent over all the steps, 1/s (None: the copy failed).
    pub exponent: Option<f64>,
    /// `[seconds, exponent so far]` at up to 50 renormalisations, evenly spaced.
    pub running: Vec<[f64; 2]>,
    /// Why the copy stopped (its output beyond the bound, or the simulation diverged).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
}

/// A measurement's result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LyapunovRecord {
    /// What was measured.
    pub of: LyapunovOf,
    /// How.
    pub spec: Lyapunov,
    /// Seconds per control step.
    pub dt: f64,
    /// Each direction.
    pub directions: Vec<LyapunovDirection>,
    /// Why the reference stopped early (then no direction has an exponent).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
}

impl LyapunovRecord {
    /// The directions' exponents that came out.
    pub fn exponents(&self) -> Vec<f64> {
        self.directions.iter().filter_map(|d| d.exponent).collect()
    }

    /// The largest exponent, the directions' mean (None when none came out).
    pub fn mean(&self) -> Option<f64> {
        let e = self.exponents();
        (!e.is_empty()).then(|| e.iter().sum::<f64>() / e.len() as f64)
    }

    /// The directions' `[min, max]`.
    pub fn spread(&self) -> Option<[f64; 2]> {
        let e = self.exponents();
        let min = e.iter().copied().reduce(f64::min)?;
        let max = e.iter().copied().reduce(f64::max)?;
        Some([min, max])
    }
}

/// How a twin steps: the subject's readout feedback, or a given drive.
pub(crate) enum Rule<'a> {
    /// `u = offset(clip(W r_prev))`, stopping beyond `max_output`.
    ClosedLoop {
        subject: &'a Subject,
        clip: Option<[f64; 2]>,
        offset: Option<[f64; 2]>,
    },
    /// `u = offset(drive(t))`, `t` counted on from `first_step`.
    Drive {
        drive: Target,
        first_step: usize,
        offset: Option<[f64; 2]>,
    },
}

/// A body and its readout delay.
struct Twin {
    robot: Body,
    previous: Vec<f64>,
}

impl Rule<'_> {
    /// One control step of `twin` at step `t` of the measurement; `observation` is left as
    /// the state before the step was read.
    fn step(
        &self,
        twin: &mut Twin,
        t: usize,
        observation: &mut BodyObservation,
    ) -> Result<(), String> {
        let u = match self {
            Rule::ClosedLoop {
                subject,
                clip,
                offset,
            } => feedback(subject, &twin.previous, *clip, *offset)?.u,
            Rule::Drive {
                drive,
                first_step,
                offset,
            } => offset_command(drive.at_step((first_step + t) as i64), *offset),
        };
        twin.robot.observe(observation);
        twin.robot.step(&u).map_err(|d| d.to_string())?;
        twin.previous.copy_from_slice(&observation.measurement);
        Ok(())
    }
}

/// The reservoir state of `twin` now.
fn state(twin: &mut Twin, observation: &mut BodyObservation) -> Vec<f64> {
    twin.robot.observe(observation);
    observation.measurement.clone()
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// Removes from `tangent` what no tendon sees (module docs): each bar's spin about its axis
/// (angle and rate), then the whole body's horizontal shift and its turn about the vertical
/// through the bars' mean centre, with the velocities turned alike.
pub fn project_neutral(state: &BodyState, tangent: &mut Tangent) {
    project_neutral_bars(&state.bars, tangent);
}

/// [`project_neutral`] for any body's bars: `tangent` has `BAR_TANGENT_DIM` entries per bar.
pub fn project_neutral_bars(bars: &[BarState], tangent: &mut [f64]) {
    let dim = bars.len() * BAR_TANGENT_DIM;
    assert_eq!(tangent.len(), dim, "a tangent of those bars");
    let axes: Vec<[f64; 3]> = bars.iter().map(|b| axis(b.rotation)).collect();
    let derolled = |t: &mut [f64]| {
        for (b, a) in axes.iter().enumerate() {
            for offset in [3, 9] {
                let i = b * BAR_TANGENT_DIM + offset;
                let along: f64 = (0..3).map(|k| t[i + k] * a[k]).sum();
                for k in 0..3 {
                    t[i + k] -= along * a[k];
                }
            }
        }
    };
    derolled(tangent);
    let n = bars.len() as f64;
    let centre = [0, 1].map(|k| bars.iter().map(|b| b.translation[k]).sum::<f64>() / n);
    let mut shift_x = vec![0.0; dim];
    let mut shift_y = vec![0.0; dim];
    let mut turn = vec![0.0; dim];
    for (b, bar) in bars.iter().enumerate() {
        let i = b * BAR_TANGENT_DIM;
        shift_x[i] = 1.0;
        shift_y[i + 1] = 1.0;
        // z x (t - c), z, z x v, z x w.
        turn[i] = -(bar.translation[1] - centre[1]);
        turn[i + 1] = bar.translation[0] - centre[0];
        turn[i + 5] = 1.0;
        turn[i + 6] = -bar.linvel[1];
        turn[i + 7] = bar.linvel[0];
        turn[i + 9] = -bar.angvel[1];
        turn[i + 10] = bar.angvel[0];
    }
    derolled(&mut turn);
    // The shifts are orthogonal to each other and to the turn (its shifts sum to zero).
    for g in [&shift_x, &shift_y, &turn] {
        let gg: f64 = g.iter().map(|x| x * x).sum();
        if gg > 0.0 {
            let k = g
                .iter()
                .zip(tangent.iter())
                .map(|(a, b)| a * b)
                .sum::<f64>()
                / gg;
            for (t, a) in tangent.iter_mut().zip(g) {
                *t -= k * a;
            }
        }
    }
}

/// A bar's axis (its local z) in the world frame, from `[x, y, z, w]`.
fn axis(q: [f64; 4]) -> [f64; 3] {
    let [x, y, z, w] = q;
    let n = (x * x + y * y + z * z + w * w).max(1e-300);
    let s = 2.0 / n;
    [
        s * (x * z + w * y),
        s * (y * z - w * x),
        1.0 - s * (x * x + y * y),
    ]
}

/// Direction `k`'s random tangent of `dim` entries: Gaussian entries from SplitMix64 keyed by
/// `k` (the first `dim` of one sequence, whatever the body).
fn random_tangent(k: usize, dim: usize) -> Vec<f64> {
    let mut out = vec![0.0; dim];
    let key = splitmix64(0x4C59_4150 ^ splitmix64(k as u64));
    for (i, pair) in out.chunks_mut(2).enumerate() {
        let u1 = unit(splitmix64(key.wrapping_add(2 * i as u64))).max(1e-300);
        let u2 = unit(splitmix64(key.wrapping_add(2 * i as u64 + 1)));
        let r = (-2.0 * u1.ln()).sqrt();
        let a = std::f64::consts::TAU * u2;
        pair[0] = r * a.cos();
        if pair.len() > 1 {
            pair[1] = r * a.sin();
        }
    }
    out
}

/// A copy of the reference's state displaced by `tangent` times `scale`, its readout delay
/// by `delay` times `scale`; returns it and its measured `r`-distance from the reference.
fn displaced_copy(
    reference: &mut Twin,
    tangent: &[f64],
    delay: &[f64],
    scale: f64,
    observation: &mut BodyObservation,
) -> Result<(Twin, f64), String> {
    let here = state(reference, observation);
    let mut robot = reference.robot.copied().map_err(|e| e.to_string())?;
    let t: Vec<f64> = tangent.iter().map(|x| x * scale).collect();
    let mut bars = reference.robot.bar_states();
    displace(&mut bars, &t);
    robot.set_bar_states(&bars);
    let mut previous = reference.previous.clone();
    for (p, d) in previous.iter_mut().zip(delay) {
        *p += d * scale;
    }
    let mut twin = Twin { robot, previous };
    let d = distance(&state(&mut twin, observation), &here);
    if !(d.is_finite() && d > 0.0) {
        return Err(format!("the perturbation moves no tendon (distance {d})"));
    }
    Ok((twin, d))
}

/// Direction `k`'s first copy: the random tangent without its neutral part, scaled so that
/// its `r`-distance is `size` (found by one probe: the map from body to `r` is only locally
/// linear, and its scale differs between positions and velocities).
fn first_copy(
    reference: &mut Twin,
    k: usize,
    size: f64,
    observation: &mut BodyObservation,
) -> Result<(Twin, f64), String> {
    let bars = reference.robot.bar_states();
    let mut t = random_tangent(k, bars.len() * BAR_TANGENT_DIM);
    project_neutral_bars(&bars, &mut t);
    let norm = t.iter().map(|x| x * x).sum::<f64>().sqrt();
    let t: Vec<f64> = t.iter().map(|x| x / norm * size).collect();
    let zero = vec![0.0; reference.previous.len()];
    let (_, probe) = displaced_copy(reference, &t, &zero, 1.0, observation)?;
    displaced_copy(reference, &t, &zero, size / probe, observation)
}

/// The exponent of `rule` from `robot` and `previous` (module docs).
pub(crate) fn measure(
    robot: &Body,
    previous: &[f64],
    rule: &Rule,
    spec: &Lyapunov,
    of: LyapunovOf,
) -> LyapunovRecord {
    let sim = &robot.spec().simulation;
    let dt = sim.timestep * f64::from(sim.steps_per_control);
    let mut observation = robot.new_observation();
    let mut record = LyapunovRecord {
        of,
        spec: *spec,
        dt,
        directions: Vec::new(),
        failure: None,
    };
    let mut reference = match robot.copied() {
        Ok(robot) => Twin {
            robot,
            previous: previous.to_vec(),
        },
        Err(e) => {
            record.failure = Some(e.to_string());
            return record;
        }
    };
    struct Copy {
        twin: Option<Twin>,
        start_distance: f64,
        sum: f64,
        running: Vec<[f64; 2]>,
        failure: Option<String>,
    }
    let mut copies: Vec<Copy> = (0..spec.directions)
        .map(
            |k| match first_copy(&mut reference, k, spec.size, &mut observation) {
                Ok((twin, d)) => Copy {
                    twin: Some(twin),
                    start_distance: d,
                    sum: 0.0,
                    running: Vec::new(),
                    failure: None,
                },
                Err(e) => Copy {
                    twin: None,
                    start_distance: 0.0,
                    sum: 0.0,
                    running: Vec::new(),
                    failure: Some(e),
                },
            },
        )
        .collect();
    let intervals = spec.steps / spec.every;
    let keep_every = intervals.div_ceil(CHECKPOINTS).max(1);
    let mut t = 0;
    for interval in 1..=intervals {
        for _ in 0..spec.every {
            if let Err(e) = rule.step(&mut reference, t, &mut observation) {
                record.failure = Some(format!("the reference at step {t}: {e}"));
                break;
            }
            for c in copies.iter_mut() {
                if let Some(twin) = &mut c.twin
                    && let Err(e) = rule.step(twin, t, &mut observation)
                {
                    c.failure = Some(format!("at step {t}: {e}"));
                    c.twin = None;
                }
            }
            t += 1;
        }
        if record.failure.is_some() {
            break;
        }
        let here = state(&mut reference, &mut observation);
        let body = reference.robot.bar_states();
        let seconds = t as f64 * dt;
        for c in copies.iter_mut() {
            let Some(mut twin) = c.twin.take() else {
                continue;
            };
            let there = state(&mut twin, &mut observation);
            let d = distance(&there, &here);
            if !(d.is_finite() && d > 0.0) {
                c.failure = Some(format!("distance {d} at step {t}"));
                continue;
            }
            c.sum += (d / c.start_distance).ln();
            if interval % keep_every == 0 || interval == intervals {
                c.running.push([seconds, c.sum / seconds]);
            }
            if interval == intervals {
                c.twin = Some(twin);
                continue;
            }
            let mut tangent = vec![0.0; body.len() * BAR_TANGENT_DIM];
            deviation_into(&body, &twin.robot.bar_states(), &mut tangent);
            project_neutral_bars(&body, &mut tangent);
            let mut delay = twin.previous.clone();
            for (x, r) in delay.iter_mut().zip(&reference.previous) {
                *x -= r;
            }
            // Back to `size`: the neutral part removed changes no tendon, so `d` is the
            // projected tangent's distance to first order.
            match displaced_copy(
                &mut reference,
                &tangent,
                &delay,
                spec.size / d,
                &mut observation,
            ) {
                Ok((next, d0)) => {
                    c.twin = Some(next);
                    c.start_distance = d0;
                }
                Err(e) => c.failure = Some(format!("at step {t}: {e}")),
            }
        }
    }
    let seconds = t as f64 * dt;
    record.directions = copies
        .into_iter()
        .map(|c| LyapunovDirection {
            exponent: (c.failure.is_none() && record.failure.is_none() && seconds > 0.0)
                .then(|| c.sum / seconds),
            running: c.running,
            failure: c.failure,
        })
        .collect();
    record
}
