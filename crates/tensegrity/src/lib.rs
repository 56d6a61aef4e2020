//! The six-bar tensegrity robot on rapier3d: the physical reservoir of mfprc.
//!
//! [`RobotSpec`] holds every parameter (Table 1 of the paper by default, loadable from TOML);
//! [`passive_equilibrium`] finds Jessen's form and the actuator length L; [`Robot`] is the live
//! simulation: a resting state on any of the 20 [`Face`]s, control steps with motor commands u,
//! sensing ([`Observation`]: the 48-dim [`ReservoirMeasurement`], touch, centre of mass, nodes),
//! snapshots that continue bit-identically, live stiffness changes, and typed [`Divergence`]
//! errors instead of NaN. No async, no I/O, no clocks.

pub mod body;
pub mod body_state;
mod contact_gate;
mod divergence;
mod equilibrium;
mod physics;
mod relaxation;
mod robot;
mod sensors;
mod spec;
pub mod structure;
pub mod topology;

pub use body::{Body, BodyError, BodyFaces, BodyModel, FaceTally, STRUCTURE_RESTING_FACE};
pub use body_state::{BarState, BodyState, TANGENT_DIM, Tangent};
pub use equilibrium::{Equilibrium, EquilibriumError, passive_equilibrium};
pub use robot::{Divergence, DivergenceReason, Robot, RobotError, RobotSnapshot};
pub use sensors::{
    BodyObservation, Observation, ReservoirMeasurement, TouchCounter, bottom_face, most_touching,
};
pub use spec::{
    ActuatorSpec, BarSpec, DEFAULT_ROBOT_TOML, GroundSpec, RestingSpec, RobotSpec, SensingSpec,
    SimulationSpec, SpecError, TendonSpec,
};
pub use topology::{Face, FaceKind, MEASUREMENT_DIM, NODE_COUNT};
