//! The parameter a `sweep` study varies (`crate::study`): its name, unit, and the body
//! overrides that set it.

use mfprc_reservoir::plan::Overrides;
use serde::{Deserialize, Serialize};

/// The parameter a `sweep` study varies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SweepParam {
    /// Gravity, m/s^2.
    Gravity,
    /// Ground friction coefficient.
    Friction,
    /// Passive tendon stiffness, N/m.
    KPas,
    /// Actuated tendon stiffness, N/m.
    KAct,
}

impl SweepParam {
    /// The name in specs and on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            SweepParam::Gravity => "gravity",
            SweepParam::Friction => "friction",
            SweepParam::KPas => "k_pas",
            SweepParam::KAct => "k_act",
        }
    }

    /// Its unit.
    pub fn unit(self) -> &'static str {
        match self {
            SweepParam::Gravity => "m/s^2",
            SweepParam::Friction => "",
            SweepParam::KPas | SweepParam::KAct => "N/m",
        }
    }

    /// `overrides` with this parameter set to `value`.
    pub fn set(self, overrides: Overrides, value: f64) -> Overrides {
        let mut o = overrides;
        match self {
            SweepParam::Gravity => o.gravity = Some(value),
            SweepParam::Friction => o.friction = Some(value),
            SweepParam::KPas => o.k_pas = Some(value),
            SweepParam::KAct => o.k_act = Some(value),
        }
        o
    }
}
