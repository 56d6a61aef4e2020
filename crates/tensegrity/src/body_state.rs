//! The bars' poses and velocities as plain f64 numbers, and the tangent space around them:
//! the deviation of one state from another and a state displaced along a tangent vector (what
//! a finite-time Lyapunov exponent measures and renormalises, `mfprc-attractor`'s
//! `lyapunov`), for the six-bar as a fixed-size [`BodyState`] and for any structure's bars as
//! slices. Rapier stores f32; these are exact copies of its numbers.

use serde::{Deserialize, Serialize};

use crate::topology::BAR_COUNT;

/// Entries of a tangent vector per bar: translation, rotation vector, linear and angular
/// velocity, 3 each.
pub const BAR_TANGENT_DIM: usize = 12;

/// Entries of a tangent vector of the whole body.
pub const TANGENT_DIM: usize = BAR_COUNT * BAR_TANGENT_DIM;

/// A tangent vector of the body: per bar `[dt, dtheta, dv, domega]` (world frame; `dtheta`
/// the rotation vector taking one orientation to the other).
pub type Tangent = [f64; TANGENT_DIM];

/// One bar's rigid-body state, world frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BarState {
    /// Centre, m.
    pub translation: [f64; 3],
    /// Orientation, unit quaternion `[x, y, z, w]`.
    pub rotation: [f64; 4],
    /// Linear velocity, m/s.
    pub linvel: [f64; 3],
    /// Angular velocity, rad/s.
    pub angvel: [f64; 3],
}

/// The mechanical state of the six bars (`Robot::body_state`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BodyState {
    /// The bars, in bar order.
    pub bars: [BarState; BAR_COUNT],
}

type Quat = [f64; 4];

fn mul(a: Quat, b: Quat) -> Quat {
    let [ax, ay, az, aw] = a;
    let [bx, by, bz, bw] = b;
    [
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ]
}

fn conjugate([x, y, z, w]: Quat) -> Quat {
    [-x, -y, -z, w]
}

/// The rotation vector of a unit quaternion (the shorter way round).
fn log(q: Quat) -> [f64; 3] {
    let q = if q[3] < 0.0 { q.map(|c| -c) } else { q };
    let s = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt();
    if s < 1e-300 {
        return [0.0; 3];
    }
    let angle = 2.0 * s.atan2(q[3]);
    [0, 1, 2].map(|i| q[i] / s * angle)
}

/// The unit quaternion of a rotation vector.
fn exp(v: [f64; 3]) -> Quat {
    let angle = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if angle < 1e-300 {
        return [0.0, 0.0, 0.0, 1.0];
    }
    let k = (0.5 * angle).sin() / angle;
    [v[0] * k, v[1] * k, v[2] * k, (0.5 * angle).cos()]
}

impl BodyState {
    /// The tangent vector from `self` to `other` (per bar `other - self`; the rotation
    /// vector of `q_other q_self^-1`).
    pub fn deviation(&self, other: &BodyState) -> Tangent {
        let mut out = [0.0; TANGENT_DIM];
        deviation_into(&self.bars, &other.bars, &mut out);
        out
    }

    /// `self` displaced along `tangent` (the inverse of [`BodyState::deviation`]).
    pub fn displaced(&self, tangent: &Tangent) -> BodyState {
        let mut out = *self;
        displace(&mut out.bars, tangent);
        out
    }
}

/// [`BodyState::deviation`] for any number of bars (a structure's,
/// `StructureRobot::bar_states`): `BAR_TANGENT_DIM` entries per bar, written into `out`.
pub fn deviation_into(from: &[BarState], to: &[BarState], out: &mut [f64]) {
    assert_eq!(from.len(), to.len(), "the same bars");
    assert_eq!(
        out.len(),
        from.len() * BAR_TANGENT_DIM,
        "a tangent of those bars"
    );
    for (b, (s, o)) in from.iter().zip(to).enumerate() {
        let d = &mut out[b * BAR_TANGENT_DIM..(b + 1) * BAR_TANGENT_DIM];
        let rotation = log(mul(o.rotation, conjugate(s.rotation)));
        for i in 0..3 {
            d[i] = o.translation[i] - s.translation[i];
            d[3 + i] = rotation[i];
            d[6 + i] = o.linvel[i] - s.linvel[i];
            d[9 + i] = o.angvel[i] - s.angvel[i];
        }
    }
}

/// [`BodyState::displaced`] for any number of bars, in place.
pub fn displace(bars: &mut [BarState], tangent: &[f64]) {
    assert_eq!(
        tangent.len(),
        bars.len() * BAR_TANGENT_DIM,
        "a tangent of those bars"
    );
    for (b, bar) in bars.iter_mut().enumerate() {
        let d = &tangent[b * BAR_TANGENT_DIM..(b + 1) * BAR_TANGENT_DIM];
        for i in 0..3 {
            bar.translation[i] += d[i];
            bar.linvel[i] += d[6 + i];
            bar.angvel[i] += d[9 + i];
        }
        let q = mul(exp([d[3], d[4], d[5]]), bar.rotation);
        let n = q.iter().map(|c| c * c).sum::<f64>().sqrt();
        bar.rotation = q.map(|c| c / n);
    }
}
