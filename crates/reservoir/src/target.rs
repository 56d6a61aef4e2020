//! The target motor signals `d_A(t)`, `d_B(t)`: two-channel Lissajous curves evaluated at
//! reservoir steps (paper Eqs. targetA/targetB; reference `target`).

use serde::{Deserialize, Serialize};

use crate::phenotype::Phenotype;

/// Reservoir step `tau` in seconds (10 ms = 10 physics steps of 1 ms; paper Sec. III B).
pub const RESERVOIR_STEP_SECONDS: f64 = 0.01;

/// One channel: `x(t) = amplitude * sin(angular_frequency * t + phase) + offset`, `t` in
/// seconds.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sinusoid {
    /// `a_i`.
    pub amplitude: f64,
    /// `omega_i` in rad/s.
    pub angular_frequency: f64,
    /// `phi_i` in rad.
    pub phase: f64,
    /// `b_i`.
    pub offset: f64,
}

impl Sinusoid {
    /// Value at `seconds`: `a sin(omega t + phi) + b`.
    #[inline]
    pub fn at_seconds(&self, seconds: f64) -> f64 {
        self.amplitude * (self.angular_frequency * seconds + self.phase).sin() + self.offset
    }

    /// Value at reservoir step `step`: `a sin(omega (step * tau) + phi) + b`, with the time
    /// formed as `step as f64 * tau` first, exactly as the reference's
    /// `t = t_steps * TAU; a * sin(omega * t + phi) + b` (same rounding). Negative steps are
    /// allowed (time-shifted comparisons look before the window).
    #[inline]
    pub fn at_step(&self, step: i64) -> f64 {
        self.at_seconds(step as f64 * RESERVOIR_STEP_SECONDS)
    }

    /// Phase advance per reservoir step, `omega * tau` (rad).
    #[inline]
    pub fn radians_per_step(&self) -> f64 {
        self.angular_frequency * RESERVOIR_STEP_SECONDS
    }
}

/// Which of the two targets of a phenotype.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum TargetId {
    /// `d_A`: phenotype channels 1 and 2.
    A,
    /// `d_B`: phenotype channels 3 and 4.
    B,
}

impl std::fmt::Display for TargetId {
    /// `A` or `B`, as the paper writes them.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            TargetId::A => "A",
            TargetId::B => "B",
        })
    }
}

impl TargetId {
    /// Both, in order.
    pub const BOTH: [TargetId; 2] = [TargetId::A, TargetId::B];

    /// Its position in [`TargetId::BOTH`] (and in every `[_; 2]` of A and B): 0 for A, 1
    /// for B.
    pub fn index(self) -> usize {
        match self {
            TargetId::A => 0,
            TargetId::B => 1,
        }
    }

    /// The other target.
    pub fn other(self) -> TargetId {
        match self {
            TargetId::A => TargetId::B,
            TargetId::B => TargetId::A,
        }
    }
}

/// A target signal `d(t) = [d_1(t), d_2(t)]`: a two-channel Lissajous curve.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Target {
    /// The two channels (`u_1` and `u_2` of the robot).
    pub channels: [Sinusoid; 2],
}

impl Target {
    /// `d_A` (channels 1, 2) or `d_B` (channels 3, 4) of `phenotype`.
    pub fn from_phenotype(phenotype: &Phenotype, id: TargetId) -> Self {
        let first = 2 * id.index();
        let channel = |i: usize| Sinusoid {
            amplitude: phenotype.a[i],
            angular_frequency: phenotype.omega[i],
            phase: phenotype.phi[i],
            offset: phenotype.b[i],
        };
        Target {
            channels: [channel(first), channel(first + 1)],
        }
    }

    /// `[d_A, d_B]` of `phenotype`.
    pub fn pair(phenotype: &Phenotype) -> [Target; 2] {
        TargetId::BOTH.map(|id| Target::from_phenotype(phenotype, id))
    }

    /// `d(step)` (see [`Sinusoid::at_step`]).
    #[inline]
    pub fn at_step(&self, step: i64) -> [f64; 2] {
        [
            self.channels[0].at_step(step),
            self.channels[1].at_step(step),
        ]
    }

    /// Fills `out[k] = d(first_step + k)`; allocation-free.
    pub fn fill(&self, first_step: i64, out: &mut [[f64; 2]]) {
        for (step, value) in (first_step..).zip(out.iter_mut()) {
            *value = self.at_step(step);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table2_values() {
        let p = Phenotype::table2();
        let [a, b] = Target::pair(&p);
        // Values from numpy: 0.2563*sin(42.73*0.01*3+0.4945)+0.4467, etc.
        let d = a.at_step(3);
        let expect0 = 0.2563 * (42.73 * (3.0 * 0.01) + 0.4945f64).sin() + 0.4467;
        assert_eq!(d[0], expect0);
        assert!((d[0] - 0.697_601_788_406_913_9).abs() < 1e-15, "{}", d[0]);
        assert_eq!(a.at_step(0)[1], 0.2264 * 4.214f64.sin() + 0.6040);
        assert_eq!(b.channels[1].amplitude, 0.01001);
        assert_eq!(b.channels[0].angular_frequency, 48.82);
        let mut buf = [[0.0; 2]; 5];
        b.fill(-2, &mut buf);
        assert_eq!(buf[0], b.at_step(-2));
        assert_eq!(buf[4], b.at_step(2));
        assert_eq!(TargetId::A.other(), TargetId::B);
    }
}
