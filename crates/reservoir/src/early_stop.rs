//! Early attractor identification: a closed loop stops as soon as its attractor is known, and
//! the final windows the Appendix C classification, the figures and `study.csv` read are
//! computed from the identified attractor instead of from 80 000 simulated steps.
//!
//! - **Fixed point**: over the last [`EarlyStop::fixed_window`] steps no node has moved more
//!   than [`EarlyStop::fixed_position_tolerance`] and neither output more than
//!   [`EarlyStop::fixed_output_tolerance`]. Why this is safe: the closed loop is autonomous (the
//!   command is a function of the state), so a state that has stopped under a constant command
//!   stays stopped; the body is dissipative (tendon dampers, floor friction), so a nearby
//!   state settles rather than escapes. The output tolerance is a fifth of the classifier's
//!   fixed-point test (`range(y) < 0.01` over the same 2000 steps), so a stopped loop is a
//!   fixed point to both, and the final windows are the last state held.
//! - **Periodic**: the state recurs in the body's own frame. The robot's dynamics do not change
//!   under a translation on the floor or a rotation about the vertical, so two states are
//!   compared as node positions relative to the centre of mass, the older one turned by the
//!   best yaw alignment (2D Procrustes), together with the outputs. (The bars' axial spins are
//!   left out: a capsule turning about its own axis changes neither its shape nor where it
//!   touches, and contact friction alone restrains it, so it need not repeat.)
//!   A state must leave the tolerance and come back: one that never left it is creeping.
//!   The period is real-valued (an autonomous loop's period is no whole number of steps): it is
//!   the integer lag whose recurrence is best, refined by least squares over a linear
//!   interpolation between neighbouring steps. The orbit must have closed within the
//!   tolerances at every step of the last [`EarlyStop::periods`] periods. The final windows
//!   are then the last recorded period repeated (interpolated at each step's phase), the
//!   centre of mass moved by the period's rigid motion (drift and yaw) once per period. This
//!   is a recurrence test in the sense of Attractors.jl's `AttractorsViaRecurrences`, with the
//!   symmetry of the floor factored out.
//! - **Stationary** (`crate::stationary`, tried where the two rules above find nothing): the
//!   statistics of the final windows (class, face, errors, range, ACF peak, speed) have
//!   stopped changing over the last checks and sit clear of the classifier's thresholds. The
//!   loop's own simulated windows are its result.
//! - Anything else (slow transients, statistics near a class boundary, a face that changes)
//!   runs the full length, as do loops with pushes still to come or a trace asked for.
//!
//! Off by default: without it every closed loop is bit for bit what it was.

use serde::{Deserialize, Serialize};

use mfprc_tensegrity::{NODE_COUNT, Observation};

use crate::stationary::Stationary;

/// Early attractor identification of a closed loop; every field has the documented default.
/// The defaults come from the recurrences measured on the studied subjects
/// (docs/studies.md, "Early attractor identification").
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EarlyStop {
    /// Steps between two identification attempts (1000).
    pub check_every: usize,
    /// No attempt before this closed-loop step (2000).
    pub min_steps: usize,
    /// Periodic: a state recurs when every node position relative to the centre of mass
    /// agrees within this many metres (0.005; the crawling attractors of the studied subjects
    /// repeat within 1-2 mm, contact events keeping them from repeating exactly).
    pub position_tolerance: f64,
    /// Periodic: ... and both outputs within this (0.02; they repeat within 0.002-0.008).
    pub output_tolerance: f64,
    /// Periodic: the shortest period searched, steps (50, the classifier's ACF lag floor).
    pub min_period: usize,
    /// Periodic: the longest period searched, steps (2500).
    pub max_period: usize,
    /// Periodic: consecutive periods over which the orbit must have closed (4).
    pub periods: usize,
    /// Periodic: ... and at least this many steps (2000): a short period must repeat more
    /// often, so that a transient passing slowly near itself is not taken for an orbit.
    pub min_span: usize,
    /// Periodic: how much the outputs' range may change between the oldest and the newest
    /// verified period, as a fraction (0.02): an oscillation that decays (or grows) this fast
    /// is a transient towards another attractor, however closely its periods agree.
    pub amplitude_change: f64,
    /// Fixed point: the window over which nothing moved, steps (2000, the classifier's
    /// fixed-point window).
    pub fixed_window: usize,
    /// Fixed point: how far any node may have moved over the window, m (0.001).
    pub fixed_position_tolerance: f64,
    /// Fixed point: how far either output may have moved over the window (0.002, a fifth of
    /// the classifier's fixed-point threshold).
    pub fixed_output_tolerance: f64,
    /// The statistical rule for orbits that repeat only in distribution (`crate::stationary`;
    /// on, `checks = 0` turns it off).
    pub stationary: Stationary,
}

impl Default for EarlyStop {
    fn default() -> Self {
        EarlyStop {
            check_every: 1000,
            min_steps: 2000,
            position_tolerance: 0.005,
            output_tolerance: 0.02,
            min_period: 50,
            max_period: 2500,
            periods: 4,
            min_span: 2000,
            amplitude_change: 0.02,
            fixed_window: 2000,
            fixed_position_tolerance: 0.001,
            fixed_output_tolerance: 0.002,
            stationary: Stationary::default(),
        }
    }
}

impl EarlyStop {
    /// Checks every field; `Err((field, reason))` names the field under `early_stop`.
    pub fn validate(&self) -> Result<(), (String, String)> {
        let field = |f: &str| format!("early_stop.{f}");
        for (name, v) in [
            ("position_tolerance", self.position_tolerance),
            ("output_tolerance", self.output_tolerance),
            ("fixed_position_tolerance", self.fixed_position_tolerance),
            ("fixed_output_tolerance", self.fixed_output_tolerance),
            ("amplitude_change", self.amplitude_change),
        ] {
            if !(v.is_finite() && v > 0.0 && v <= 1.0) {
                return Err((field(name), format!("must be in (0, 1], got {v}")));
            }
        }
        for (name, v, lo, hi) in [
            ("check_every", self.check_every, 1, 1_000_000),
            ("fixed_window", self.fixed_window, 2, 100_000),
            ("min_period", self.min_period, 2, 100_000),
            ("max_period", self.max_period, 2, 100_000),
            ("periods", self.periods, 1, 100),
            ("min_span", self.min_span, 0, 100_000),
            ("min_steps", self.min_steps, 0, 10_000_000),
        ] {
            if !(lo..=hi).contains(&v) {
                return Err((field(name), format!("must be in {lo}..={hi}, got {v}")));
            }
        }
        self.stationary.validate()?;
        if self.min_period > self.max_period {
            return Err((
                field("min_period"),
                format!(
                    "must not exceed max_period ({}), got {}",
                    self.max_period, self.min_period
                ),
            ));
        }
        Ok(())
    }

    /// Steps of history the detector keeps.
    fn history(&self) -> usize {
        ((self.periods + 1) * (self.max_period + 2))
            .max(self.min_span + self.max_period + 3)
            .max(self.fixed_window + 1)
    }

    /// Steps over which an orbit of integer period `lag` must have closed.
    fn span(&self, lag: usize) -> usize {
        (self.periods * lag).max(self.min_span.div_ceil(lag) * lag)
    }
}

/// What early identification found (a result's `early_stop`; absent when it ran the full length).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EarlyStopRecord {
    /// Closed-loop steps simulated (the rest was computed from the attractor).
    pub simulated_steps: usize,
    /// What the state converged to.
    pub kind: IdentifiedKind,
    /// Period in steps (1 for a fixed point, 0 for a stationary stop).
    pub period: f64,
    /// Yaw turned per period, rad.
    pub yaw_per_period: f64,
    /// Centre-of-mass displacement per period on the floor, m.
    pub drift_per_period: f64,
    /// Largest normalised mismatch over the verified periods, or of a stationary stop the
    /// largest change or margin use in tolerances (at most 1).
    pub mismatch: f64,
}

/// The attractor early identification recognises.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IdentifiedKind {
    /// The state stopped.
    FixedPoint,
    /// The state recurs in the body frame.
    Periodic,
    /// The final windows' statistics stopped changing (`crate::stationary`); the result is
    /// the simulated loop's own.
    Stationary,
}

impl IdentifiedKind {
    /// Its name as the JSON and the CSVs write it: `fixed_point`, `periodic`, `stationary`.
    pub fn name(self) -> &'static str {
        match self {
            IdentifiedKind::FixedPoint => "fixed_point",
            IdentifiedKind::Periodic => "periodic",
            IdentifiedKind::Stationary => "stationary",
        }
    }
}

/// The most nodes a detector of a structure records (`mfprc_tensegrity::structure`'s 32
/// bars); a structure with fewer leaves the rest at zero, which changes no mismatch, yaw or
/// interpolation.
pub const MAX_NODES: usize = 2 * mfprc_tensegrity::structure::MAX_BARS;

/// One recorded closed-loop step of a body of `N` nodes: their positions relative to the
/// centre of mass.
#[derive(Clone, Copy, Debug)]
struct Sample<const N: usize> {
    rel: [[f64; 3]; N],
    com: [f64; 3],
    y: [f64; 2],
    touch: [bool; N],
}

/// An identified attractor, able to continue the loop's outputs, centre of mass and touch
/// flags to any later step.
#[derive(Clone, Debug)]
pub struct Identified<const N: usize = NODE_COUNT> {
    /// The record a result carries.
    pub record: EarlyStopRecord,
    /// The last recorded period (oldest first), plus one step before it for interpolation.
    orbit: Vec<Sample<N>>,
    /// Closed-loop step of `orbit`'s last sample.
    last_step: usize,
    /// `(cos, sin)` of the yaw per period.
    turn: (f64, f64),
    /// Translation of the period's rigid motion (xy), m.
    shift: [f64; 2],
}

/// One continued step: output, centre of mass, touch flags.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Continued<const N: usize = NODE_COUNT> {
    /// Readout output.
    pub y: [f64; 2],
    /// Centre of mass, m.
    pub com: [f64; 3],
    /// Touch flags.
    pub touch: [bool; N],
}

impl<const N: usize> Identified<N> {
    /// The loop at closed-loop step `s` (any step after the last simulated one).
    pub fn at(&self, s: usize) -> Continued<N> {
        let p = self.record.period;
        let last = self.last_step as f64;
        let ahead = s as f64 - last;
        let n = if ahead <= 0.0 {
            0.0
        } else {
            (ahead / p).ceil()
        };
        // Phase in the recorded period: `last - p < s' <= last`.
        let s_back = s as f64 - n * p;
        let back = (last - s_back).max(0.0);
        let len = self.orbit.len();
        let i_hi = (len - 1) as f64 - back;
        let i0 = i_hi.floor().max(0.0) as usize;
        let i1 = (i0 + 1).min(len - 1);
        let f = (i_hi - i0 as f64).clamp(0.0, 1.0);
        let (a, b) = (&self.orbit[i0], &self.orbit[i1]);
        let lerp = |x: f64, z: f64| x + f * (z - x);
        let y = [lerp(a.y[0], b.y[0]), lerp(a.y[1], b.y[1])];
        let c = [
            lerp(a.com[0], b.com[0]),
            lerp(a.com[1], b.com[1]),
            lerp(a.com[2], b.com[2]),
        ];
        let touch = if f < 0.5 { a.touch } else { b.touch };
        // n periods of the rigid motion x -> R x + t: R^n c + (1 + R + ... + R^(n-1)) t.
        let angle = self.record.yaw_per_period * n;
        let (cn, sn) = (angle.cos(), angle.sin());
        let rotated = [cn * c[0] - sn * c[1], sn * c[0] + cn * c[1]];
        let (ct, st) = self.turn;
        let sum = if self.record.yaw_per_period.abs() < 1e-12 {
            [n * self.shift[0], n * self.shift[1]]
        } else {
            // (1 - R^n) (1 - R)^-1 t, as complex numbers.
            let (nr, ni) = (1.0 - cn, -sn);
            let (dr, di) = (1.0 - ct, -st);
            let d2 = dr * dr + di * di;
            let (qr, qi) = ((nr * dr + ni * di) / d2, (ni * dr - nr * di) / d2);
            [
                qr * self.shift[0] - qi * self.shift[1],
                qi * self.shift[0] + qr * self.shift[1],
            ]
        };
        Continued {
            y,
            com: [rotated[0] + sum[0], rotated[1] + sum[1], c[2]],
            touch,
        }
    }
}

/// Watches a closed loop and identifies its attractor (module docs).
#[derive(Debug)]
pub struct Detector<const N: usize = NODE_COUNT> {
    params: EarlyStop,
    history: Vec<Sample<N>>,
    /// Index in `history` of the next sample to write.
    head: usize,
    /// Samples recorded.
    count: usize,
}

impl Detector<NODE_COUNT> {
    /// Records closed-loop step `count` of the six-bar (steps are recorded in order from 0).
    pub fn record(&mut self, observation: &Observation, y: [f64; 2]) {
        self.record_nodes(&observation.nodes, observation.com, &observation.touch, y);
    }
}

impl<const N: usize> Detector<N> {
    /// A detector with `params` (validated by the spec).
    pub fn new(params: EarlyStop) -> Detector<N> {
        Detector {
            params,
            history: Vec::with_capacity(params.history()),
            head: 0,
            count: 0,
        }
    }

    /// Records closed-loop step `count` of a body whose node positions, centre of mass and
    /// touch flags are these (at most `N` nodes; the rest stay zero).
    pub fn record_nodes(&mut self, nodes: &[[f64; 3]], com: [f64; 3], touch: &[bool], y: [f64; 2]) {
        let mut rel = [[0.0; 3]; N];
        for (r, node) in rel.iter_mut().zip(nodes) {
            for k in 0..3 {
                r[k] = node[k] - com[k];
            }
        }
        let mut flags = [false; N];
        for (f, &t) in flags.iter_mut().zip(touch) {
            *f = t;
        }
        let sample = Sample {
            rel,
            com,
            y,
            touch: flags,
        };
        let cap = self.params.history();
        if self.history.len() < cap {
            self.history.push(sample);
        } else {
            self.history[self.head] = sample;
        }
        self.head = (self.head + 1) % cap;
        self.count += 1;
    }

    /// Feeds the last `len` recorded steps, oldest first, to `f` (centre of mass, touch
    /// flags); false (and nothing fed) when fewer were kept.
    pub fn replay_last(&self, len: usize, mut f: impl FnMut([f64; 3], &[bool])) -> bool {
        if len > self.history.len() {
            return false;
        }
        for back in (0..len).rev() {
            let s = self.back(back);
            f(s.com, &s.touch);
        }
        true
    }

    /// The sample `back` steps before the last one (0: the last).
    fn back(&self, back: usize) -> &Sample<N> {
        let cap = self.params.history();
        let len = self.history.len();
        debug_assert!(back < len);
        let idx = if len < cap {
            len - 1 - back
        } else {
            (self.head + cap - 1 - back) % cap
        };
        &self.history[idx]
    }

    /// Whether an attempt is due after `done` steps of a loop of `total` whose final windows
    /// span `windows` steps: on the check grid, past `min_steps`, and early enough that the
    /// windows lie wholly ahead.
    pub fn due(&self, done: usize, total: usize, windows: usize) -> bool {
        let p = &self.params;
        done >= p.min_steps.max(1)
            && done.is_multiple_of(p.check_every)
            && done + windows <= total
            && self.count == done
    }

    /// Tries to identify the attractor from what was recorded.
    pub fn identify(&self) -> Option<Identified<N>> {
        self.fixed_point().or_else(|| self.periodic())
    }

    /// Normalised mismatch of sample `a` against `b` turned by `(c, s)` (1 = at a tolerance).
    fn mismatch(&self, a: &Sample<N>, b: &Sample<N>, turn: (f64, f64), limit: f64) -> f64 {
        mismatch(&self.params, a, b, turn, limit)
    }

    /// The yaw turning `b`'s body-frame positions onto `a`'s, as `(cos, sin)` (2D Procrustes).
    fn yaw(a: &Sample<N>, b: &Sample<N>) -> (f64, f64) {
        let (mut dot, mut cross) = (0.0, 0.0);
        for n in 0..N {
            let (ax, ay) = (a.rel[n][0], a.rel[n][1]);
            let (bx, by) = (b.rel[n][0], b.rel[n][1]);
            dot += ax * bx + ay * by;
            cross += bx * ay - by * ax;
        }
        let r = dot.hypot(cross);
        if r == 0.0 {
            (1.0, 0.0)
        } else {
            (dot / r, cross / r)
        }
    }

    fn fixed_point(&self) -> Option<Identified<N>> {
        let p = &self.params;
        let w = p.fixed_window;
        if self.history.len() <= w {
            return None;
        }
        let last = self.back(0);
        let mut worst = 0.0f64;
        for k in 1..=w {
            let old = self.back(k);
            for i in 0..2 {
                worst = worst.max((last.y[i] - old.y[i]).abs() / p.fixed_output_tolerance);
            }
            for (l, o) in last.rel.iter().zip(&old.rel) {
                for i in 0..3 {
                    let (a, b) = (l[i] + last.com[i], o[i] + old.com[i]);
                    worst = worst.max((a - b).abs() / p.fixed_position_tolerance);
                }
            }
            if worst > 1.0 {
                return None;
            }
        }
        Some(Identified {
            record: EarlyStopRecord {
                simulated_steps: self.count,
                kind: IdentifiedKind::FixedPoint,
                period: 1.0,
                yaw_per_period: 0.0,
                drift_per_period: 0.0,
                mismatch: worst,
            },
            orbit: vec![*last],
            last_step: self.count - 1,
            turn: (1.0, 0.0),
            shift: [0.0, 0.0],
        })
    }

    /// The sample at fractional lag `lag` before the one `back` steps before the last,
    /// linearly interpolated (positions, outputs and the centre of mass).
    fn lagged(&self, back: usize, lag: f64) -> Sample<N> {
        let pos = back as f64 + lag;
        let i0 = pos.floor() as usize;
        let f = pos - i0 as f64;
        let a = self.back(i0);
        if f == 0.0 {
            return *a;
        }
        let b = self.back(i0 + 1);
        let mut out = *a;
        for n in 0..N {
            for k in 0..3 {
                out.rel[n][k] = a.rel[n][k] + f * (b.rel[n][k] - a.rel[n][k]);
            }
        }
        for k in 0..3 {
            out.com[k] = a.com[k] + f * (b.com[k] - a.com[k]);
        }
        for k in 0..2 {
            out.y[k] = a.y[k] + f * (b.y[k] - a.y[k]);
        }
        out
    }

    /// The fraction `f` in `[-1, 1]` minimising the mismatch between each sample of the span and
    /// the one `lag + f` steps before it (least squares, positions turned by `turn`).
    fn refine(&self, lag: usize, span: usize, turn: (f64, f64)) -> f64 {
        let p = &self.params;
        let mut best = (f64::INFINITY, 0.0);
        for side in [1.0f64, -1.0] {
            // s - [(1 - f) a + f b] = (s - a) - f (b - a), b the neighbour on `side`.
            let (mut num, mut den) = (0.0, 0.0);
            let mut accumulate = |d: f64, e: f64| {
                num += d * e;
                den += e * e;
            };
            let stride = (span / 200).max(1);
            let mut back = 0;
            while back <= span {
                let s = self.back(back);
                let a = self.back(back + lag);
                let b = if side > 0.0 {
                    self.back(back + lag + 1)
                } else {
                    self.back(back + lag - 1)
                };
                let ra = rotate(a, turn);
                let rb = rotate(b, turn);
                for (n, k) in (0..N).flat_map(|n| (0..3).map(move |k| (n, k))) {
                    accumulate(
                        (s.rel[n][k] - ra[n][k]) / p.position_tolerance,
                        (rb[n][k] - ra[n][k]) / p.position_tolerance,
                    );
                }
                for k in 0..2 {
                    accumulate(
                        (s.y[k] - a.y[k]) / p.output_tolerance,
                        (b.y[k] - a.y[k]) / p.output_tolerance,
                    );
                }
                back += stride;
            }
            let f = if den > 0.0 {
                (num / den).clamp(0.0, 1.0)
            } else {
                0.0
            };
            // Residual of this side at its best f.
            let mut res = 0.0;
            let mut back = 0;
            let lag_f = lag as f64 + side * f;
            while back <= span {
                let s = self.back(back);
                let l = self.lagged(back, lag_f);
                res += self.mismatch(s, &l, turn, f64::INFINITY).powi(2);
                back += stride;
            }
            if res < best.0 {
                best = (res, side * f);
            }
        }
        best.1
    }

    /// For diagnosis: the best integer lag in `min_period..=max_period` (yaw-aligned), the
    /// refined real period, and the worst normalised mismatch over the last period at that
    /// period: of the positions and of the outputs.
    pub fn best_recurrence(&self) -> Option<(usize, f64, [f64; 2])> {
        let p = &self.params;
        let max_lag = p.max_period.min(self.history.len().saturating_sub(3) / 2);
        if max_lag < p.min_period {
            return None;
        }
        let last = self.back(0);
        let (lag, _) = (p.min_period..=max_lag)
            .map(|lag| {
                let old = self.back(lag);
                (
                    lag,
                    self.mismatch(last, old, Self::yaw(last, old), f64::INFINITY),
                )
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))?;
        let turn = Self::yaw(last, self.back(lag));
        let period = lag as f64 + self.refine(lag, lag, turn);
        let turn = Self::yaw(last, &self.lagged(0, period));
        let only = |pos: f64, out: f64| EarlyStop {
            position_tolerance: pos,
            output_tolerance: out,
            ..*p
        };
        let parts = [
            only(p.position_tolerance, 1e300),
            only(1e300, p.output_tolerance),
        ];
        let mut worst = [0.0f64; 2];
        for back in 0..lag {
            let (s, l) = (self.back(back), self.lagged(back, period));
            for (w, d) in worst.iter_mut().zip(&parts) {
                *w = w.max(mismatch(d, s, &l, turn, f64::INFINITY));
            }
        }
        Some((lag, period, worst))
    }

    fn periodic(&self) -> Option<Identified<N>> {
        let p = &self.params;
        let len = self.history.len();
        let last = self.back(0);
        // One-step change: how far an integer lag can be from the true period's state.
        let mut step_change = 0.0f64;
        for k in 0..p.min_period.min(len - 1) {
            step_change =
                step_change.max(self.mismatch(self.back(k), self.back(k + 1), (1.0, 0.0), 1e300));
        }
        let loose = step_change + 1.0;
        let mut max_lag = p.max_period.min(len.saturating_sub(3) / (p.periods + 1));
        while max_lag >= p.min_period && p.span(max_lag) + max_lag + 3 > len {
            max_lag -= 1;
        }
        if max_lag < p.min_period {
            return None;
        }
        let m: Vec<f64> = (p.min_period - 1..=max_lag + 1)
            .map(|lag| {
                let old = self.back(lag);
                self.mismatch(last, old, Self::yaw(last, old), f64::INFINITY)
            })
            .collect();
        let mut tried = 0;
        for i in 1..m.len() - 1 {
            let lag = p.min_period - 1 + i;
            if !(m[i] <= m[i - 1] && m[i] <= m[i + 1] && m[i] <= loose) {
                continue;
            }
            tried += 1;
            if tried > 16 {
                break;
            }
            if let Some(found) = self.verify(lag) {
                return Some(found);
            }
        }
        None
    }

    /// Checks that the orbit closed with period near `lag` over the last `periods` periods.
    fn verify(&self, lag: usize) -> Option<Identified<N>> {
        let p = &self.params;
        let span = p.span(lag);
        let last = self.back(0);
        let turn = Self::yaw(last, self.back(lag));
        let f = self.refine(lag, span, turn);
        let period = lag as f64 + f;
        let before = self.lagged(0, period);
        let turn = Self::yaw(last, &before);
        // A recurrence leaves the tolerance and comes back: a state that never left it within
        // the period is creeping, not orbiting (the fixed-point test decides those).
        let excursion = (1..lag)
            .map(|k| self.mismatch(last, self.back(k), (1.0, 0.0), 2.0))
            .fold(0.0f64, f64::max);
        if excursion < 2.0 {
            return None;
        }
        // Every step of the span against the same phase of the last period (not only of the
        // period before it), so that the orbit cannot drift by a tolerance per period.
        let yaw = turn.1.atan2(turn.0);
        let range = |from: usize| {
            let mut r = [(f64::INFINITY, f64::NEG_INFINITY); 2];
            for b in from..from + lag {
                let y = self.back(b).y;
                for k in 0..2 {
                    r[k] = (r[k].0.min(y[k]), r[k].1.max(y[k]));
                }
            }
            r.map(|(lo, hi)| hi - lo)
        };
        let (newest, oldest) = (range(0), range(span + 1 - lag));
        for k in 0..2 {
            if (newest[k] - oldest[k]).abs() > p.amplitude_change * oldest[k] {
                return None;
            }
        }
        let mut worst = 0.0f64;
        for back in 0..=span {
            let n = (back as f64 / period).floor();
            let phase = back as f64 - n * period;
            let newer = self.lagged(0, phase);
            let older = self.back(back);
            let turn_n = ((n * yaw).cos(), (n * yaw).sin());
            worst = worst.max(self.mismatch(&newer, older, turn_n, 1.0));
            if worst > 1.0 {
                return None;
            }
        }
        // The rigid motion per period: com(t) = R com(t - P) + shift.
        let (c, s) = turn;
        let shift = [
            last.com[0] - (c * before.com[0] - s * before.com[1]),
            last.com[1] - (s * before.com[0] + c * before.com[1]),
        ];
        let keep = (period.ceil() as usize + 1).min(self.history.len());
        let orbit: Vec<Sample<N>> = (0..keep).rev().map(|b| *self.back(b)).collect();
        Some(Identified {
            record: EarlyStopRecord {
                simulated_steps: self.count,
                kind: IdentifiedKind::Periodic,
                period,
                yaw_per_period: s.atan2(c),
                drift_per_period: (last.com[0] - before.com[0]).hypot(last.com[1] - before.com[1]),
                mismatch: worst,
            },
            orbit,
            last_step: self.count - 1,
            turn,
            shift,
        })
    }
}

/// Normalised mismatch of sample `a` against `b` turned by `(c, s)` under `p`'s tolerances
/// (1 = at a tolerance); stops early once above `limit`.
fn mismatch<const N: usize>(
    p: &EarlyStop,
    a: &Sample<N>,
    b: &Sample<N>,
    (c, s): (f64, f64),
    limit: f64,
) -> f64 {
    let mut worst = 0.0f64;
    for k in 0..2 {
        worst = worst.max((a.y[k] - b.y[k]).abs() / p.output_tolerance);
    }
    if worst > limit {
        return worst;
    }
    let inv = 1.0 / p.position_tolerance;
    for n in 0..N {
        let [x, y, z] = b.rel[n];
        let (xr, yr) = (c * x - s * y, s * x + c * y);
        let d = (a.rel[n][0] - xr)
            .abs()
            .max((a.rel[n][1] - yr).abs())
            .max((a.rel[n][2] - z).abs());
        worst = worst.max(d * inv);
    }
    worst
}

/// Body-frame positions of `a` turned by `(c, s)` about the vertical.
fn rotate<const N: usize>(a: &Sample<N>, (c, s): (f64, f64)) -> [[f64; 3]; N] {
    let mut out = a.rel;
    for n in 0..N {
        let (x, y) = (a.rel[n][0], a.rel[n][1]);
        out[n][0] = c * x - s * y;
        out[n][1] = s * x + c * y;
    }
    out
}

#[cfg(test)]
mod tests;
