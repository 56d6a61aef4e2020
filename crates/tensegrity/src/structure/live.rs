//! `StructureRobot`: any structure of a robot file as a live rapier3d simulation, on the same
//! physics as the six-bar (`crate::physics`): a capsule per bar, the cables and actuators as
//! spring-dampers between nodes, the floor, rolling friction, touch at every node, resting
//! states on every face of its hull, control steps, snapshots that continue bit-identically.
//!
//! What it reports each control step ([`BodyObservation`], every body's observation) is the
//! six-bar's `Observation` sized by the structure: the reservoir measurement is every cable's length
//! then every cable's rate (actuators are not cables, as the six-bar's are not), a touch flag
//! per node, the centre of mass and the nodes. Actuator `k`'s rest length is `L_k * u_k`, `L_k`
//! its length in the form. Contact gating (`crate::contact_gate`, built for the six-bar's 15
//! bar pairs) is not applied: every pair is computed, which gating would not change anyway.

use super::form_finding::Form;
use super::{MemberDefaults, StructureError, StructureSpec};
use crate::divergence::{Divergence, DivergenceReason};
use crate::physics::{self, BarShape};
use crate::robot::RobotSnapshot;
use crate::sensors::BodyObservation;
use crate::spec::{RobotSpec, SpecError};
use rapier3d::prelude::*;
use serde::{Deserialize, Serialize};

mod body;
mod params;

/// Failure to build or restore a structure's robot.
#[derive(Debug, thiserror::Error)]
pub enum StructureRobotError {
    /// The robot sections are invalid.
    #[error(transparent)]
    Spec(#[from] SpecError),
    /// The structure is invalid.
    #[error(transparent)]
    Structure(#[from] StructureError),
    /// The form does not belong to the structure.
    #[error("the form does not fit the structure: {0}")]
    Form(String),
    /// No such face.
    #[error("face {label} is not one of the structure's faces 1..={count}")]
    Face {
        /// The label asked for.
        label: usize,
        /// How many faces the hull has.
        count: usize,
    },
    /// It diverged while settling.
    #[error("while settling the resting state: {0}")]
    Settling(Divergence),
    /// A snapshot could not be decoded.
    #[error("invalid structure snapshot: {0}")]
    Snapshot(String),
    /// A scripted push cannot be applied.
    #[error("invalid perturbation: {0}")]
    Perturbation(String),
}

/// A tendon with every value resolved.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Tendon {
    nodes: [usize; 2],
    stiffness: f64,
    damping: f64,
    /// Rest length; an actuator's is its form length `L`, scaled by `u` each step.
    rest_length: f64,
}

/// The members with the robot file's defaults filled in (derived from the state, never
/// stored, so a snapshot cannot disagree with its spec).
#[derive(Debug, Clone, PartialEq)]
struct Members {
    bars: Vec<BarShape>,
    cables: Vec<Tendon>,
    actuators: Vec<Tendon>,
}

impl Members {
    fn resolve(spec: &RobotSpec, structure: &StructureSpec, form: &Form) -> Members {
        let d = MemberDefaults::of(spec);
        let lengths = structure.bar_lengths(&d);
        Members {
            bars: structure
                .bars
                .iter()
                .zip(lengths)
                .map(|(b, length)| BarShape {
                    ends: b.nodes,
                    length,
                    radius: b.radius.unwrap_or(d.bar_radius),
                    density: b.density.unwrap_or(d.bar_density),
                })
                .collect(),
            cables: structure
                .cables
                .iter()
                .map(|c| Tendon {
                    nodes: c.nodes,
                    stiffness: c.stiffness.unwrap_or(d.cable_stiffness),
                    damping: c.damping.unwrap_or(d.cable_damping),
                    rest_length: c.rest_length.unwrap_or(d.cable_rest_length),
                })
                .collect(),
            actuators: structure
                .actuators
                .iter()
                .zip(&form.actuator_lengths)
                .map(|(a, &length)| Tendon {
                    nodes: a.nodes,
                    stiffness: a.stiffness.unwrap_or(d.actuator_stiffness),
                    damping: a.damping.unwrap_or(d.actuator_damping),
                    rest_length: length,
                })
                .collect(),
        }
    }
}

/// The whole dynamic state; what a snapshot encodes.
#[derive(Serialize, Deserialize)]
struct StructureState {
    spec: RobotSpec,
    /// As JSON text: its optional members are left out when absent, which a format without
    /// field names (bincode) cannot read back.
    #[serde(with = "structure_as_json")]
    structure: StructureSpec,
    form: Form,
    world: PhysicsWorld,
    bars: Vec<RigidBodyHandle>,
    bar_colliders: Vec<ColliderHandle>,
    floor: ColliderHandle,
    u: Vec<f64>,
    control_step: u64,
    physics_step: u64,
}

mod structure_as_json {
    use super::StructureSpec;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(v: &StructureSpec, s: S) -> Result<S::Ok, S::Error> {
        serde_json::to_string(v)
            .map_err(serde::ser::Error::custom)?
            .serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<StructureSpec, D::Error> {
        let text = String::deserialize(d)?;
        serde_json::from_str(&text).map_err(serde::de::Error::custom)
    }
}

/// The live simulation of a structure (module docs).
pub struct StructureRobot {
    state: StructureState,
    members: Members,
    position: Vec<[f64; 3]>,
    velocity: Vec<[f64; 3]>,
    node_forces: Vec<[f64; 3]>,
}

impl std::fmt::Debug for StructureRobot {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("StructureRobot")
            .field("bars", &self.state.bars.len())
            .field("control_step", &self.state.control_step)
            .field("u", &self.state.u)
            .finish_non_exhaustive()
    }
}

impl StructureRobot {
    /// A resting state on face `label` (1-based, of `form.faces`): the form placed with that
    /// face down `drop_height` above the floor with u = 1, settled with temporary damping and
    /// then left free, as the six-bar's resting states are made; time is 0.
    pub fn resting_on(
        spec: &RobotSpec,
        structure: &StructureSpec,
        form: &Form,
        label: usize,
    ) -> Result<StructureRobot, StructureRobotError> {
        let mut robot =
            StructureRobot::placed(spec, structure, form, label, spec.resting.drop_height)?;
        let r = &spec.resting;
        let dt = spec.simulation.timestep;
        let st = &mut robot.state;
        physics::set_damping(&mut st.world, &st.bars, r.linear_damping, r.angular_damping);
        for _ in 0..(r.damped_seconds / dt).round() as u64 {
            robot
                .physics_step()
                .map_err(StructureRobotError::Settling)?;
        }
        let st = &mut robot.state;
        physics::set_damping(&mut st.world, &st.bars, 0.0, 0.0);
        for _ in 0..(r.free_seconds / dt).round() as u64 {
            robot
                .physics_step()
                .map_err(StructureRobotError::Settling)?;
        }
        robot.state.control_step = 0;
        robot.state.physics_step = 0;
        Ok(robot)
    }

    /// The form with face `label` down, its lowest point `height` above the floor, at rest,
    /// u = 1, not settled.
    pub fn placed(
        spec: &RobotSpec,
        structure: &StructureSpec,
        form: &Form,
        label: usize,
        height: f64,
    ) -> Result<StructureRobot, StructureRobotError> {
        spec.validate()?;
        structure.validate(&MemberDefaults::of(spec))?;
        check_form(structure, form)?;
        let count = form.faces.len();
        if label == 0 || label > count {
            return Err(StructureRobotError::Face { label, count });
        }
        let nodes = super::hull::resting_on(&form.nodes, form.faces[label - 1]);
        Ok(StructureRobot::build(spec, structure, form, &nodes, height))
    }

    /// The structure with its nodes at `nodes`, lifted so its lowest point is `height` above
    /// the floor; every input already checked.
    fn build(
        spec: &RobotSpec,
        structure: &StructureSpec,
        form: &Form,
        nodes: &[[f64; 3]],
        height: f64,
    ) -> StructureRobot {
        let members = Members::resolve(spec, structure, form);
        let mut world = physics::new_world(&spec.simulation);
        let (floor_groups, bar_groups) = groups(spec.simulation.bar_collisions);
        let (floor, bars, bar_colliders) = physics::insert_floor_and_bars(
            &mut world,
            &spec.ground,
            &members.bars,
            nodes,
            height,
            floor_groups,
            |_| bar_groups,
        );
        let state = StructureState {
            spec: spec.clone(),
            structure: structure.clone(),
            form: form.clone(),
            world,
            bars,
            bar_colliders,
            floor,
            u: vec![1.0; structure.actuators.len()],
            control_step: 0,
            physics_step: 0,
        };
        StructureRobot::from_state(state, members)
    }

    fn from_state(state: StructureState, members: Members) -> StructureRobot {
        let n = state.structure.node_count();
        let mut robot = StructureRobot {
            state,
            members,
            position: vec![[0.0; 3]; n],
            velocity: vec![[0.0; 3]; n],
            node_forces: vec![[0.0; 3]; n],
        };
        robot.read_nodes();
        robot
    }

    /// The robot sections it was built from.
    pub fn spec(&self) -> &RobotSpec {
        &self.state.spec
    }

    /// Its structure.
    pub fn structure(&self) -> &StructureSpec {
        &self.state.structure
    }

    /// The form it was built from (its faces, `L` of each actuator).
    pub fn form(&self) -> &Form {
        &self.state.form
    }

    /// Motor signals: one per actuator.
    pub fn motor_count(&self) -> usize {
        self.state.u.len()
    }

    /// Reservoir channels: two per cable.
    pub fn measurement_dim(&self) -> usize {
        2 * self.members.cables.len()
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
    pub fn command(&self) -> &[f64] {
        &self.state.u
    }

    /// An observation sized for this structure, to pass to [`StructureRobot::observe`].
    pub fn new_observation(&self) -> BodyObservation {
        let n = self.state.structure.node_count();
        BodyObservation::sized(self.measurement_dim(), n, self.state.bars.len())
    }

    /// One control step: holds actuator `k` at rest length `L_k * u[k]` for
    /// `steps_per_control` physics steps. `u` has one command per actuator.
    ///
    /// After an error the robot is in an unusable state and must be dropped.
    pub fn step(&mut self, u: &[f64]) -> Result<(), Divergence> {
        assert_eq!(u.len(), self.state.u.len(), "one command per actuator");
        if let Some(motor) = u.iter().position(|v| !v.is_finite()) {
            return Err(self.divergence(DivergenceReason::NonFiniteMotor {
                motor,
                value: u[motor],
            }));
        }
        self.state.u.copy_from_slice(u);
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

    fn read_nodes(&mut self) {
        let bars = &self.members.bars;
        physics::read_nodes(
            &self.state.world,
            &self.state.bars,
            |b| (bars[b].ends, (bars[b].length / 2.0) as Real),
            &mut self.position,
            &mut self.velocity,
        );
    }

    fn physics_step(&mut self) -> Result<(), Divergence> {
        self.read_nodes();
        self.node_forces.fill([0.0; 3]);
        let (x, v) = (&self.position, &self.velocity);
        for c in &self.members.cables {
            let f = &mut self.node_forces;
            physics::add_tendon(x, v, f, c.nodes, c.stiffness, c.damping, c.rest_length);
        }
        for (a, &u) in self.members.actuators.iter().zip(&self.state.u) {
            let f = &mut self.node_forces;
            physics::add_tendon(x, v, f, a.nodes, a.stiffness, a.damping, a.rest_length * u);
        }
        let bars = &self.members.bars;
        if let Err(reason) = physics::apply_node_forces(
            &mut self.state.world,
            &self.state.bars,
            |b| bars[b].ends,
            &self.position,
            &self.node_forces,
        ) {
            return Err(self.divergence(reason));
        }
        let st = &mut self.state;
        if st.spec.ground.emulate_rolling_friction {
            physics::apply_rolling_friction(
                &mut st.world,
                st.floor,
                &st.bars,
                &st.bar_colliders,
                u32::MAX,
                &st.spec.ground,
                st.spec.simulation.timestep,
            );
        }
        st.world.step();
        st.physics_step += 1;
        Ok(())
    }

    fn check_state(&mut self) -> Result<(), Divergence> {
        physics::check_bars(
            &self.state.world,
            &self.state.bars,
            &self.state.spec.simulation,
        )
        .map_err(|reason| self.divergence(reason))?;
        self.read_nodes();
        for (node, bar) in self.node_bars() {
            let height = self.position[node][2];
            if height < -bar.radius {
                return Err(self.divergence(DivergenceReason::ThroughFloor { height }));
            }
        }
        Ok(())
    }

    /// Every node with its bar.
    fn node_bars(&self) -> impl Iterator<Item = (usize, &BarShape)> {
        self.members
            .bars
            .iter()
            .flat_map(|b| b.ends.into_iter().map(move |n| (n, b)))
    }

    /// Reads the sensors at the current state into `out` (made by
    /// [`StructureRobot::new_observation`]; allocation-free). It refreshes the cached node
    /// kinematics, which the next physics step recomputes anyway.
    pub fn observe(&mut self, out: &mut BodyObservation) {
        self.read_nodes();
        let st = &self.state;
        let bars = &self.members.bars;
        out.com = physics::centre_of_mass(&st.world, &st.bars, &mut out.axial_spin);
        physics::measure_cables(
            self.members.cables.iter().map(|c| c.nodes),
            &self.position,
            &self.velocity,
            &mut out.measurement,
        );
        out.nodes.copy_from_slice(&self.position);
        out.touch.fill(false);
        physics::sense_touch(
            &st.world,
            st.floor,
            &st.bar_colliders,
            |b| bars[b].ends,
            st.spec.sensing.touch_distance as Real,
            &mut out.touch,
        );
    }

    /// The bottom face (1-based label of `form().faces`) of touch `counts`: Appendix D's rule
    /// on any hull, generalised to facets of more than three nodes (`hull::bottom_face`).
    pub fn bottom_face(&self, counts: &[u32]) -> Option<usize> {
        super::hull::bottom_face(&self.state.form.faces, counts)
    }

    /// Touch counts per node over the last `window` steps of a touch record (one node after
    /// the other, one step after the other, as [`BodyObservation::touch`] is laid out).
    pub fn touch_counts(&self, touch: &[bool], window: usize) -> Vec<u32> {
        crate::sensors::touch_counts(touch, self.state.structure.node_count(), window)
    }

    /// Stores the whole dynamic state.
    pub fn snapshot(&self) -> RobotSnapshot {
        let bytes = bincode::serde::encode_to_vec(&self.state, bincode::config::standard())
            .expect("structure state always encodes");
        RobotSnapshot { bytes }
    }

    /// Rebuilds a robot from a snapshot; stepping it continues bit-identically.
    pub fn restore(snapshot: &RobotSnapshot) -> Result<StructureRobot, StructureRobotError> {
        let (mut state, _): (StructureState, usize) =
            bincode::serde::decode_from_slice(&snapshot.bytes, bincode::config::standard())
                .map_err(|e| StructureRobotError::Snapshot(e.to_string()))?;
        state.spec.validate()?;
        state.structure.validate(&MemberDefaults::of(&state.spec))?;
        check_form(&state.structure, &state.form)?;
        physics::check_handles(&state.world, &state.bars, &state.bar_colliders, state.floor)
            .map_err(StructureRobotError::Snapshot)?;
        if state.u.len() != state.structure.actuators.len()
            || state.bars.len() != state.structure.bars.len()
        {
            return Err(StructureRobotError::Snapshot(
                "its commands or bars do not match its structure".into(),
            ));
        }
        // The pipeline is not part of a snapshot: a fresh one counts statistics again.
        state.world.physics_pipeline.counters.disable();
        let members = Members::resolve(&state.spec, &state.structure, &state.form);
        Ok(StructureRobot::from_state(state, members))
    }
}

/// Refuses a form that is not of this structure (other node or actuator counts, faces that
/// name missing nodes, non-finite coordinates).
fn check_form(structure: &StructureSpec, form: &Form) -> Result<(), StructureRobotError> {
    let n = structure.node_count();
    let bad = |why: String| Err(StructureRobotError::Form(why));
    if form.nodes.len() != n {
        return bad(format!("{} node positions for {n} nodes", form.nodes.len()));
    }
    if !form.nodes.iter().flatten().all(|v| v.is_finite()) {
        return bad("a node position is not finite".into());
    }
    if form.actuator_lengths.len() != structure.actuators.len() {
        return bad(format!(
            "{} actuator lengths for {} actuators",
            form.actuator_lengths.len(),
            structure.actuators.len()
        ));
    }
    if !form
        .actuator_lengths
        .iter()
        .all(|l| l.is_finite() && *l > 0.0)
    {
        return bad("an actuator length is not positive".into());
    }
    if form.faces.is_empty() || form.faces.iter().flatten().any(|&v| v >= n) {
        return bad("its faces are not the structure's nodes".into());
    }
    Ok(())
}

/// The floor's and every bar's collision groups: bars meet the floor, and each other when
/// `bar_collisions` is on.
fn groups(bar_collisions: bool) -> (InteractionGroups, InteractionGroups) {
    let floor = InteractionGroups::new(Group::GROUP_2, Group::GROUP_1, InteractionTestMode::And);
    let filter = if bar_collisions {
        Group::GROUP_1 | Group::GROUP_2
    } else {
        Group::GROUP_2
    };
    let bars = InteractionGroups::new(Group::GROUP_1, filter, InteractionTestMode::And);
    (floor, bars)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::equilibrium::{face_down, passive_equilibrium};
    use crate::topology::{FACES, Face};
    use crate::{Observation, Robot};

    /// The six-bar written as a structure runs on this code path bit for bit as `Robot` does
    /// (contact gating off on both: it changes no bit, but the structure has none): the
    /// members, their defaults, the placement and every force are the same computation.
    #[test]
    fn the_six_bar_as_a_structure_steps_bit_for_bit_as_the_robot() {
        let spec = RobotSpec::default();
        let eq = passive_equilibrium(&spec).unwrap();
        let structure = StructureSpec::six_bar(spec.actuators.nodes);
        let form = Form {
            nodes: eq.nodes.to_vec(),
            cable_lengths: eq.cable_lengths.to_vec(),
            cable_tensions: vec![1.0; 24],
            bar_compressions: vec![1.0; 6],
            actuator_lengths: vec![eq.actuator_length; 2],
            faces: FACES.to_vec(),
            min_stiffness: 1.0,
            residual: 0.0,
            start: 0,
            iterations: 0,
        };
        let face = Face::from_label(7).unwrap();
        let mut robot = Robot::placed(&spec, face, 0.05).unwrap();
        robot.set_contact_gating(false);
        let nodes = face_down(&eq, face);
        let mut body = StructureRobot::build(&spec, &structure, &form, &nodes, 0.05);
        let (mut a, mut b) = (Observation::default(), body.new_observation());
        for t in 0..400 {
            robot.observe(&mut a);
            body.observe(&mut b);
            assert_eq!(
                a.measurement.as_slice(),
                &b.measurement[..],
                "r at step {t}"
            );
            assert_eq!(a.com, b.com, "com at step {t}");
            assert_eq!(&a.nodes[..], &b.nodes[..], "nodes at step {t}");
            assert_eq!(&a.touch[..], &b.touch[..], "touch at step {t}");
            let s = t as f64 * 0.01;
            let u = [
                0.7 + 0.3 * (40.0 * s).sin(),
                0.8 + 0.2 * (45.0 * s + 1.0).sin(),
            ];
            robot.step(u).unwrap();
            body.step(&u).unwrap();
        }
    }
}
