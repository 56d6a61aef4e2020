//! `Body`: the one live body every procedure runs, whatever the robot file holds. A robot file
//! is the six-bar (its Table 2 sections alone) or any `[structure]`; [`BodyModel`] is that
//! choice made once, when the file is read (a structure's form is found then), and every body
//! is built from a model: resting on a face, or restored from a snapshot. From there on a
//! [`Body`] has one interface for both: one step signature (one command per actuator), one
//! observation ([`BodyObservation`], sized by the body), one face labelling
//! ([`BodyFaces`], the six-bar's own 20 labels or a structure's hull triangles) and the same
//! post-training changes, so nothing above this module asks which robot it is.
//!
//! The six-bar runs on its own `Robot` (contact gating, its fixed-size state, its snapshot
//! bytes); a structure on `StructureRobot`. Both step on `crate::physics`, and the six-bar's
//! calls through a `Body` are the calls its callers made on `Robot`, in the same order, so its
//! bits are unchanged (tested in `tests/body.rs`).

use crate::body_state::{BarState, BodyState};
use crate::divergence::Divergence;
use crate::robot::{Robot, RobotError, RobotSnapshot};
use crate::sensors::{BodyObservation, Observation, most_touching, touch_counts};
use crate::spec::RobotSpec;
use crate::structure::form_finding::{Form, FormError, FormFinding, find_form};
use crate::structure::{MemberDefaults, StructureRobot, StructureRobotError, StructureSpec, hull};
use crate::topology::{BAR_COUNT, CABLES, FACES, Face, FaceKind, MEASUREMENT_DIM, NODE_COUNT};

/// The hull face a structure rests on when nothing else is asked (its standard resting
/// state, where its open loops start); the six-bar's is `robot.resting.face`.
pub const STRUCTURE_RESTING_FACE: u8 = 1;

/// Why a body could not be made.
#[derive(Debug, thiserror::Error)]
pub enum BodyError {
    /// The six-bar could not be built or restored.
    #[error(transparent)]
    SixBar(#[from] RobotError),
    /// The structure could not be built or restored.
    #[error(transparent)]
    Structure(#[from] StructureRobotError),
    /// The structure has no stable prestressed form.
    #[error(transparent)]
    Form(#[from] FormError),
    /// A stored body was made with other robot sections or another structure.
    #[error("was made with another robot than the config's")]
    OtherRobot,
    /// No such face.
    #[error("must be a face label in 1..={count}, got {label}")]
    Face {
        /// The label asked for.
        label: u8,
        /// How many faces the body has.
        count: usize,
    },
}

/// What a robot file's body is: the six-bar, or a structure with the form found for it.
#[derive(Clone, Debug, PartialEq)]
enum Shape {
    SixBar,
    Structure {
        structure: Box<StructureSpec>,
        form: Box<Form>,
    },
}

/// A robot file's body, decided once: its robot sections and its shape (module docs). Every
/// [`Body`] is made from one; two models with the same sections and structure make the same
/// bodies, bit for bit.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyModel {
    spec: RobotSpec,
    shape: Shape,
}

impl BodyModel {
    /// The six-bar with these robot sections.
    pub fn six_bar(spec: &RobotSpec) -> BodyModel {
        BodyModel {
            spec: spec.clone(),
            shape: Shape::SixBar,
        }
    }

    /// The body of a robot file: the six-bar when `structure` is absent, else the structure
    /// with its stable prestressed form (found here, once: `find_form`'s defaults).
    pub fn new(
        spec: &RobotSpec,
        structure: Option<&StructureSpec>,
    ) -> Result<BodyModel, BodyError> {
        match structure {
            None => Ok(BodyModel::six_bar(spec)),
            Some(structure) => {
                let defaults = MemberDefaults::of(spec);
                structure
                    .validate(&defaults)
                    .map_err(StructureRobotError::from)?;
                let form = find_form(structure, &defaults, &FormFinding::default())?;
                Ok(BodyModel::with_form(spec, structure, form))
            }
        }
    }

    /// A structure with a form already found for it (checked when a body is built).
    pub fn with_form(spec: &RobotSpec, structure: &StructureSpec, form: Form) -> BodyModel {
        BodyModel {
            spec: spec.clone(),
            shape: Shape::Structure {
                structure: Box::new(structure.clone()),
                form: Box::new(form),
            },
        }
    }

    /// The model a stored body was made with, and that body, from one of its snapshots and
    /// the robot file it claims: a structure's form is the snapshot's own (nothing is found
    /// again). Refuses a snapshot that another robot file made.
    pub fn restoring(
        spec: &RobotSpec,
        structure: Option<&StructureSpec>,
        snapshot: &RobotSnapshot,
    ) -> Result<(BodyModel, Body), BodyError> {
        let (model, body) = BodyModel::restoring_shape(structure, snapshot)?;
        if model.spec() != spec {
            return Err(BodyError::OtherRobot);
        }
        Ok((model, body))
    }

    /// The model a stored body of a robot file's shape was made with, and that body: the
    /// six-bar's, or `structure`'s with the snapshot's own form. Its robot sections are the
    /// snapshot's own (a training segment's overrides may have changed them), so only the
    /// shape is checked: a six-bar's snapshot for no structure, that structure's otherwise.
    pub fn restoring_shape(
        structure: Option<&StructureSpec>,
        snapshot: &RobotSnapshot,
    ) -> Result<(BodyModel, Body), BodyError> {
        match structure {
            None => {
                let robot = Robot::restore(snapshot)?;
                Ok((BodyModel::six_bar(robot.spec()), Body::of_six_bar(robot)))
            }
            Some(structure) => {
                let robot = StructureRobot::restore(snapshot)?;
                if robot.structure() != structure {
                    return Err(BodyError::OtherRobot);
                }
                let model = BodyModel::with_form(robot.spec(), structure, robot.form().clone());
                Ok((model, Body::of_structure(robot)))
            }
        }
    }

    /// The model of bodies stored by a robot file, without the checks of
    /// [`BodyModel::restoring`] (for snapshots already checked): a structure's form is read
    /// from `snapshot`; the six-bar's needs nothing of it.
    pub fn stored(
        spec: &RobotSpec,
        structure: Option<&StructureSpec>,
        snapshot: &RobotSnapshot,
    ) -> Result<BodyModel, BodyError> {
        match structure {
            None => Ok(BodyModel::six_bar(spec)),
            Some(_) => BodyModel::restoring(spec, structure, snapshot).map(|(model, _)| model),
        }
    }

    /// The robot sections.
    pub fn spec(&self) -> &RobotSpec {
        &self.spec
    }

    /// The structure, when the body is one (the six-bar's topology is `crate::topology`).
    pub fn structure(&self) -> Option<&StructureSpec> {
        match &self.shape {
            Shape::SixBar => None,
            Shape::Structure { structure, .. } => Some(structure),
        }
    }

    /// A structure's form (the six-bar's equilibrium is `passive_equilibrium`).
    pub fn form(&self) -> Option<&Form> {
        match &self.shape {
            Shape::SixBar => None,
            Shape::Structure { form, .. } => Some(form),
        }
    }

    /// The same body with other robot sections (a study's overrides); a structure's form is
    /// found again for them.
    pub fn with_spec(&self, spec: &RobotSpec) -> Result<BodyModel, BodyError> {
        if spec == &self.spec {
            return Ok(self.clone());
        }
        BodyModel::new(spec, self.structure())
    }

    /// How its faces are labelled.
    pub fn faces(&self) -> BodyFaces {
        match &self.shape {
            Shape::SixBar => BodyFaces::SixBar,
            Shape::Structure { form, .. } => BodyFaces::Structure(form.faces.clone()),
        }
    }

    /// Face labels are `1..=face_count()`.
    pub fn face_count(&self) -> usize {
        match &self.shape {
            Shape::SixBar => FACES.len(),
            Shape::Structure { form, .. } => form.faces.len(),
        }
    }

    /// Nodes: touch sensors and push targets are `0..node_count()`.
    pub fn node_count(&self) -> usize {
        match &self.shape {
            Shape::SixBar => NODE_COUNT,
            Shape::Structure { structure, .. } => structure.node_count(),
        }
    }

    /// Bars.
    pub fn bar_count(&self) -> usize {
        match &self.shape {
            Shape::SixBar => BAR_COUNT,
            Shape::Structure { structure, .. } => structure.bars.len(),
        }
    }

    /// Cables: the reservoir measures each one's length and rate.
    pub fn cable_count(&self) -> usize {
        match &self.shape {
            Shape::SixBar => CABLES.len(),
            Shape::Structure { structure, .. } => structure.cables.len(),
        }
    }

    /// Reservoir channels: every cable's length, then every cable's rate.
    pub fn measurement_dim(&self) -> usize {
        2 * self.cable_count()
    }

    /// Motor signals: one per actuator.
    pub fn motor_count(&self) -> usize {
        match &self.shape {
            Shape::SixBar => 2,
            Shape::Structure { structure, .. } => structure.actuators.len(),
        }
    }

    /// The face of the standard resting state: the six-bar's `robot.resting.face`, a
    /// structure's [`STRUCTURE_RESTING_FACE`].
    pub fn resting_face(&self) -> u8 {
        match &self.shape {
            Shape::SixBar => self.spec.resting.face.label(),
            Shape::Structure { .. } => STRUCTURE_RESTING_FACE,
        }
    }

    /// Checks a face label against this body's faces.
    pub fn check_face(&self, label: u8) -> Result<(), BodyError> {
        let count = self.face_count();
        if label == 0 || usize::from(label) > count {
            return Err(BodyError::Face { label, count });
        }
        Ok(())
    }

    /// The standard resting state (on [`BodyModel::resting_face`]), at time 0.
    pub fn resting(&self) -> Result<Body, BodyError> {
        self.resting_on(self.resting_face())
    }

    /// A resting state on face `label` (1-based): placed face down, settled, at time 0.
    pub fn resting_on(&self, label: u8) -> Result<Body, BodyError> {
        self.check_face(label)?;
        let engine = match &self.shape {
            Shape::SixBar => {
                let face = Face::from_label(label).expect("checked against the 20 faces");
                Engine::six_bar(Robot::resting_on(&self.spec, face)?)
            }
            Shape::Structure { structure, form } => Engine::Structure(Box::new(
                StructureRobot::resting_on(&self.spec, structure, form, usize::from(label))?,
            )),
        };
        Ok(Body { engine })
    }

    /// The body a snapshot of one of this model's bodies holds; stepping it continues
    /// bit-identically.
    pub fn restore(&self, snapshot: &RobotSnapshot) -> Result<Body, BodyError> {
        let engine = match &self.shape {
            Shape::SixBar => Engine::six_bar(Robot::restore(snapshot)?),
            Shape::Structure { .. } => {
                Engine::Structure(Box::new(StructureRobot::restore(snapshot)?))
            }
        };
        Ok(Body { engine })
    }

    /// An observation sized for this model's bodies.
    pub fn new_observation(&self) -> BodyObservation {
        BodyObservation::sized(self.measurement_dim(), self.node_count(), self.bar_count())
    }
}

/// How a body's faces are labelled.
#[derive(Clone, Debug, PartialEq)]
pub enum BodyFaces {
    /// The six-bar's 20 (`Face`), in the paper's labels.
    SixBar,
    /// A structure's hull triangles, label k the k-th.
    Structure(Vec<[usize; 3]>),
}

impl BodyFaces {
    /// The bottom face of touch `counts` (one per node): Appendix D's rule, the six-bar's
    /// exactly, a structure's generalised to facets of more than three nodes
    /// (`hull::bottom_face`).
    pub fn bottom_face(&self, counts: &[u32]) -> Option<u8> {
        match self {
            BodyFaces::SixBar => most_touching(counts)
                .and_then(Face::from_nodes)
                .map(|f| f.label()),
            BodyFaces::Structure(faces) => {
                hull::bottom_face(faces, counts).map(|k| u8::try_from(k).unwrap_or(u8::MAX))
            }
        }
    }

    /// The bottom face over the last `window` steps of a touch record (one flag per node,
    /// `nodes` per step, one step after the other): the same counts and rule as a
    /// [`FaceTally`] of those steps.
    pub fn bottom_face_over(&self, touch: &[bool], nodes: usize, window: usize) -> Option<u8> {
        self.bottom_face(&touch_counts(touch, nodes, window))
    }

    /// How many faces there are.
    pub fn count(&self) -> usize {
        match self {
            BodyFaces::SixBar => FACES.len(),
            BodyFaces::Structure(faces) => faces.len(),
        }
    }

    /// The three nodes of face `label` (None: no such face).
    pub fn corners(&self, label: u8) -> Option<[usize; 3]> {
        match self {
            BodyFaces::SixBar => Face::from_label(label).map(Face::nodes),
            BodyFaces::Structure(faces) => faces.get(usize::from(label).checked_sub(1)?).copied(),
        }
    }

    /// Face `label` as a person reads it: the six-bar's with what bounds it (`3 (three
    /// cables)`), a structure's among its hull's with its nodes (`3 of 8 (nodes 0, 2, 4)`).
    pub fn describe(&self, label: u8) -> String {
        match (self, Face::from_label(label)) {
            (BodyFaces::SixBar, Some(face)) => format!(
                "{face} ({})",
                match face.kind() {
                    FaceKind::Cable => "three cables",
                    FaceKind::Virtual => "two cables and a virtual edge",
                }
            ),
            _ => match self.corners(label) {
                Some([a, b, c]) => format!("{label} of {} (nodes {a}, {b}, {c})", self.count()),
                None => format!("{label} (not a face of this body)"),
            },
        }
    }
}

/// Touches per node over a window of control steps, and the bottom face they name (the
/// six-bar's `TouchCounter` for any body: the same counts, rates and rule).
#[derive(Clone, Debug, PartialEq)]
pub struct FaceTally {
    counts: Vec<u32>,
    samples: u32,
    faces: BodyFaces,
}

impl FaceTally {
    /// An empty tally for `body`.
    pub fn of(body: &Body) -> FaceTally {
        FaceTally::new(body.node_count(), body.faces())
    }

    /// An empty tally of `nodes` nodes labelled by `faces`.
    pub fn new(nodes: usize, faces: BodyFaces) -> FaceTally {
        FaceTally {
            counts: vec![0; nodes],
            samples: 0,
            faces,
        }
    }

    /// Adds one step's touch flags.
    pub fn add(&mut self, touch: &[bool]) {
        for (c, &t) in self.counts.iter_mut().zip(touch) {
            *c += u32::from(t);
        }
        self.samples += 1;
    }

    /// Fraction of samples in which each node touched.
    pub fn rates(&self) -> Vec<f64> {
        let n = f64::from(self.samples.max(1));
        self.counts.iter().map(|&c| f64::from(c) / n).collect()
    }

    /// Appendix D's bottom face: the face of the three most often touching nodes.
    pub fn bottom_face(&self) -> Option<u8> {
        self.faces.bottom_face(&self.counts)
    }
}

/// The simulation behind a body.
enum Engine {
    /// The six-bar, with the fixed-size observation its sensors fill.
    SixBar(Box<(Robot, Observation)>),
    /// A structure.
    Structure(Box<StructureRobot>),
}

impl Engine {
    fn six_bar(robot: Robot) -> Engine {
        Engine::SixBar(Box::new((robot, Observation::default())))
    }
}

/// A live simulation of a robot file's body (module docs).
pub struct Body {
    engine: Engine,
}

impl std::fmt::Debug for Body {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.engine {
            Engine::SixBar(b) => b.0.fmt(f),
            Engine::Structure(r) => r.fmt(f),
        }
    }
}

impl Body {
    /// The six-bar's robot as a body.
    pub fn of_six_bar(robot: Robot) -> Body {
        Body {
            engine: Engine::six_bar(robot),
        }
    }

    /// A structure's robot as a body.
    pub fn of_structure(robot: StructureRobot) -> Body {
        Body {
            engine: Engine::Structure(Box::new(robot)),
        }
    }

    /// An observation sized for this body, to pass to [`Body::observe`].
    pub fn new_observation(&self) -> BodyObservation {
        BodyObservation::sized(self.measurement_dim(), self.node_count(), self.bar_count())
    }

    /// Reads the sensors at the current state into `out` (made by [`Body::new_observation`];
    /// allocation-free).
    pub fn observe(&mut self, out: &mut BodyObservation) {
        match &mut self.engine {
            Engine::SixBar(b) => {
                let (robot, scratch) = &mut **b;
                robot.observe(scratch);
                out.copy_six_bar(scratch);
            }
            Engine::Structure(r) => r.observe(out),
        }
    }

    /// One control step with one command per actuator.
    ///
    /// After an error the body is in an unusable state and must be dropped.
    ///
    /// # Panics
    /// When `u` is not one command per actuator.
    pub fn step(&mut self, u: &[f64]) -> Result<(), Divergence> {
        match &mut self.engine {
            Engine::SixBar(b) => {
                let u: [f64; 2] = u.try_into().expect("one command per actuator");
                b.0.step(u)
            }
            Engine::Structure(r) => r.step(u),
        }
    }

    /// Physics steps taken since the resting state.
    pub fn physics_steps(&self) -> u64 {
        match &self.engine {
            Engine::SixBar(b) => b.0.physics_steps(),
            Engine::Structure(r) => r.physics_steps(),
        }
    }

    /// Control steps taken since the resting state.
    pub fn control_step(&self) -> u64 {
        match &self.engine {
            Engine::SixBar(b) => b.0.control_step(),
            Engine::Structure(r) => r.control_step(),
        }
    }

    /// Stores the whole dynamic state (the six-bar's snapshot bytes are `Robot`'s).
    pub fn snapshot(&self) -> RobotSnapshot {
        match &self.engine {
            Engine::SixBar(b) => b.0.snapshot(),
            Engine::Structure(r) => r.snapshot(),
        }
    }

    /// A copy through its own snapshot: it steps on bit for bit as this body would.
    pub fn copied(&self) -> Result<Body, BodyError> {
        let snapshot = self.snapshot();
        let engine = match &self.engine {
            Engine::SixBar(_) => Engine::six_bar(Robot::restore(&snapshot)?),
            Engine::Structure(_) => {
                Engine::Structure(Box::new(StructureRobot::restore(&snapshot)?))
            }
        };
        Ok(Body { engine })
    }

    /// Sets every passive cable's stiffness, N/m.
    pub fn set_passive_stiffness(&mut self, k: f64) {
        match &mut self.engine {
            Engine::SixBar(b) => b.0.set_passive_stiffness(k),
            Engine::Structure(r) => r.set_passive_stiffness(k),
        }
    }

    /// Sets every actuator's stiffness, N/m.
    pub fn set_actuator_stiffness(&mut self, k: f64) {
        match &mut self.engine {
            Engine::SixBar(b) => b.0.set_actuator_stiffness(k),
            Engine::Structure(r) => r.set_actuator_stiffness(k),
        }
    }

    /// Sets gravity, m/s^2.
    pub fn set_gravity(&mut self, g: f64) {
        match &mut self.engine {
            Engine::SixBar(b) => b.0.set_gravity(g),
            Engine::Structure(r) => r.set_gravity(g),
        }
    }

    /// Sets the ground's friction coefficient.
    pub fn set_ground_friction(&mut self, mu: f64) {
        match &mut self.engine {
            Engine::SixBar(b) => b.0.set_ground_friction(mu),
            Engine::Structure(r) => r.set_ground_friction(mu),
        }
    }

    /// A scripted push on a node, N s.
    pub fn apply_node_impulse(&mut self, node: usize, impulse: [f64; 3]) -> Result<(), BodyError> {
        match &mut self.engine {
            Engine::SixBar(b) => Ok(b.0.apply_node_impulse(node, impulse)?),
            Engine::Structure(r) => Ok(r.apply_node_impulse(node, impulse)?),
        }
    }

    /// The robot sections it was built from.
    pub fn spec(&self) -> &RobotSpec {
        match &self.engine {
            Engine::SixBar(b) => b.0.spec(),
            Engine::Structure(r) => r.spec(),
        }
    }

    /// Every bar's pose and velocities, in bar order (exact copies of rapier's f32 numbers:
    /// what a Lyapunov copy perturbs).
    pub fn bar_states(&self) -> Vec<BarState> {
        match &self.engine {
            Engine::SixBar(b) => b.0.body_state().bars.to_vec(),
            Engine::Structure(r) => r.bar_states(),
        }
    }

    /// Sets every bar's pose and velocities (one per bar, from [`Body::bar_states`]), as a
    /// teleport; setting the state the body has changes nothing.
    ///
    /// # Panics
    /// When `bars` is not one state per bar.
    pub fn set_bar_states(&mut self, bars: &[BarState]) {
        match &mut self.engine {
            Engine::SixBar(b) => {
                let bars = bars.try_into().expect("one state per bar of the six-bar");
                b.0.set_body_state(&BodyState { bars });
            }
            Engine::Structure(r) => r.set_bar_states(bars),
        }
    }

    /// How its faces are labelled.
    pub fn faces(&self) -> BodyFaces {
        match &self.engine {
            Engine::SixBar(_) => BodyFaces::SixBar,
            Engine::Structure(r) => BodyFaces::Structure(r.form().faces.clone()),
        }
    }

    /// Nodes (touch sensors).
    pub fn node_count(&self) -> usize {
        match &self.engine {
            Engine::SixBar(_) => NODE_COUNT,
            Engine::Structure(r) => r.structure().node_count(),
        }
    }

    /// Bars.
    pub fn bar_count(&self) -> usize {
        match &self.engine {
            Engine::SixBar(_) => BAR_COUNT,
            Engine::Structure(r) => r.structure().bars.len(),
        }
    }

    /// Reservoir channels.
    pub fn measurement_dim(&self) -> usize {
        match &self.engine {
            Engine::SixBar(_) => MEASUREMENT_DIM,
            Engine::Structure(r) => r.measurement_dim(),
        }
    }

    /// Motor signals: one per actuator.
    pub fn motor_count(&self) -> usize {
        match &self.engine {
            Engine::SixBar(_) => 2,
            Engine::Structure(r) => r.motor_count(),
        }
    }

    /// The motor command currently held.
    pub fn command(&self) -> Vec<f64> {
        match &self.engine {
            Engine::SixBar(b) => b.0.command().to_vec(),
            Engine::Structure(r) => r.command().to_vec(),
        }
    }

    /// The six-bar's robot, when this body is the six-bar (its own diagnostics: energies,
    /// bar-bar contacts).
    pub fn as_six_bar(&self) -> Option<&Robot> {
        match &self.engine {
            Engine::SixBar(b) => Some(&b.0),
            Engine::Structure(_) => None,
        }
    }
}
