//! `RobotSpec`: every physical and numerical parameter of the robot, with the paper's defaults.
//!
//! Defaults are Table 1 of the paper (Appendix A) plus the modelling choices the paper leaves
//! open, each documented at its field. A spec is read from TOML with unknown keys rejected, so a
//! typo never silently falls back to a default; [`RobotSpec::validate`] names the offending field.

use crate::topology::{Face, NODE_COUNT, bar_of_node};
use serde::{Deserialize, Serialize};

/// The default robot, as shipped in `robots/default.toml`.
pub const DEFAULT_ROBOT_TOML: &str = include_str!("../../../robots/default.toml");

/// Everything needed to build and step the robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct RobotSpec {
    /// The six rigid bars.
    pub bars: BarSpec,
    /// The 24 passive tendons.
    pub passive: TendonSpec,
    /// The two actuated tendons.
    pub actuators: ActuatorSpec,
    /// Floor contact.
    pub ground: GroundSpec,
    /// Time stepping and solver.
    pub simulation: SimulationSpec,
    /// Touch sensing.
    pub sensing: SensingSpec,
    /// How the resting state is made.
    pub resting: RestingSpec,
}

/// Capsule bars. Nodes (tendon attachments) sit on the axis at the very tips of the end caps,
/// so the node-to-node strut length equals `length` (the MuJoCo reference's choice; it
/// reproduces the paper's L = 0.84 m).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BarSpec {
    /// Total capsule length including both hemispherical caps, m (default 0.90).
    pub length: f64,
    /// Capsule radius, m (default 0.025).
    pub radius: f64,
    /// Density, kg/m^3 (default 1000, MuJoCo's default, as the paper says).
    pub density: f64,
}

impl Default for BarSpec {
    fn default() -> Self {
        BarSpec {
            length: 0.90,
            radius: 0.025,
            density: 1000.0,
        }
    }
}

/// A linear spring-damper tendon, F = -k (x - x_r) - c xdot, pushing as well as pulling.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TendonSpec {
    /// Stiffness k, N/m (default 375).
    pub stiffness: f64,
    /// Damping c, kg/s (default 7.5).
    pub damping: f64,
    /// Rest length x_r, m (default 0.25).
    pub rest_length: f64,
}

impl Default for TendonSpec {
    fn default() -> Self {
        TendonSpec {
            stiffness: 375.0,
            damping: 7.5,
            rest_length: 0.25,
        }
    }
}

/// The two actuated tendons; actuator `i` has rest length `L * u_i(t)` where `L` is its length
/// at the passive equilibrium (computed, never typed in).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ActuatorSpec {
    /// Stiffness, N/m (default 375).
    pub stiffness: f64,
    /// Damping, kg/s (default 7.5).
    pub damping: f64,
    /// Node pairs of actuators u1 and u2. Default `[[0, 5], [3, 8]]`: the only placement class
    /// out of 15 (x 2 orders) that crawled fast in the MuJoCo reference's screen; it has a
    /// trivial stabiliser in the structure's symmetry group, so it breaks the symmetry about
    /// the centre of mass as the paper requires.
    pub nodes: [[usize; 2]; 2],
}

impl Default for ActuatorSpec {
    fn default() -> Self {
        ActuatorSpec {
            stiffness: 375.0,
            damping: 7.5,
            nodes: [[0, 5], [3, 8]],
        }
    }
}

/// Floor contact parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GroundSpec {
    /// Tangential (Coulomb) friction coefficient (default 1.0).
    pub friction: f64,
    /// Torsional friction, m (default 0.005, the paper's value). Rapier has no torsional
    /// friction of this kind: used only when `emulate_rolling_friction` is on.
    pub torsional_friction: f64,
    /// Rolling friction, m (default 0.0001, the paper's value). Rapier has no rolling
    /// friction: used only when `emulate_rolling_friction` is on.
    pub rolling_friction: f64,
    /// Apply MuJoCo-style rolling and torsional friction as user torques at each floor contact
    /// (default true: without it a passive robot never comes to rest in rapier, its bars keep
    /// rolling about their axes and it creeps 5 cm/s; see docs/physics.md).
    pub emulate_rolling_friction: bool,
    /// Restitution (default 0, as MuJoCo's soft contacts are inelastic).
    pub restitution: f64,
}

impl Default for GroundSpec {
    fn default() -> Self {
        GroundSpec {
            friction: 1.0,
            torsional_friction: 0.005,
            rolling_friction: 0.0001,
            emulate_rolling_friction: true,
            restitution: 0.0,
        }
    }
}

/// Time stepping, solver and divergence limits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimulationSpec {
    /// Physics timestep, s (default 0.001).
    pub timestep: f64,
    /// Physics steps per control (reservoir) step (default 10, i.e. tau = 10 ms).
    pub steps_per_control: u32,
    /// Gravitational acceleration, m/s^2, pointing down -z (default 9.81).
    pub gravity: f64,
    /// Whether bars collide with each other (default true, MuJoCo's default).
    pub bar_collisions: bool,
    /// Rapier solver iterations per step (default 4, rapier's default).
    pub solver_iterations: u32,
    /// Rapier continuous collision detection substeps; 0 turns CCD off (default 0: the robot
    /// never moves a radius in one millisecond, and CCD costs about 10 % of a step).
    pub ccd_substeps: u32,
    /// A linear speed above this, m/s, is a divergence (default 50; a crawl is about 1 m/s).
    pub max_linear_speed: f64,
    /// An angular speed above this, rad/s, is a divergence (default 600; rapier clamps
    /// rotations at about 785 rad/s at 1 ms, and the MuJoCo reference's legitimate gaits peak
    /// at 212 rad/s about a bar's own axis).
    pub max_angular_speed: f64,
}

impl Default for SimulationSpec {
    fn default() -> Self {
        SimulationSpec {
            timestep: 0.001,
            steps_per_control: 10,
            gravity: 9.81,
            bar_collisions: true,
            solver_iterations: 4,
            ccd_substeps: 0,
            max_linear_speed: 50.0,
            max_angular_speed: 600.0,
        }
    }
}

/// Touch sensing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensingSpec {
    /// A floor contact point within this signed distance, m, counts as touching (default
    /// 0.001: rapier keeps predictive contacts up to 2 cm away, MuJoCo reports only
    /// penetrating ones; rapier's soft contacts rest at about zero distance).
    pub touch_distance: f64,
}

impl Default for SensingSpec {
    fn default() -> Self {
        SensingSpec {
            touch_distance: 0.001,
        }
    }
}

/// How the standard resting state is made: the equilibrium shape placed face-down just above
/// the floor with u = 1, settled with temporary body damping, then left free.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RestingSpec {
    /// The bottom face, label 1..=20 (default 19 = nodes {6, 9, 11}, the MuJoCo reference's
    /// initial face; the paper does not give its numbering).
    pub face: Face,
    /// Gap between the lowest capsule point and the floor at placement, m (default 0.002).
    pub drop_height: f64,
    /// Duration of the damped settling, s (default 5).
    pub damped_seconds: f64,
    /// Duration of the free settling after it, s (default 2).
    pub free_seconds: f64,
    /// Temporary linear damping during the damped phase, 1/s (default 1.2, about MuJoCo's
    /// 2 N s/m dof damping over a 1.73 kg bar).
    pub linear_damping: f64,
    /// Temporary angular damping during the damped phase, 1/s (default 20, about the
    /// reference's 2 N m s over a bar's transverse inertia).
    pub angular_damping: f64,
}

impl Default for RestingSpec {
    fn default() -> Self {
        RestingSpec {
            face: Face::from_label(19).expect("19 is a face label"),
            drop_height: 0.002,
            damped_seconds: 5.0,
            free_seconds: 2.0,
            linear_damping: 1.2,
            angular_damping: 20.0,
        }
    }
}

/// A robot spec that cannot be used, with the field it is about.
#[derive(Debug, thiserror::Error)]
pub enum SpecError {
    /// The TOML text is malformed or names an unknown key.
    #[error("invalid robot spec: {0}")]
    Parse(#[from] toml::de::Error),
    /// A value is out of range.
    #[error("invalid robot spec: `{field}` {reason}")]
    Invalid {
        /// Dotted path of the field, e.g. `passive.stiffness`.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
}

impl RobotSpec {
    /// Parses and validates a spec from TOML; omitted keys take their defaults.
    pub fn from_toml_str(text: &str) -> Result<RobotSpec, SpecError> {
        let spec: RobotSpec = toml::from_str(text)?;
        spec.validate()?;
        Ok(spec)
    }

    /// The spec as TOML (every key written out).
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("a robot spec always serialises to toml")
    }

    /// Checks every value; the first problem found is returned with its field name.
    pub fn validate(&self) -> Result<(), SpecError> {
        fn positive(field: &'static str, v: f64) -> Result<(), SpecError> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(SpecError::Invalid {
                    field,
                    reason: format!("must be a finite number > 0, got {v}"),
                })
            }
        }
        fn non_negative(field: &'static str, v: f64) -> Result<(), SpecError> {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(SpecError::Invalid {
                    field,
                    reason: format!("must be a finite number >= 0, got {v}"),
                })
            }
        }
        let b = &self.bars;
        positive("bars.length", b.length)?;
        positive("bars.radius", b.radius)?;
        positive("bars.density", b.density)?;
        if 2.0 * b.radius >= b.length {
            return Err(SpecError::Invalid {
                field: "bars.radius",
                reason: format!("must be less than half of bars.length, got {}", b.radius),
            });
        }
        non_negative("passive.stiffness", self.passive.stiffness)?;
        non_negative("passive.damping", self.passive.damping)?;
        positive("passive.rest_length", self.passive.rest_length)?;
        non_negative("actuators.stiffness", self.actuators.stiffness)?;
        non_negative("actuators.damping", self.actuators.damping)?;
        let [a0, a1] = self.actuators.nodes;
        for pair in [a0, a1] {
            let [i, j] = pair;
            if i >= NODE_COUNT || j >= NODE_COUNT {
                return Err(SpecError::Invalid {
                    field: "actuators.nodes",
                    reason: format!("node indices must be in 0..12, got {pair:?}"),
                });
            }
            if bar_of_node(i) == bar_of_node(j) {
                return Err(SpecError::Invalid {
                    field: "actuators.nodes",
                    reason: format!("{pair:?} are the two ends of one bar"),
                });
            }
        }
        let g = &self.ground;
        non_negative("ground.friction", g.friction)?;
        non_negative("ground.torsional_friction", g.torsional_friction)?;
        non_negative("ground.rolling_friction", g.rolling_friction)?;
        if !(g.restitution.is_finite() && (0.0..=1.0).contains(&g.restitution)) {
            return Err(SpecError::Invalid {
                field: "ground.restitution",
                reason: format!("must be in [0, 1], got {}", g.restitution),
            });
        }
        let s = &self.simulation;
        positive("simulation.timestep", s.timestep)?;
        if s.timestep > 0.01 {
            return Err(SpecError::Invalid {
                field: "simulation.timestep",
                reason: format!("must be at most 0.01 s, got {}", s.timestep),
            });
        }
        if s.steps_per_control == 0 {
            return Err(SpecError::Invalid {
                field: "simulation.steps_per_control",
                reason: "must be at least 1".into(),
            });
        }
        non_negative("simulation.gravity", s.gravity)?;
        if s.solver_iterations == 0 || s.solver_iterations > 100 {
            return Err(SpecError::Invalid {
                field: "simulation.solver_iterations",
                reason: format!("must be in 1..=100, got {}", s.solver_iterations),
            });
        }
        if s.ccd_substeps > 16 {
            return Err(SpecError::Invalid {
                field: "simulation.ccd_substeps",
                reason: format!("must be in 0..=16, got {}", s.ccd_substeps),
            });
        }
        positive("simulation.max_linear_speed", s.max_linear_speed)?;
        positive("simulation.max_angular_speed", s.max_angular_speed)?;
        non_negative("sensing.touch_distance", self.sensing.touch_distance)?;
        let r = &self.resting;
        non_negative("resting.drop_height", r.drop_height)?;
        non_negative("resting.damped_seconds", r.damped_seconds)?;
        non_negative("resting.free_seconds", r.free_seconds)?;
        non_negative("resting.linear_damping", r.linear_damping)?;
        non_negative("resting.angular_damping", r.angular_damping)?;
        Ok(())
    }

    /// Mass of one bar, kg: a cylinder of length `length - 2 radius` plus two hemispheres.
    pub fn bar_mass(&self) -> f64 {
        let (r, l) = (self.bars.radius, self.bars.length);
        let volume = std::f64::consts::PI * r * r * (l - 2.0 * r)
            + 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
        self.bars.density * volume
    }

    /// Physics steps per second of simulated time.
    pub fn control_period(&self) -> f64 {
        self.simulation.timestep * f64::from(self.simulation.steps_per_control)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_default_file_equals_the_built_in_defaults() {
        let spec = RobotSpec::from_toml_str(DEFAULT_ROBOT_TOML).unwrap();
        assert_eq!(spec, RobotSpec::default());
    }

    #[test]
    fn defaults_are_table_1() {
        let s = RobotSpec::default();
        assert_eq!(
            (s.bars.length, s.bars.radius, s.bars.density),
            (0.9, 0.025, 1000.0)
        );
        assert_eq!(
            (
                s.passive.stiffness,
                s.passive.damping,
                s.passive.rest_length
            ),
            (375.0, 7.5, 0.25)
        );
        assert_eq!((s.actuators.stiffness, s.actuators.damping), (375.0, 7.5));
        assert_eq!(s.ground.friction, 1.0);
        assert_eq!(
            (s.simulation.timestep, s.simulation.steps_per_control),
            (0.001, 10)
        );
        assert_eq!(s.simulation.gravity, 9.81);
        assert!((s.bar_mass() - 1.73442).abs() < 1e-4);
    }

    #[test]
    fn unknown_key_is_rejected_with_its_name() {
        let err = RobotSpec::from_toml_str("[passive]\nstifness = 300.0\n").unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("stifness"), "{msg}");
        let err = RobotSpec::from_toml_str("colour = 3\n").unwrap_err();
        assert!(err.to_string().contains("colour"), "{err}");
    }

    #[test]
    fn negative_stiffness_is_rejected_with_the_field_name() {
        let err = RobotSpec::from_toml_str("[passive]\nstiffness = -1.0\n").unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("passive.stiffness"), "{msg}");
        let err = RobotSpec::from_toml_str("[actuators]\nstiffness = -5.0\n").unwrap_err();
        assert!(err.to_string().contains("actuators.stiffness"), "{err}");
    }

    #[test]
    fn other_bad_values_name_their_field() {
        let cases = [
            ("[bars]\nradius = 0.5\n", "bars.radius"),
            ("[simulation]\ntimestep = 0.0\n", "simulation.timestep"),
            (
                "[simulation]\nsteps_per_control = 0\n",
                "simulation.steps_per_control",
            ),
            ("[actuators]\nnodes = [[0, 1], [3, 8]]\n", "actuators.nodes"),
            (
                "[actuators]\nnodes = [[0, 12], [3, 8]]\n",
                "actuators.nodes",
            ),
            ("[ground]\nrestitution = 2.0\n", "ground.restitution"),
            ("[resting]\nface = 21\n", "21"),
        ];
        for (text, field) in cases {
            let msg = RobotSpec::from_toml_str(text).unwrap_err().to_string();
            assert!(msg.contains(field), "{text:?}: {msg}");
        }
    }

    #[test]
    fn partial_file_keeps_other_defaults() {
        let spec = RobotSpec::from_toml_str("[passive]\nstiffness = 360.0\n").unwrap();
        assert_eq!(spec.passive.stiffness, 360.0);
        assert_eq!(spec.passive.damping, 7.5);
        assert_eq!(spec.actuators, ActuatorSpec::default());
    }

    #[test]
    fn toml_round_trip() {
        let spec = RobotSpec::default();
        let text = spec.to_toml_string();
        assert_eq!(RobotSpec::from_toml_str(&text).unwrap(), spec);
    }
}
