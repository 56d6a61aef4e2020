//! `Robot`: the live rapier3d simulation of the six-bar tensegrity and its control step.
//!
//! One control step holds the actuator rest lengths `L * u` for `steps_per_control` physics
//! steps. Before every physics step the 26 tendon forces F = -k (x - x_r) - c xdot are computed
//! in f64 from the bodies' poses and velocities and applied at the nodes (as each bar's net force
//! and torque about its centre of mass). Rapier integrates in f32 (its fastest build; see
//! docs/physics.md). The hot loop allocates nothing.

mod body;
mod snapshot;

use crate::contact_gate::{ContactGate, GateBudgets, GateGeometry};
pub use crate::divergence::{Divergence, DivergenceReason};
use crate::equilibrium::{Equilibrium, EquilibriumError, face_down, passive_equilibrium};
use crate::physics::{self, BarShape, v3};
use crate::sensors::Observation;
use crate::spec::{RobotSpec, SpecError};
use crate::topology::{BAR_COUNT, CABLES, Face, NODE_COUNT};
use rapier3d::prelude::*;
use serde::{Deserialize, Serialize};

/// Failure to build or restore a robot.
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    /// The spec is invalid.
    #[error(transparent)]
    Spec(#[from] SpecError),
    /// The passive equilibrium could not be found.
    #[error(transparent)]
    Equilibrium(#[from] EquilibriumError),
    /// The robot diverged while settling.
    #[error("while settling the resting state: {0}")]
    Settling(Divergence),
    /// A snapshot could not be decoded.
    #[error("invalid robot snapshot: {0}")]
    Snapshot(String),
    /// A perturbation cannot be applied.
    #[error("invalid perturbation: {0}")]
    Perturbation(String),
}

/// A stored simulation state: restoring it continues bit-identically to an uninterrupted run.
#[derive(Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct RobotSnapshot {
    /// bincode (v2, standard config) encoding of the robot's whole dynamic state.
    pub bytes: Vec<u8>,
}

impl std::fmt::Debug for RobotSnapshot {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "RobotSnapshot({} bytes)", self.bytes.len())
    }
}

/// The parts of a robot's state that are not in the spec; this is what a snapshot encodes.
#[derive(Serialize, Deserialize)]
struct RobotState {
    spec: RobotSpec,
    world: PhysicsWorld,
    bars: [RigidBodyHandle; BAR_COUNT],
    bar_colliders: [ColliderHandle; BAR_COUNT],
    ground: ColliderHandle,
    actuator_length: f64,
    passive_stiffness: f64,
    actuator_stiffness: f64,
    u: [f64; 2],
    control_step: u64,
    physics_step: u64,
}

/// Per-node kinematics computed each physics step; kept to avoid reallocation.
#[derive(Debug, Clone, Copy, Default)]
struct NodeKinematics {
    position: [[f64; 3]; NODE_COUNT],
    velocity: [[f64; 3]; NODE_COUNT],
}

/// The simulated robot.
pub struct Robot {
    state: RobotState,
    nodes: NodeKinematics,
    node_forces: [[f64; 3]; NODE_COUNT],
    /// Which contact pairs rapier sees (module `contact_gate`); `None` when gating is off.
    /// Its state lives in the colliders' groups, so snapshots carry it.
    gate: Option<ContactGate>,
    gate_budgets: GateBudgets,
}

impl std::fmt::Debug for Robot {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Robot")
            .field("control_step", &self.state.control_step)
            .field("u", &self.state.u)
            .finish_non_exhaustive()
    }
}

impl Robot {
    /// The standard resting state: `spec.resting.face` down, settled, at time 0.
    pub fn resting(spec: &RobotSpec) -> Result<Robot, RobotError> {
        Robot::resting_on(spec, spec.resting.face)
    }

    /// A resting state on `face`: the equilibrium shape placed face-down `drop_height` above
    /// the floor with u = 1, settled with temporary damping and then left free; time is 0.
    pub fn resting_on(spec: &RobotSpec, face: Face) -> Result<Robot, RobotError> {
        let mut robot = Robot::placed(spec, face, spec.resting.drop_height)?;
        let r = &spec.resting;
        let dt = spec.simulation.timestep;
        robot.set_body_damping(r.linear_damping, r.angular_damping);
        let damped = (r.damped_seconds / dt).round() as u64;
        let free = (r.free_seconds / dt).round() as u64;
        for _ in 0..damped {
            robot.physics_step().map_err(RobotError::Settling)?;
        }
        robot.set_body_damping(0.0, 0.0);
        for _ in 0..free {
            robot.physics_step().map_err(RobotError::Settling)?;
        }
        robot.state.control_step = 0;
        robot.state.physics_step = 0;
        Ok(robot)
    }

    /// The equilibrium shape with `face` pointing down, its lowest point `height` above the
    /// floor, at rest, u = 1, not settled.
    pub fn placed(spec: &RobotSpec, face: Face, height: f64) -> Result<Robot, RobotError> {
        spec.validate()?;
        let eq = passive_equilibrium(spec)?;
        let nodes = face_down(&eq, face);
        Ok(Robot::build(spec, &eq, &nodes, height))
    }

    fn build(
        spec: &RobotSpec,
        eq: &Equilibrium,
        nodes: &[[f64; 3]; NODE_COUNT],
        height: f64,
    ) -> Robot {
        let mut world = physics::new_world(&spec.simulation);
        let shapes = std::array::from_fn::<_, BAR_COUNT, _>(|b| BarShape {
            ends: [2 * b, 2 * b + 1],
            length: spec.bars.length,
            radius: spec.bars.radius,
            density: spec.bars.density,
        });
        // Every pair starts on; without bar collisions bars only ever meet the ground.
        let gate = ContactGate::all_on(spec.simulation.bar_collisions);
        let (ground, bars, bar_colliders) = physics::insert_floor_and_bars(
            &mut world,
            &spec.ground,
            &shapes,
            nodes,
            height,
            ContactGate::floor_groups(),
            |b| gate.bar_groups(b),
        );
        let bars: [RigidBodyHandle; BAR_COUNT] = bars.try_into().expect("one body per bar");
        let bar_colliders: [ColliderHandle; BAR_COUNT] =
            bar_colliders.try_into().expect("one collider per bar");
        let state = RobotState {
            spec: spec.clone(),
            world,
            bars,
            bar_colliders,
            ground,
            actuator_length: eq.actuator_length,
            passive_stiffness: spec.passive.stiffness,
            actuator_stiffness: spec.actuators.stiffness,
            u: [1.0, 1.0],
            control_step: 0,
            physics_step: 0,
        };
        let mut robot = Robot {
            state,
            nodes: NodeKinematics::default(),
            node_forces: [[0.0; 3]; NODE_COUNT],
            gate: Some(gate),
            gate_budgets: GateBudgets::default(),
        };
        robot.update_node_kinematics();
        robot
    }

    /// Contact gating on (the default) or off. Gating changes no result: every contact point
    /// rapier would compute is computed (module `contact_gate`; the test
    /// `contact_gating_changes_no_bit` compares both over long drives). Off is for that check
    /// and for measuring its speed-up.
    pub fn set_contact_gating(&mut self, on: bool) {
        let all_on = ContactGate::all_on(self.state.spec.simulation.bar_collisions);
        self.apply_gate(all_on, u32::MAX);
        self.gate = on.then_some(all_on);
        self.gate_budgets = GateBudgets::default();
    }

    /// Writes `gate` into the colliders of the bars in `bars` (a bit mask).
    fn apply_gate(&mut self, gate: ContactGate, bars: u32) {
        for b in 0..BAR_COUNT {
            if bars & (1 << b) != 0 {
                let collider = &mut self.state.world.colliders[self.state.bar_colliders[b]];
                collider.set_collision_groups(gate.bar_groups(b));
            }
        }
    }

    /// Switches contact pairs for the coming physics step from the current node positions.
    fn update_gate(&mut self) {
        let Some(mut gate) = self.gate else {
            return;
        };
        let spec = &self.state.spec;
        let radius = spec.bars.radius;
        // Nodes sit at the cap tips; the capsule's segment is shorter by one radius per end.
        let ratio = (spec.bars.length / 2.0 - radius) / (spec.bars.length / 2.0);
        let x = &self.nodes.position;
        let segments = std::array::from_fn(|b| {
            let (p, q) = (x[2 * b], x[2 * b + 1]);
            let c = [0, 1, 2].map(|a| 0.5 * (p[a] + q[a]));
            let h = [0, 1, 2].map(|a| 0.5 * (p[a] - q[a]) * ratio);
            [
                [c[0] + h[0], c[1] + h[1], c[2] + h[2]],
                [c[0] - h[0], c[1] - h[1], c[2] - h[2]],
            ]
        });
        let geometry = GateGeometry {
            radius,
            prediction: f64::from(
                self.state
                    .world
                    .integration_parameters
                    .prediction_distance(),
            ),
        };
        let changed = gate.update(x, &segments, &geometry, &mut self.gate_budgets);
        if changed != 0 {
            self.apply_gate(gate, changed);
            self.gate = Some(gate);
        }
    }

    fn set_body_damping(&mut self, linear: f64, angular: f64) {
        physics::set_damping(&mut self.state.world, &self.state.bars, linear, angular);
    }

    /// The spec this robot was built from (stiffness may since have been changed live).
    pub fn spec(&self) -> &RobotSpec {
        &self.state.spec
    }

    /// L, the actuator length at the passive equilibrium, m.
    pub fn actuator_length(&self) -> f64 {
        self.state.actuator_length
    }

    /// Control steps taken since the resting state.
    pub fn control_step(&self) -> u64 {
        self.state.control_step
    }

    /// Physics steps taken since the resting state.
    pub fn physics_steps(&self) -> u64 {
        self.state.physics_step
    }

    /// The motor command currently held.
    pub fn command(&self) -> [f64; 2] {
        self.state.u
    }

    /// Stiffness of all passive tendons, N/m.
    pub fn passive_stiffness(&self) -> f64 {
        self.state.passive_stiffness
    }

    /// Stiffness of both actuators, N/m.
    pub fn actuator_stiffness(&self) -> f64 {
        self.state.actuator_stiffness
    }

    /// Changes the stiffness of all passive tendons on the live simulation (the paper's
    /// post-learning sweeps); the equilibrium length L is not recomputed.
    pub fn set_passive_stiffness(&mut self, stiffness: f64) {
        self.state.passive_stiffness = stiffness;
    }

    /// Changes the stiffness of both actuators on the live simulation.
    pub fn set_actuator_stiffness(&mut self, stiffness: f64) {
        self.state.actuator_stiffness = stiffness;
    }

    /// Changes gravity on the live simulation (a post-learning change of the environment, as
    /// [`Robot::set_passive_stiffness`] is of the body). The same value changes nothing.
    pub fn set_gravity(&mut self, gravity: f64) {
        let st = &mut self.state;
        physics::set_gravity(&mut st.world, &mut st.spec.simulation, gravity);
    }

    /// Changes the friction coefficient of the floor and of every bar on the live simulation,
    /// as [`Robot`]'s builder sets both. The same value changes nothing (rapier would mark the
    /// colliders modified).
    pub fn set_ground_friction(&mut self, friction: f64) {
        let st = &mut self.state;
        let (bars, floor) = (&st.bar_colliders, st.ground);
        physics::set_friction(&mut st.world, &mut st.spec.ground, bars, floor, friction);
    }

    /// An external impulse `impulse` (N s, world frame) on node `node` (0..12, a bar tip),
    /// applied at once to the bar's velocities: a scripted perturbation (a kick, a push that
    /// rolls the robot onto another face). Errors on a bad node or a non-finite impulse.
    pub fn apply_node_impulse(&mut self, node: usize, impulse: [f64; 3]) -> Result<(), RobotError> {
        if node >= NODE_COUNT {
            return Err(RobotError::Perturbation(format!(
                "node must be in 0..{NODE_COUNT}, got {node}"
            )));
        }
        if !impulse.iter().all(|x| x.is_finite()) {
            return Err(RobotError::Perturbation(format!(
                "impulse must be finite, got {impulse:?}"
            )));
        }
        let point = v3(self.node_kinematics().position[node]);
        let body = &mut self.state.world.bodies[self.state.bars[node / 2]];
        body.apply_impulse_at_point(v3(impulse), point, true);
        self.update_node_kinematics();
        Ok(())
    }

    /// One control step: holds rest lengths `L * u` for `steps_per_control` physics steps.
    ///
    /// After an error the robot is in an unusable state and must be dropped.
    pub fn step(&mut self, u: [f64; 2]) -> Result<(), Divergence> {
        if !(u[0].is_finite() && u[1].is_finite()) {
            return Err(self.divergence(DivergenceReason::NonFiniteInput { u }));
        }
        self.state.u = u;
        for _ in 0..self.state.spec.simulation.steps_per_control {
            self.physics_step()?;
        }
        self.check_state()?;
        self.state.control_step += 1;
        Ok(())
    }

    fn divergence(&self, reason: DivergenceReason) -> Divergence {
        Divergence {
            control_step: self.state.control_step,
            physics_step: self.state.physics_step,
            reason,
        }
    }

    /// Node positions and velocities of the current state (the one place they are derived).
    fn node_kinematics(&self) -> NodeKinematics {
        let half = (self.state.spec.bars.length / 2.0) as Real;
        let mut nodes = NodeKinematics::default();
        physics::read_nodes(
            &self.state.world,
            &self.state.bars,
            |b| ([2 * b, 2 * b + 1], half),
            &mut nodes.position,
            &mut nodes.velocity,
        );
        nodes
    }

    fn update_node_kinematics(&mut self) {
        self.nodes = self.node_kinematics();
    }

    /// Adds the force of a spring-damper between nodes i and j to `node_forces`.
    #[inline]
    fn add_tendon(&mut self, pair: [usize; 2], stiffness: f64, damping: f64, rest: f64) {
        let (x, v) = (&self.nodes.position, &self.nodes.velocity);
        physics::add_tendon(x, v, &mut self.node_forces, pair, stiffness, damping, rest);
    }

    fn physics_step(&mut self) -> Result<(), Divergence> {
        self.update_node_kinematics();
        // The floor pairs that were on during the last physics step (read by the friction).
        let floor_pairs = self.gate.map_or(u32::MAX, |g| g.floor_mask());
        self.update_gate();
        self.node_forces = [[0.0; 3]; NODE_COUNT];
        let (kp, cp, rp) = (
            self.state.passive_stiffness,
            self.state.spec.passive.damping,
            self.state.spec.passive.rest_length,
        );
        for cable in CABLES {
            self.add_tendon(cable, kp, cp, rp);
        }
        let (ka, ca, l) = (
            self.state.actuator_stiffness,
            self.state.spec.actuators.damping,
            self.state.actuator_length,
        );
        for (k, pair) in self.state.spec.actuators.nodes.into_iter().enumerate() {
            self.add_tendon(pair, ka, ca, l * self.state.u[k]);
        }
        if let Err(reason) = physics::apply_node_forces(
            &mut self.state.world,
            &self.state.bars,
            |b| [2 * b, 2 * b + 1],
            &self.nodes.position,
            &self.node_forces,
        ) {
            return Err(self.divergence(reason));
        }
        if self.state.spec.ground.emulate_rolling_friction {
            self.apply_rolling_friction(floor_pairs);
        }
        self.state.world.step();
        self.state.physics_step += 1;
        Ok(())
    }

    /// MuJoCo-style rolling and torsional friction at floor contacts (module `physics`);
    /// `floor_pairs` masks the bars whose floor pair was gated on during the last physics step.
    fn apply_rolling_friction(&mut self, floor_pairs: u32) {
        let st = &mut self.state;
        physics::apply_rolling_friction(
            &mut st.world,
            st.ground,
            &st.bars,
            &st.bar_colliders,
            floor_pairs,
            &st.spec.ground,
            st.spec.simulation.timestep,
        );
    }

    fn check_state(&self) -> Result<(), Divergence> {
        let sim = &self.state.spec.simulation;
        let floor = -self.state.spec.bars.radius;
        physics::check_bars(&self.state.world, &self.state.bars, sim)
            .map_err(|reason| self.divergence(reason))?;
        for node in self.node_kinematics().position {
            if node[2] < floor {
                return Err(self.divergence(DivergenceReason::ThroughFloor { height: node[2] }));
            }
        }
        Ok(())
    }

    /// Reads the sensors at the current state into `out` (allocation-free).
    pub fn observe(&self, out: &mut Observation) {
        let NodeKinematics {
            position: nodes,
            velocity: velocities,
        } = self.node_kinematics();
        let com = physics::centre_of_mass(&self.state.world, &self.state.bars, &mut out.axial_spin);
        physics::measure_cables(
            CABLES.iter().copied(),
            &nodes,
            &velocities,
            &mut out.measurement.0,
        );
        out.nodes = nodes;
        out.com = com;
        out.touch = self.touching_nodes();
    }

    /// Bool per node: a floor contact of its bar within `touch_distance`, on that node's side
    /// of the bar centre (the MuJoCo reference's rule).
    fn touching_nodes(&self) -> [bool; NODE_COUNT] {
        let st = &self.state;
        let threshold = st.spec.sensing.touch_distance as Real;
        let mut touch = [false; NODE_COUNT];
        physics::sense_touch(
            &st.world,
            st.ground,
            &st.bar_colliders,
            |b| [2 * b, 2 * b + 1],
            threshold,
            &mut touch,
        );
        touch
    }

    /// Contact points between two bars within `sensing.touch_distance` at the current state
    /// (a diagnostic: how often bar-bar collisions really happen).
    pub fn bar_bar_contacts(&self) -> usize {
        let st = &self.state;
        let threshold = st.spec.sensing.touch_distance as Real;
        st.world
            .narrow_phase
            .contact_pairs()
            .filter(|p| p.collider1 != st.ground && p.collider2 != st.ground)
            .flat_map(|p| p.manifolds().iter())
            .flat_map(|m| m.points.iter())
            .filter(|point| point.dist <= threshold)
            .count()
    }

    /// Kinetic plus gravitational potential plus elastic energy, J (for tests and diagnostics).
    pub fn mechanical_energy(&self) -> f64 {
        let st = &self.state;
        let g = st.spec.simulation.gravity;
        let mut energy = 0.0;
        for &h in &st.bars {
            let body = &st.world.bodies[h];
            energy += f64::from(body.kinetic_energy());
            energy += f64::from(body.mass()) * g * f64::from(body.center_of_mass().z);
        }
        // Fresh kinematics: `self.nodes` is from before the last physics step.
        let x = &self.node_kinematics().position;
        let stretch = |[i, j]: [usize; 2], rest: f64| {
            let d = [0, 1, 2].map(|a| x[j][a] - x[i][a]);
            (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() - rest
        };
        for cable in CABLES {
            energy +=
                0.5 * st.passive_stiffness * stretch(cable, st.spec.passive.rest_length).powi(2);
        }
        for (k, pair) in st.spec.actuators.nodes.into_iter().enumerate() {
            energy +=
                0.5 * st.actuator_stiffness * stretch(pair, st.actuator_length * st.u[k]).powi(2);
        }
        energy
    }

    /// Total kinetic energy of the bars, J.
    pub fn kinetic_energy(&self) -> f64 {
        self.state
            .bars
            .iter()
            .map(|&h| f64::from(self.state.world.bodies[h].kinetic_energy()))
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A snapshot whose handles are not its world's is refused (fuzzing found one that
    /// panicked at the first index).
    #[test]
    fn a_snapshot_with_foreign_handles_is_refused() {
        let robot =
            Robot::placed(&RobotSpec::default(), Face::from_label(1).unwrap(), 0.05).unwrap();
        let decode = |bytes: &[u8]| -> RobotState {
            bincode::serde::decode_from_slice(bytes, bincode::config::standard())
                .unwrap()
                .0
        };
        let encode = |state: &RobotState| RobotSnapshot {
            bytes: bincode::serde::encode_to_vec(state, bincode::config::standard()).unwrap(),
        };
        let mut state = decode(&robot.snapshot().bytes);
        state.bar_colliders[0] = ColliderHandle::from_raw_parts(99, 0);
        let err = Robot::restore(&encode(&state)).unwrap_err().to_string();
        assert!(err.contains("a bar's collider"), "{err}");
        let mut state = decode(&robot.snapshot().bytes);
        state.bar_colliders.swap(0, 1);
        assert!(
            Robot::restore(&encode(&state)).is_err(),
            "a collider on another bar"
        );
        assert!(Robot::restore(&robot.snapshot()).is_ok());
    }

    /// A snapshot as robots made them before contact gating: bars in group 1 meeting groups
    /// 1 and 2, the floor in every group.
    fn legacy_snapshot(robot: &Robot) -> RobotSnapshot {
        let mut state: RobotState =
            bincode::serde::decode_from_slice(&robot.snapshot().bytes, bincode::config::standard())
                .unwrap()
                .0;
        let bars = InteractionGroups::new(
            Group::GROUP_1,
            Group::GROUP_1 | Group::GROUP_2,
            Default::default(),
        );
        for &c in &state.bar_colliders {
            state.world.colliders[c].set_collision_groups(bars);
        }
        let ground = state.ground;
        state.world.colliders[ground].set_collision_groups(InteractionGroups::all());
        // A round trip through bincode, as a stored snapshot would make.
        let bytes = bincode::serde::encode_to_vec(&state, bincode::config::standard()).unwrap();
        RobotSnapshot { bytes }
    }

    #[test]
    fn snapshots_from_before_contact_gating_restore_gated_and_exact() {
        let spec = RobotSpec::default();
        let mut robot = Robot::resting(&spec).unwrap();
        for _ in 0..300 {
            robot.step([0.6, 1.3]).unwrap();
        }
        let legacy = legacy_snapshot(&robot);
        let mut gated = Robot::restore(&legacy).unwrap();
        assert!(gated.gate.is_some(), "re-encoded and gated");
        let mut ungated = Robot::restore(&legacy).unwrap();
        ungated.set_contact_gating(false);
        let mut a = Observation::default();
        let mut b = Observation::default();
        for t in 0..500 {
            let u = [0.7 + 0.3 * (t as f64 * 0.4).sin(), 1.0];
            gated.step(u).unwrap();
            ungated.step(u).unwrap();
            gated.observe(&mut a);
            ungated.observe(&mut b);
            assert_eq!(a, b, "control step {t}");
        }
    }
}
