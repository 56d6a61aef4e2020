//! Why a simulation stops: the typed divergences a control step reports instead of NaN.

use serde::{Deserialize, Serialize};

/// Why a simulation was declared diverged.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum DivergenceReason {
    /// A motor command was NaN or infinite.
    NonFiniteInput {
        /// The command.
        u: [f64; 2],
    },
    /// A pose, velocity or tendon force became NaN or infinite.
    NonFiniteState,
    /// A bar moved faster than `simulation.max_linear_speed`.
    LinearSpeed {
        /// The speed, m/s.
        speed: f64,
    },
    /// A bar spun faster than `simulation.max_angular_speed`.
    AngularSpeed {
        /// The angular speed, rad/s.
        speed: f64,
    },
    /// A node sank deeper into the floor than a bar radius.
    ThroughFloor {
        /// The node's height, m.
        height: f64,
    },
    /// A structure's motor command was NaN or infinite (the six-bar reports
    /// `NonFiniteInput`).
    NonFiniteMotor {
        /// The motor (0-based).
        motor: usize,
        /// Its command.
        value: f64,
    },
}

impl std::fmt::Display for DivergenceReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DivergenceReason::NonFiniteInput { u } => write!(f, "non-finite motor command {u:?}"),
            DivergenceReason::NonFiniteState => write!(f, "non-finite state"),
            DivergenceReason::LinearSpeed { speed } => write!(f, "bar speed {speed:.1} m/s"),
            DivergenceReason::AngularSpeed { speed } => {
                write!(f, "bar angular speed {speed:.1} rad/s")
            }
            DivergenceReason::ThroughFloor { height } => {
                write!(f, "node {height:.3} m below the floor")
            }
            DivergenceReason::NonFiniteMotor { motor, value } => {
                write!(f, "non-finite motor command u{} = {value}", motor + 1)
            }
        }
    }
}

/// The simulation left the physically meaningful regime; it must not be stepped further.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, thiserror::Error)]
#[error(
    "simulation diverged at control step {control_step} (physics step {physics_step}): {reason}"
)]
pub struct Divergence {
    /// Control step (counted from the resting state) during which it happened.
    pub control_step: u64,
    /// Physics step (counted from the resting state).
    pub physics_step: u64,
    /// What was seen.
    pub reason: DivergenceReason,
}
