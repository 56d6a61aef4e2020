//! The body a closed loop runs (issue 23): the six-bar's `Robot`, or any structure's
//! `StructureRobot` when the subject's config has a `structure`. [`LiveBody`] puts both behind
//! one interface sized at run time (reservoir channels, nodes, faces), so the closed loop, its
//! drives and its studies are written once. The six-bar's calls are the ones the closed loop
//! made before this interface existed, in the same order, so its bits are unchanged.
//!
//! The Lyapunov exponents perturb either body's bars (`LiveBody::bar_states`,
//! `crate::lyapunov`); early identification watches either body (`crate::body_detector`).

use mfprc_reservoir::EvalConfig;
use mfprc_tensegrity::structure::form_finding::{FormFinding, find_form};
use mfprc_tensegrity::structure::{BodyObservation, MemberDefaults, StructureRobot};
use mfprc_tensegrity::{
    BarState, BodyState, Divergence, Face, NODE_COUNT, Observation, Robot, RobotSnapshot,
    RobotSpec, most_touching,
};

/// The six-bar's hull: 20 faces (`mfprc_tensegrity::Face`).
pub const SIX_BAR_FACES: usize = 20;

/// The size of the body a spec is checked against: its hull faces and nodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BodyBounds {
    /// Face labels are `1..=faces`.
    pub faces: usize,
    /// Nodes (touch sensors, push targets) are `0..nodes`.
    pub nodes: usize,
}

impl BodyBounds {
    /// The largest body a robot file may hold (32 bars: 64 nodes; face labels are bytes),
    /// for checks made before the subject's body is known.
    pub const WIDEST: BodyBounds = BodyBounds {
        faces: u8::MAX as usize,
        nodes: 2 * mfprc_tensegrity::structure::MAX_BARS,
    };

    /// The six-bar: 20 faces, 12 nodes.
    pub const SIX_BAR: BodyBounds = BodyBounds {
        faces: SIX_BAR_FACES,
        nodes: NODE_COUNT,
    };
}

/// A live simulation of the subject's body.
pub(crate) enum LiveBody {
    /// The six-bar.
    SixBar(Box<Robot>),
    /// A structure of a robot file.
    Structure(Box<StructureRobot>),
}

/// One step's sensors, owned: what [`LiveBody::observe`] fills.
pub(crate) enum LiveObservation {
    SixBar(Box<Observation>),
    Structure(BodyObservation),
}

/// What a closed loop's observer sees of one step: the six-bar's observation or a
/// structure's.
#[derive(Clone, Copy, Debug)]
pub enum StepObservation<'a> {
    /// The six-bar's sensors.
    SixBar(&'a Observation),
    /// A structure's sensors.
    Structure(&'a BodyObservation),
}

impl<'a> StepObservation<'a> {
    /// r(t).
    pub fn measurement(self) -> &'a [f64] {
        match self {
            StepObservation::SixBar(o) => &o.measurement.0,
            StepObservation::Structure(o) => &o.measurement,
        }
    }

    /// Per node: touches the floor.
    pub fn touch(self) -> &'a [bool] {
        match self {
            StepObservation::SixBar(o) => &o.touch,
            StepObservation::Structure(o) => &o.touch,
        }
    }

    /// Centre of mass, m.
    pub fn com(self) -> [f64; 3] {
        match self {
            StepObservation::SixBar(o) => o.com,
            StepObservation::Structure(o) => o.com,
        }
    }

    /// Node positions, m.
    pub fn nodes(self) -> &'a [[f64; 3]] {
        match self {
            StepObservation::SixBar(o) => &o.nodes,
            StepObservation::Structure(o) => &o.nodes,
        }
    }
}

impl LiveObservation {
    /// The borrowed view observers get.
    pub(crate) fn view(&self) -> StepObservation<'_> {
        match self {
            LiveObservation::SixBar(o) => StepObservation::SixBar(o),
            LiveObservation::Structure(o) => StepObservation::Structure(o),
        }
    }

    /// The six-bar's observation (early identification and traces read it whole).
    pub(crate) fn six_bar(&self) -> Option<&Observation> {
        match self {
            LiveObservation::SixBar(o) => Some(o),
            LiveObservation::Structure(_) => None,
        }
    }
}

/// Why a body could not be made: the field of the spec to blame and the reason.
pub(crate) type BodyError = (&'static str, String);

impl LiveBody {
    /// The body of a snapshot the subject's config made.
    pub(crate) fn restore(
        config: &EvalConfig,
        snapshot: &RobotSnapshot,
    ) -> Result<LiveBody, String> {
        match &config.structure {
            None => Robot::restore(snapshot)
                .map(|r| LiveBody::SixBar(Box::new(r)))
                .map_err(|e| e.to_string()),
            Some(_) => StructureRobot::restore(snapshot)
                .map(|r| LiveBody::Structure(Box::new(r)))
                .map_err(|e| e.to_string()),
        }
    }

    /// The body at rest on `face`, built with `robot` (the config's robot sections with a
    /// spec's overrides); a structure's form is found again for them.
    pub(crate) fn resting_on(
        config: &EvalConfig,
        robot: &RobotSpec,
        face: u8,
    ) -> Result<LiveBody, BodyError> {
        match &config.structure {
            None => {
                let face = Face::from_label(face).ok_or(("initial.face", "unknown".into()))?;
                Robot::resting_on(robot, face)
                    .map(|r| LiveBody::SixBar(Box::new(r)))
                    .map_err(|e| ("initial.face", format!("no resting state: {e}")))
            }
            Some(structure) => {
                let defaults = MemberDefaults::of(robot);
                let form = find_form(structure, &defaults, &FormFinding::default())
                    .map_err(|e| ("overrides", format!("the structure has no form: {e}")))?;
                let count = form.faces.len();
                if face == 0 || usize::from(face) > count {
                    return Err((
                        "initial.face",
                        format!("must be a face label in 1..={count}, got {face}"),
                    ));
                }
                StructureRobot::resting_on(robot, structure, &form, usize::from(face))
                    .map(|r| LiveBody::Structure(Box::new(r)))
                    .map_err(|e| ("initial.face", format!("no resting state: {e}")))
            }
        }
    }

    /// A fresh observation sized for this body.
    pub(crate) fn new_observation(&self) -> LiveObservation {
        match self {
            LiveBody::SixBar(_) => LiveObservation::SixBar(Box::default()),
            LiveBody::Structure(r) => LiveObservation::Structure(r.new_observation()),
        }
    }

    /// Reads the sensors into `out` (made by [`LiveBody::new_observation`]).
    pub(crate) fn observe(&mut self, out: &mut LiveObservation) {
        match (self, out) {
            (LiveBody::SixBar(r), LiveObservation::SixBar(o)) => r.observe(o),
            (LiveBody::Structure(r), LiveObservation::Structure(o)) => r.observe(o),
            _ => unreachable!("an observation is made by its body"),
        }
    }

    /// One control step with the two motor commands.
    pub(crate) fn step(&mut self, u: [f64; 2]) -> Result<(), Divergence> {
        match self {
            LiveBody::SixBar(r) => r.step(u),
            LiveBody::Structure(r) => r.step(&u),
        }
    }

    pub(crate) fn physics_steps(&self) -> u64 {
        match self {
            LiveBody::SixBar(r) => r.physics_steps(),
            LiveBody::Structure(r) => r.physics_steps(),
        }
    }

    pub(crate) fn snapshot(&self) -> RobotSnapshot {
        match self {
            LiveBody::SixBar(r) => r.snapshot(),
            LiveBody::Structure(r) => r.snapshot(),
        }
    }

    pub(crate) fn set_passive_stiffness(&mut self, k: f64) {
        match self {
            LiveBody::SixBar(r) => r.set_passive_stiffness(k),
            LiveBody::Structure(r) => r.set_passive_stiffness(k),
        }
    }

    pub(crate) fn set_actuator_stiffness(&mut self, k: f64) {
        match self {
            LiveBody::SixBar(r) => r.set_actuator_stiffness(k),
            LiveBody::Structure(r) => r.set_actuator_stiffness(k),
        }
    }

    pub(crate) fn set_gravity(&mut self, g: f64) {
        match self {
            LiveBody::SixBar(r) => r.set_gravity(g),
            LiveBody::Structure(r) => r.set_gravity(g),
        }
    }

    pub(crate) fn set_ground_friction(&mut self, mu: f64) {
        match self {
            LiveBody::SixBar(r) => r.set_ground_friction(mu),
            LiveBody::Structure(r) => r.set_ground_friction(mu),
        }
    }

    /// A scripted push on a node.
    pub(crate) fn apply_node_impulse(
        &mut self,
        node: usize,
        impulse: [f64; 3],
    ) -> Result<(), String> {
        match self {
            LiveBody::SixBar(r) => r
                .apply_node_impulse(node, impulse)
                .map_err(|e| e.to_string()),
            LiveBody::Structure(r) => r
                .apply_node_impulse(node, impulse)
                .map_err(|e| e.to_string()),
        }
    }

    /// The robot sections it was built from.
    pub(crate) fn spec(&self) -> &RobotSpec {
        match self {
            LiveBody::SixBar(r) => r.spec(),
            LiveBody::Structure(r) => r.spec(),
        }
    }

    /// A copy through its own snapshot: it steps on bit for bit as this body would.
    pub(crate) fn copied(&self) -> Result<LiveBody, String> {
        let snapshot = self.snapshot();
        match self {
            LiveBody::SixBar(_) => Robot::restore(&snapshot)
                .map(|r| LiveBody::SixBar(Box::new(r)))
                .map_err(|e| e.to_string()),
            LiveBody::Structure(_) => StructureRobot::restore(&snapshot)
                .map(|r| LiveBody::Structure(Box::new(r)))
                .map_err(|e| e.to_string()),
        }
    }

    /// Every bar's pose and velocities, in bar order (what a Lyapunov copy perturbs).
    pub(crate) fn bar_states(&self) -> Vec<BarState> {
        match self {
            LiveBody::SixBar(r) => r.body_state().bars.to_vec(),
            LiveBody::Structure(r) => r.bar_states(),
        }
    }

    /// Sets every bar's pose and velocities (one per bar, from [`LiveBody::bar_states`]).
    pub(crate) fn set_bar_states(&mut self, bars: &[BarState]) {
        match self {
            LiveBody::SixBar(r) => {
                let bars = bars.try_into().expect("one state per bar of the six-bar");
                r.set_body_state(&BodyState { bars });
            }
            LiveBody::Structure(r) => r.set_bar_states(bars),
        }
    }

    /// The labels of this body's hull faces, for [`FaceTally`].
    pub(crate) fn faces(&self) -> BodyFaces {
        match self {
            LiveBody::SixBar(_) => BodyFaces::SixBar,
            LiveBody::Structure(r) => BodyFaces::Structure(r.form().faces.clone()),
        }
    }

    /// Touch sensors: one per node.
    pub(crate) fn node_count(&self) -> usize {
        match self {
            LiveBody::SixBar(_) => NODE_COUNT,
            LiveBody::Structure(r) => r.structure().node_count(),
        }
    }
}

/// How a body's faces are labelled.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum BodyFaces {
    /// The six-bar's 20 (`Face`).
    SixBar,
    /// A structure's hull triangles, label k the k-th.
    Structure(Vec<[usize; 3]>),
}

impl BodyFaces {
    /// The bottom face of touch `counts`: Appendix D's rule (the six-bar's exactly; a
    /// structure's generalised to facets of more than three nodes, `hull::bottom_face`).
    fn bottom_face(&self, counts: &[u32]) -> Option<u8> {
        match self {
            BodyFaces::SixBar => most_touching(counts)
                .and_then(Face::from_nodes)
                .map(|f| f.label()),
            BodyFaces::Structure(faces) => {
                mfprc_tensegrity::structure::hull::bottom_face(faces, counts)
                    .map(|k| u8::try_from(k).unwrap_or(u8::MAX))
            }
        }
    }
}

/// Touches per node over a window of control steps, and the bottom face they name (the
/// six-bar's `TouchCounter` for any body: the same counts, rates and rule).
#[derive(Clone, Debug)]
pub(crate) struct FaceTally {
    counts: Vec<u32>,
    samples: u32,
    faces: BodyFaces,
}

impl FaceTally {
    /// An empty tally for `body`.
    pub(crate) fn of(body: &LiveBody) -> FaceTally {
        FaceTally {
            counts: vec![0; body.node_count()],
            samples: 0,
            faces: body.faces(),
        }
    }

    /// Adds one step's touch flags.
    pub(crate) fn add(&mut self, touch: &[bool]) {
        for (c, &t) in self.counts.iter_mut().zip(touch) {
            *c += u32::from(t);
        }
        self.samples += 1;
    }

    /// Fraction of samples in which each node touched.
    pub(crate) fn rates(&self) -> Vec<f64> {
        let n = f64::from(self.samples.max(1));
        self.counts.iter().map(|&c| f64::from(c) / n).collect()
    }

    /// Appendix D's bottom face: the face of the three most often touching nodes.
    pub(crate) fn bottom_face(&self) -> Option<u8> {
        self.faces.bottom_face(&self.counts)
    }
}
