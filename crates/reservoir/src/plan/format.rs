//! The plan as data: targets, training segments, closed-loop checks, their overrides and their
//! validation (errors name the field, e.g. `train[2].after`); the genome is in `genome.rs`.

use serde::{Deserialize, Serialize};

use crate::limits::MAX_STEPS;
use crate::phenotype::GeneKind;
use crate::target::{Sinusoid, Target};
use mfprc_tensegrity::RobotSpec;
use mfprc_tensegrity::topology::FACE_COUNT;

/// The plan format version this code reads and writes.
pub const PLAN_VERSION: u32 = 1;
/// Most targets in one plan (each adds a closed-loop classification term per check).
pub const MAX_TARGETS: usize = 16;
/// Most training segments, and most closed-loop checks, in one plan.
pub const MAX_SEGMENTS: usize = 256;
/// Most control steps of all segments and checks together (an evaluation's wall time bound:
/// about 14 hours of one core at today's speed).
pub const MAX_PLAN_STEPS: u64 = 50_000_000;

/// A training plan (module docs of [`crate::plan`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainingPlan {
    /// Format version, [`PLAN_VERSION`].
    pub version: u32,
    /// The K targets, in the order of classes and genes.
    pub targets: Vec<PlanTarget>,
    /// Targets whose first training segment's locomotion makes F1 (default: every target, the
    /// paper's `F1 = dist_A + dist_B`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub locomotion: Option<Vec<String>>,
    /// The open-loop segments whose data train the one readout, in order.
    pub train: Vec<TrainSegment>,
    /// The closed loops run with the trained readout, in order.
    pub closed_loop: Vec<LoopCheck>,
}

/// One Lissajous target: fixed by the plan, or free (its 8 genes come from the genome).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanTarget {
    /// Its name, used by segments, checks and classes.
    pub name: String,
    /// Its parameters when fixed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fixed: Option<TargetGenes>,
}

/// The 8 parameters of one two-channel target, `d_i(t) = a_i sin(omega_i t + phi_i) + b_i`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetGenes {
    /// Amplitudes of channels 1, 2.
    pub a: [f64; 2],
    /// Angular frequencies, rad/s.
    pub omega: [f64; 2],
    /// Phases, rad.
    pub phi: [f64; 2],
    /// Offsets.
    pub b: [f64; 2],
}

impl TargetGenes {
    /// The target signal.
    pub fn target(&self) -> Target {
        let channel = |i: usize| Sinusoid {
            amplitude: self.a[i],
            angular_frequency: self.omega[i],
            phase: self.phi[i],
            offset: self.b[i],
        };
        Target {
            channels: [channel(0), channel(1)],
        }
    }

    pub(super) fn kind(&self, kind: GeneKind) -> [f64; 2] {
        match kind {
            GeneKind::Amplitude => self.a,
            GeneKind::AngularFrequency => self.omega,
            GeneKind::Phase => self.phi,
            GeneKind::Offset => self.b,
        }
    }
}

/// Where a segment or check starts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Start {
    /// At rest on `face` (default: the robot's standard resting face), made with the segment's
    /// robot (its overrides applied before the resting state is found); time starts at 0.
    Rest {
        /// Bottom face label, 1..=20.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        face: Option<u8>,
    },
    /// Where the named earlier training segment ended, its time carrying on.
    After {
        /// The segment's name.
        segment: String,
    },
}

/// Body and environment values of a segment or check that differ from the config's robot.
/// At rest they build the robot; after a segment only the stiffnesses and the command offset
/// can change (on the live robot, as the paper's post-learning sweeps do), and gravity and
/// friction are inherited.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Overrides {
    /// Passive tendon stiffness, N/m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k_pas: Option<f64>,
    /// Actuated tendon stiffness, N/m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k_act: Option<f64>,
    /// Gravity, m/s^2 (9.81 on Earth, 1.62 on the Moon).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity: Option<f64>,
    /// Ground friction coefficient.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<f64>,
    /// A constant added to both motor commands, `u(t) = d(t) + c` while a segment trains and
    /// `u(t) = clip(W r(t - 1)) + c` in a closed loop, while the readout still learns and
    /// outputs `d`: the parameter-aware input channel of the paper's Sec. 5.3, its label
    /// carried by the two actuators' rest lengths `L (u_i + c_i)` instead of a third actuator.
    /// None adds nothing (not even 0.0, so the bits stay). A segment or check continuing
    /// another inherits its offset unless it sets one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub command_offset: Option<[f64; 2]>,
}

/// The largest `|c_i|` of a command offset: the motor commands of the phenotype bounds stay
/// in (0, 2) with it (offsets `b` in 0.4..1.0, amplitudes up to 0.5).
pub const MAX_COMMAND_OFFSET: f64 = 0.4;

/// `u` with the label offset `c` added (module docs of [`Overrides::command_offset`]); none
/// leaves `u` untouched.
pub fn offset_command(u: [f64; 2], c: Option<[f64; 2]>) -> [f64; 2] {
    match c {
        Some(c) => [u[0] + c[0], u[1] + c[1]],
        None => u,
    }
}

impl Overrides {
    /// Whether nothing is overridden.
    pub fn is_empty(&self) -> bool {
        *self == Overrides::default()
    }

    /// `spec` with these values.
    pub fn apply(&self, spec: &RobotSpec) -> RobotSpec {
        let mut spec = spec.clone();
        if let Some(k) = self.k_pas {
            spec.passive.stiffness = k;
        }
        if let Some(k) = self.k_act {
            spec.actuators.stiffness = k;
        }
        if let Some(g) = self.gravity {
            spec.simulation.gravity = g;
        }
        if let Some(f) = self.friction {
            spec.ground.friction = f;
        }
        spec
    }

    /// Checks each value (stiffness and gravity finite and positive, friction finite and not
    /// negative); the error's field is `at.KEY`.
    pub fn validate(&self, at: &str) -> Result<(), PlanError> {
        for (key, value) in self.named() {
            if let Some(x) = value {
                let ok = match key {
                    "k_pas" | "k_act" | "gravity" => x.is_finite() && x > 0.0,
                    _ => x.is_finite() && x >= 0.0,
                };
                if !ok {
                    let need = if key == "friction" { ">= 0" } else { "> 0" };
                    return Err(PlanError::new(
                        format!("{at}.{key}"),
                        format!("must be a finite number {need}, got {x}"),
                    ));
                }
            }
        }
        if let Some(c) = self.command_offset
            && !c.iter().all(|x| x.abs() <= MAX_COMMAND_OFFSET)
        {
            return Err(PlanError::new(
                format!("{at}.command_offset"),
                format!(
                    "must be two finite numbers within -{MAX_COMMAND_OFFSET}..={MAX_COMMAND_OFFSET}, \
                     got [{}, {}]",
                    c[0], c[1]
                ),
            ));
        }
        Ok(())
    }

    fn named(&self) -> [(&'static str, Option<f64>); 4] {
        [
            ("k_pas", self.k_pas),
            ("k_act", self.k_act),
            ("gravity", self.gravity),
            ("friction", self.friction),
        ]
    }
}

/// One open loop whose data train the readout.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainSegment {
    /// Its name (what `after` refers to).
    pub name: String,
    /// The target driving it.
    pub target: String,
    /// Where it starts.
    pub start: Start,
    /// Its body and environment.
    #[serde(default, skip_serializing_if = "Overrides::is_empty")]
    pub overrides: Overrides,
    /// Control steps (default: the config's `open_loop_steps`, T).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steps: Option<usize>,
    /// Leading steps left out of the readout's training data (default 0, the paper's).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub washout: usize,
}

/// One closed loop run with the trained readout.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoopCheck {
    /// Its name.
    pub name: String,
    /// Where it starts (after a segment: from its end state and last reservoir sample).
    pub start: Start,
    /// Its body and environment.
    #[serde(default, skip_serializing_if = "Overrides::is_empty")]
    pub overrides: Overrides,
    /// The target it should reproduce (its error makes F3), or none (only classified).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub expect: Option<String>,
    /// Control steps (default: the config's `closed_loop_steps`, Tc).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steps: Option<usize>,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

/// A plan that cannot be used: the field (`train[2].face`) and what is wrong with it.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("invalid training plan: `{field}` {reason}")]
pub struct PlanError {
    /// Dotted field, with array indices.
    pub field: String,
    /// What is wrong.
    pub reason: String,
}

impl PlanError {
    pub(crate) fn new(field: impl Into<String>, reason: impl Into<String>) -> PlanError {
        PlanError {
            field: field.into(),
            reason: reason.into(),
        }
    }
}

impl TrainingPlan {
    /// The paper's procedure as a plan: free targets A and B, each driven for T steps from the
    /// standard resting state, one readout, each closed loop from its own training end state
    /// expecting its own target. Evaluating it gives [`crate::evaluate`]'s bits.
    pub fn paper() -> TrainingPlan {
        let target = |name: &str| PlanTarget {
            name: name.into(),
            fixed: None,
        };
        let segment = |name: &str| TrainSegment {
            name: name.into(),
            target: name.into(),
            start: Start::Rest { face: None },
            overrides: Overrides::default(),
            steps: None,
            washout: 0,
        };
        let check = |name: &str| LoopCheck {
            name: name.into(),
            start: Start::After {
                segment: name.into(),
            },
            overrides: Overrides::default(),
            expect: Some(name.into()),
            steps: None,
        };
        TrainingPlan {
            version: PLAN_VERSION,
            targets: vec![target("A"), target("B")],
            locomotion: None,
            train: vec![segment("A"), segment("B")],
            closed_loop: vec![check("A"), check("B")],
        }
    }

    /// Position of the target called `name`.
    pub fn target_index(&self, name: &str) -> Option<usize> {
        self.targets.iter().position(|t| t.name == name)
    }

    /// Position of the training segment called `name`.
    pub fn segment_index(&self, name: &str) -> Option<usize> {
        self.train.iter().position(|s| s.name == name)
    }

    /// The command offset training segment `index` runs with: its own, or the one of the
    /// segment it continues (module docs of [`Overrides::command_offset`]).
    pub fn segment_command_offset(&self, index: usize) -> Option<[f64; 2]> {
        let segment = &self.train[index];
        segment
            .overrides
            .command_offset
            .or_else(|| self.inherited_command_offset(&segment.start))
    }

    /// The command offset a start after a segment inherits (none at rest).
    pub fn inherited_command_offset(&self, start: &Start) -> Option<[f64; 2]> {
        match start {
            Start::Rest { .. } => None,
            // Validated plans only continue earlier segments, so this ends.
            Start::After { segment } => self
                .segment_index(segment)
                .and_then(|k| self.segment_command_offset(k)),
        }
    }

    /// The first training segment of each target (what F1 and F2 measure), in target order.
    pub fn first_segments(&self) -> Vec<usize> {
        self.targets
            .iter()
            .map(|t| {
                self.train
                    .iter()
                    .position(|s| s.target == t.name)
                    .expect("a valid plan trains every target")
            })
            .collect()
    }

    /// The targets of F1, as positions (default: all).
    pub fn locomotion_targets(&self) -> Vec<usize> {
        match &self.locomotion {
            None => (0..self.targets.len()).collect(),
            Some(names) => names.iter().filter_map(|n| self.target_index(n)).collect(),
        }
    }

    /// Checks the plan's structure; the error names the field. (Lengths left to the config are
    /// checked with it, by [`TrainingPlan::total_steps`].)
    pub fn validate(&self) -> Result<(), PlanError> {
        if self.version != PLAN_VERSION {
            return Err(PlanError::new(
                "version",
                format!(
                    "is {}; this release reads version {PLAN_VERSION}",
                    self.version
                ),
            ));
        }
        if self.targets.is_empty() {
            return Err(PlanError::new("targets", "needs at least one target"));
        }
        if self.targets.len() > MAX_TARGETS {
            return Err(PlanError::new(
                "targets",
                format!("has {}, at most {MAX_TARGETS}", self.targets.len()),
            ));
        }
        for (k, t) in self.targets.iter().enumerate() {
            check_name(&format!("targets[{k}].name"), &t.name)?;
            if self.targets[..k].iter().any(|o| o.name == t.name) {
                return Err(PlanError::new(
                    format!("targets[{k}].name"),
                    format!("repeats the target name {}", t.name),
                ));
            }
            if let Some(g) = &t.fixed {
                for kind in GeneKind::ALL {
                    for (c, x) in g.kind(kind).iter().enumerate() {
                        if !x.is_finite() {
                            return Err(PlanError::new(
                                format!("targets[{k}].{}[{c}]", kind.symbol()),
                                format!("must be finite, got {x}"),
                            ));
                        }
                    }
                }
            }
        }
        if let Some(names) = &self.locomotion {
            for (i, n) in names.iter().enumerate() {
                if self.target_index(n).is_none() {
                    return Err(PlanError::new(
                        format!("locomotion[{i}]"),
                        format!("names no target: {n}"),
                    ));
                }
            }
        }
        if self.train.is_empty() {
            return Err(PlanError::new("train", "needs at least one segment"));
        }
        for (list, len) in [
            ("train", self.train.len()),
            ("closed_loop", self.closed_loop.len()),
        ] {
            if len > MAX_SEGMENTS {
                return Err(PlanError::new(
                    list,
                    format!("has {len} entries, at most {MAX_SEGMENTS}"),
                ));
            }
        }
        for (i, s) in self.train.iter().enumerate() {
            let at = format!("train[{i}]");
            check_name(&format!("{at}.name"), &s.name)?;
            if self.train[..i].iter().any(|o| o.name == s.name) {
                return Err(PlanError::new(
                    format!("{at}.name"),
                    format!("repeats the segment name {}", s.name),
                ));
            }
            if self.target_index(&s.target).is_none() {
                return Err(PlanError::new(
                    format!("{at}.target"),
                    format!("names no target: {}", s.target),
                ));
            }
            self.check_start(&at, &s.start, &s.overrides, Some(i))?;
            if let Some(steps) = s.steps {
                check_steps(&format!("{at}.steps"), steps)?;
                if s.washout + 2 > steps {
                    return Err(PlanError::new(
                        format!("{at}.washout"),
                        format!(
                            "must leave at least 2 of the {steps} steps, got {}",
                            s.washout
                        ),
                    ));
                }
            }
        }
        for (k, t) in self.targets.iter().enumerate() {
            if !self.train.iter().any(|s| s.target == t.name) {
                return Err(PlanError::new(
                    format!("targets[{k}]"),
                    format!("target {} drives no training segment", t.name),
                ));
            }
        }
        if self.closed_loop.is_empty() {
            return Err(PlanError::new(
                "closed_loop",
                "needs at least one check (F3 is measured there)",
            ));
        }
        for (i, c) in self.closed_loop.iter().enumerate() {
            let at = format!("closed_loop[{i}]");
            check_name(&format!("{at}.name"), &c.name)?;
            if self.closed_loop[..i].iter().any(|o| o.name == c.name) {
                return Err(PlanError::new(
                    format!("{at}.name"),
                    format!("repeats the check name {}", c.name),
                ));
            }
            self.check_start(&at, &c.start, &c.overrides, None)?;
            if let Some(e) = &c.expect
                && self.target_index(e).is_none()
            {
                return Err(PlanError::new(
                    format!("{at}.expect"),
                    format!("names no target: {e}"),
                ));
            }
            if let Some(steps) = c.steps {
                check_steps(&format!("{at}.steps"), steps)?;
            }
        }
        if !self.closed_loop.iter().any(|c| c.expect.is_some()) {
            return Err(PlanError::new(
                "closed_loop",
                "needs a check that expects a target (F3 is its reconstruction error)",
            ));
        }
        Ok(())
    }

    /// `own` is the segment's position when checking a training segment (it may continue only
    /// an earlier one, so segments never form a cycle).
    fn check_start(
        &self,
        at: &str,
        start: &Start,
        overrides: &Overrides,
        own: Option<usize>,
    ) -> Result<(), PlanError> {
        match start {
            Start::Rest { face } => {
                if let Some(f) = face
                    && !(1..=FACE_COUNT as u8).contains(f)
                {
                    return Err(PlanError::new(
                        format!("{at}.face"),
                        format!("must be a face label in 1..={FACE_COUNT}, got {f}"),
                    ));
                }
            }
            Start::After { segment } => {
                let Some(source) = self.segment_index(segment) else {
                    return Err(PlanError::new(
                        format!("{at}.after"),
                        format!("names no training segment: {segment}"),
                    ));
                };
                if let Some(own) = own
                    && source >= own
                {
                    return Err(PlanError::new(
                        format!("{at}.after"),
                        format!(
                            "names segment {segment}, which is not earlier in the plan \
                             (a segment continues an earlier one, so none waits on itself)"
                        ),
                    ));
                }
                for (key, value) in [
                    ("gravity", overrides.gravity),
                    ("friction", overrides.friction),
                ] {
                    if value.is_some() {
                        return Err(PlanError::new(
                            format!("{at}.{key}"),
                            format!(
                                "cannot change on a live robot (this continues segment \
                                 {segment}); start from rest on a face instead"
                            ),
                        ));
                    }
                }
            }
        }
        overrides.validate(at)
    }

    /// Control steps of all segments and checks with the config's defaults; refused over
    /// [`MAX_PLAN_STEPS`] or when a defaulted segment's washout leaves fewer than 2 steps.
    pub fn total_steps(
        &self,
        open_loop_steps: usize,
        closed_loop_steps: usize,
    ) -> Result<u64, PlanError> {
        let mut total = 0u64;
        for (i, s) in self.train.iter().enumerate() {
            let steps = s.steps.unwrap_or(open_loop_steps);
            if s.washout + 2 > steps {
                return Err(PlanError::new(
                    format!("train[{i}].washout"),
                    format!(
                        "must leave at least 2 of the {steps} steps, got {}",
                        s.washout
                    ),
                ));
            }
            total += steps as u64;
        }
        for c in &self.closed_loop {
            total += c.steps.unwrap_or(closed_loop_steps) as u64;
        }
        if total > MAX_PLAN_STEPS {
            return Err(PlanError::new(
                "plan",
                format!("asks for {total} control steps in all, at most {MAX_PLAN_STEPS}"),
            ));
        }
        Ok(total)
    }
}

fn check_name(field: &str, name: &str) -> Result<(), PlanError> {
    let ok = !name.is_empty()
        && name.len() <= 64
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
    if ok {
        Ok(())
    } else {
        Err(PlanError::new(
            field,
            format!(
                "must be 1 to 64 letters, digits, '_', '-' or '.', got {}",
                if name.is_empty() { "nothing" } else { name }
            ),
        ))
    }
}

fn check_steps(field: &str, steps: usize) -> Result<(), PlanError> {
    if (2..=MAX_STEPS).contains(&steps) {
        Ok(())
    } else {
        Err(PlanError::new(
            field,
            format!("must be in 2..={MAX_STEPS}, got {steps}"),
        ))
    }
}
