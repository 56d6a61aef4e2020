//! A trained system ("subject"): a phenotype and its evaluation config, the readout `W`
//! trained on its two open loops, the open-loop end states `s_A^I`, `s_B^I` and their last
//! reservoir samples. Made once by [`Subject::train`], then carried by every closed-loop job
//! as bytes ([`Subject::encode`]) and named by the SHA-256 of those bytes ([`SubjectId`]).
//!
//! A subject of a training plan ([`Subject::train_plan`]) also carries the plan's K targets and
//! every segment's end (`crate::subject_plan`).
//!
//! The encoding is versioned ([`SUBJECT_FORMAT`], and [`PLAN_SUBJECT_FORMAT`] for a plan's
//! subject); decoding checks everything a closed loop relies on (config, phenotype, finite
//! weights, restorable snapshots), so a corrupt or foreign file is refused with a message
//! instead of failing later on a worker.

use mfprc_reservoir::{
    EvalConfig, EvalFailure, EvalObserver, Evaluator, GENE_COUNT, Phenotype, Readout, Target,
};
use mfprc_tensegrity::{BodyError, BodyModel, RobotSnapshot};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::subject_plan::{PlanSubjectWire, SegmentWire, SubjectPlan, decode_plan};

/// Version of [`Subject::encode`]'s format for a phenotype's subject; a decoder refuses any
/// other but [`PLAN_SUBJECT_FORMAT`].
pub const SUBJECT_FORMAT: u32 = 1;

/// The format of a training plan's subject.
pub const PLAN_SUBJECT_FORMAT: u32 = 2;

/// Largest encoded subject accepted (two snapshots are about 30 KB).
pub const MAX_SUBJECT_BYTES: usize = 4 << 20;

/// The decoding configuration: `standard()` (what encodes) with a limit on the bytes a decode
/// may claim for byte strings and strings, so a length field that claims more than the input
/// holds is refused before anything is allocated for it (fuzzing found a 4 GiB allocation
/// from one forged length). Within an input of at most [`MAX_SUBJECT_BYTES`], no valid subject
/// claims more than the input's length.
fn bincode_limited() -> impl bincode::config::Config {
    bincode::config::standard().with_limit::<{ 2 * MAX_SUBJECT_BYTES }>()
}

/// A trained MF-PRC system (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Subject {
    /// Where it came from, for people (`table2`, `evolve-out:17`, a file name).
    pub source: String,
    /// The targets `d_A`, `d_B`.
    pub phenotype: Phenotype,
    /// The procedure it was trained with (robot, `T`, ridge, classifier, `max_output`).
    pub config: EvalConfig,
    /// The trained readout `W`.
    pub readout: Readout,
    /// `s_A^I`, `s_B^I`.
    pub initial_states: [RobotSnapshot; 2],
    /// `r_A(T - 1)`, `r_B(T - 1)`: the first closed-loop commands are `W` times these (48
    /// channels for the six-bar, two per cable for a structure).
    pub last_samples: [Vec<f64>; 2],
    /// Bottom face over the final 1000 open-loop steps of A and B.
    pub initial_bottom_faces: [Option<u8>; 2],
    /// Teacher-forced one-step NRMSE per channel on the A and B training data.
    pub teacher_forced_nrmse: [[f64; 2]; 2],
    /// A training plan's targets and segment ends (its plan is `config.plan`); None for the
    /// paper's procedure.
    pub plan: Option<SubjectPlan>,
}

/// SHA-256 of a subject's encoding: its content address.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct SubjectId(pub [u8; 32]);

impl SubjectId {
    /// The id of encoded bytes.
    pub fn of(bytes: &[u8]) -> SubjectId {
        SubjectId(Sha256::digest(bytes).into())
    }

    /// 64 lowercase hex digits.
    pub fn to_hex(&self) -> String {
        self.0.iter().map(|b| format!("{b:02x}")).collect()
    }

    /// Parses [`SubjectId::to_hex`]'s form.
    pub fn from_hex(text: &str) -> Option<SubjectId> {
        let text = text.trim();
        if text.len() != 64 || !text.is_ascii() {
            return None;
        }
        let mut out = [0u8; 32];
        for (i, b) in out.iter_mut().enumerate() {
            *b = u8::from_str_radix(&text[2 * i..2 * i + 2], 16).ok()?;
        }
        Some(SubjectId(out))
    }
}

impl std::fmt::Debug for SubjectId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "SubjectId({})", &self.to_hex()[..16])
    }
}

impl std::fmt::Display for SubjectId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.to_hex())
    }
}

/// Why a subject cannot be made or read.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SubjectError {
    /// Training failed (invalid phenotype or config, diverged open loop, failed fit).
    #[error("training failed: {0}")]
    Training(String),
    /// The bytes are not a subject of this format.
    #[error("not a subject: {0}")]
    Decode(String),
    /// The bytes decode but a part is unusable; `field` names it.
    #[error("subject `{field}` {reason}")]
    Invalid {
        /// The part.
        field: &'static str,
        /// What is wrong.
        reason: String,
    },
}

/// The stored form: plain types only (bincode cannot read serde's tagged enums, so the
/// config travels as its JSON, which round-trips floats exactly).
#[derive(Serialize, Deserialize)]
struct SubjectWire {
    format: u32,
    source: String,
    genes: [f64; GENE_COUNT],
    config_json: String,
    weights: Vec<f64>,
    bias: [f64; 2],
    initial_states: [Vec<u8>; 2],
    last_samples: [Vec<f64>; 2],
    initial_bottom_faces: [Option<u8>; 2],
    teacher_forced_nrmse: [[f64; 2]; 2],
}

impl Subject {
    /// Runs stages 1-2 of the procedure ([`Evaluator::train`]): the same `W` bits as
    /// `evaluate` computes for the same inputs, and states from which a closed loop continues
    /// exactly like `evaluate`'s.
    pub fn train(
        source: impl Into<String>,
        phenotype: &Phenotype,
        config: &EvalConfig,
        evaluator: &mut Evaluator,
        observer: &mut dyn EvalObserver,
    ) -> Result<Subject, SubjectError> {
        let training = evaluator
            .train(phenotype, config, observer)
            .map_err(|f| SubjectError::Training(describe_failure(&f)))?;
        Ok(Subject {
            source: source.into(),
            phenotype: *phenotype,
            config: config.clone(),
            readout: training.readout.readout,
            initial_states: training.final_states,
            last_samples: training.last_samples,
            initial_bottom_faces: training.final_bottom_faces,
            teacher_forced_nrmse: training.readout.teacher_forced_nrmse,
            plan: None,
        })
    }

    /// Trains `config.plan` with the free targets' `genes` (`Evaluator::train_plan`: the
    /// readout bits its evaluation fits, and every segment's end). The phenotype and
    /// `s_A^I`, `s_B^I` are those of the first two targets (`crate::subject_plan`).
    pub fn train_plan(
        source: impl Into<String>,
        genes: &[f64],
        config: &EvalConfig,
        evaluator: &mut Evaluator,
    ) -> Result<Subject, SubjectError> {
        let plan = config
            .plan
            .as_ref()
            .ok_or_else(|| SubjectError::Training("the config has no training plan".into()))?;
        let training = evaluator
            .train_plan(plan, genes, config, &mut ())
            .map_err(|f| SubjectError::Training(f.to_string()))?;
        let part = SubjectPlan::of(genes, &training);
        Ok(Subject::of_plan(
            source.into(),
            config.clone(),
            training.readout.readout,
            part,
            std::array::from_fn(|k| {
                let i = SubjectPlan::trained_segments(plan)[k];
                training.segments[i]
                    .teacher_forced_nrmse
                    .unwrap_or([f64::NAN; 2])
            }),
        ))
    }

    /// A plan's subject from its parts (the phenotype and trained states derived).
    fn of_plan(
        source: String,
        config: EvalConfig,
        readout: Readout,
        part: SubjectPlan,
        teacher_forced_nrmse: [[f64; 2]; 2],
    ) -> Subject {
        let plan = config.plan.as_ref().expect("a plan's config");
        let ends = SubjectPlan::trained_segments(plan).map(|i| &part.segments[i]);
        Subject {
            source,
            phenotype: part.phenotype(),
            readout,
            initial_states: ends.map(|e| e.state.clone()),
            last_samples: ends.map(|e| e.last_sample.to_vec()),
            initial_bottom_faces: ends.map(|e| e.bottom_face),
            teacher_forced_nrmse,
            plan: Some(part),
            config,
        }
    }

    /// The names of the targets closed loops are classified against: a plan's K, in plan
    /// order, else `A`, `B`. (A subject has a plan part exactly when its config has a plan:
    /// `Subject::train` refuses a plan and decoding checks it.)
    pub fn target_names(&self) -> Vec<String> {
        match &self.config.plan {
            Some(plan) => plan.targets.iter().map(|t| t.name.clone()).collect(),
            None => vec!["A".into(), "B".into()],
        }
    }

    /// The targets closed loops are classified against, in [`Subject::target_names`]'s order:
    /// a plan's K, else the phenotype's d_A, d_B.
    pub fn targets(&self) -> Vec<Target> {
        match &self.plan {
            Some(part) => part.targets.clone(),
            None => Target::pair(&self.phenotype).to_vec(),
        }
    }

    /// The versioned binary form; deterministic (the same subject gives the same bytes).
    pub fn encode(&self) -> Vec<u8> {
        if let Some(part) = &self.plan {
            let wire = PlanSubjectWire {
                format: PLAN_SUBJECT_FORMAT,
                source: self.source.clone(),
                genes: part.genes.clone(),
                config_json: serde_json::to_string(&self.config).expect("a config serialises"),
                weights: self.readout.weights.iter().flatten().copied().collect(),
                bias: self.readout.bias,
                segments: part.segments.iter().map(SegmentWire::of).collect(),
                teacher_forced_nrmse: self.teacher_forced_nrmse,
            };
            return bincode::serde::encode_to_vec(&wire, bincode::config::standard())
                .expect("a subject encodes");
        }
        let wire = SubjectWire {
            format: SUBJECT_FORMAT,
            source: self.source.clone(),
            genes: self.phenotype.to_genes(),
            config_json: serde_json::to_string(&self.config).expect("a config serialises"),
            weights: self.readout.weights.iter().flatten().copied().collect(),
            bias: self.readout.bias,
            initial_states: self.initial_states.clone().map(|s| s.bytes),
            last_samples: self.last_samples.clone(),
            initial_bottom_faces: self.initial_bottom_faces,
            teacher_forced_nrmse: self.teacher_forced_nrmse,
        };
        bincode::serde::encode_to_vec(&wire, bincode::config::standard())
            .expect("a subject encodes")
    }

    /// Reads [`Subject::encode`]'s bytes and checks every part.
    pub fn decode(bytes: &[u8]) -> Result<Subject, SubjectError> {
        if bytes.len() > MAX_SUBJECT_BYTES {
            return Err(SubjectError::Decode(format!(
                "{} bytes, more than the {MAX_SUBJECT_BYTES} a subject may have",
                bytes.len()
            )));
        }
        // Both formats begin with their number.
        let (format, _): (u32, usize) = bincode::serde::decode_from_slice(bytes, bincode_limited())
            .map_err(|e| SubjectError::Decode(e.to_string()))?;
        if format == PLAN_SUBJECT_FORMAT {
            return Subject::decode_plan(bytes);
        }
        // Bytes that are no subject at all fail here, before their first number is taken
        // for a format.
        let (wire, used): (SubjectWire, usize) =
            bincode::serde::decode_from_slice(bytes, bincode_limited())
                .map_err(|e| SubjectError::Decode(e.to_string()))?;
        if format != SUBJECT_FORMAT {
            return Err(SubjectError::Invalid {
                field: "format",
                reason: format!(
                    "is {format}, this build reads {SUBJECT_FORMAT} and {PLAN_SUBJECT_FORMAT}"
                ),
            });
        }
        if used != bytes.len() {
            return Err(SubjectError::Decode(format!(
                "{} trailing bytes",
                bytes.len() - used
            )));
        }
        let invalid = |field, reason: String| SubjectError::Invalid { field, reason };
        let config = decode_config(&wire.config_json)?;
        if config.plan.is_some() {
            return Err(invalid(
                "config",
                format!(
                    "has a training plan, which a format {SUBJECT_FORMAT} subject cannot carry"
                ),
            ));
        }
        let phenotype = Phenotype::from_genes(&wire.genes);
        phenotype
            .validate(&config.bounds)
            .map_err(|e| invalid("phenotype", e.to_string()))?;
        let initial_states = wire.initial_states.map(|bytes| RobotSnapshot { bytes });
        let shape = BodyShape::of(&config, &initial_states)?;
        let readout = decode_readout(&wire.weights, wire.bias, shape.dim)?;
        let [a, b] = wire.last_samples;
        let last_samples = [a, b];
        for s in &last_samples {
            if s.len() != shape.dim || !s.iter().all(|x| x.is_finite()) {
                return Err(invalid(
                    "last_samples",
                    format!("needs {} finite values per target", shape.dim),
                ));
            }
        }
        if let Some(face) = wire
            .initial_bottom_faces
            .iter()
            .flatten()
            .find(|f| *f == &0 || usize::from(**f) > shape.faces)
        {
            return Err(invalid(
                "initial_bottom_faces",
                format!("face {face} is not in 1..={}", shape.faces),
            ));
        }
        Ok(Subject {
            source: wire.source,
            phenotype,
            config,
            readout,
            initial_states,
            last_samples,
            initial_bottom_faces: wire.initial_bottom_faces,
            teacher_forced_nrmse: wire.teacher_forced_nrmse,
            plan: None,
        })
    }

    /// [`Subject::decode`] of format 2: a plan's subject.
    fn decode_plan(bytes: &[u8]) -> Result<Subject, SubjectError> {
        let (wire, used): (PlanSubjectWire, usize) =
            bincode::serde::decode_from_slice(bytes, bincode_limited())
                .map_err(|e| SubjectError::Decode(e.to_string()))?;
        if used != bytes.len() {
            return Err(SubjectError::Decode(format!(
                "{} trailing bytes",
                bytes.len() - used
            )));
        }
        let config = decode_config(&wire.config_json)?;
        let (part, dim) = decode_plan(wire.genes, &config, wire.segments)
            .map_err(|(field, reason)| SubjectError::Invalid { field, reason })?;
        let readout = decode_readout(&wire.weights, wire.bias, dim)?;
        Ok(Subject::of_plan(
            wire.source,
            config,
            readout,
            part,
            wire.teacher_forced_nrmse,
        ))
    }

    /// The resting face of its rest and drive starts by default: its body's standard resting
    /// face (the six-bar's `robot.resting.face`, a structure's face 1, where it trained).
    pub fn resting_face(&self) -> u8 {
        match self.body_model() {
            Ok(model) => model.resting_face(),
            Err(_) => self.config.robot.resting.face.label(),
        }
    }

    /// The body its closed loops run: its config's robot file, a structure's form read from
    /// its trained state `s_A^I` (decoding checked it was made by that robot file).
    pub fn body_model(&self) -> Result<BodyModel, BodyError> {
        BodyModel::stored(
            &self.config.robot,
            self.config.structure.as_ref(),
            &self.initial_states[0],
        )
    }

    /// Its body's hull faces and touch sensors (nodes): 20 and 12 for the six-bar, a
    /// structure's read from its trained state.
    pub fn faces_and_nodes(&self) -> (usize, usize) {
        let bounds = self.bounds();
        (bounds.faces, bounds.nodes)
    }

    /// Its body's size, what its studies and closed loops are checked against (nothing, for
    /// a subject built by hand whose states its robot file did not make).
    pub fn bounds(&self) -> crate::body::BodyBounds {
        match self.body_model() {
            Ok(model) => crate::body::BodyBounds::of(&model),
            Err(_) => crate::body::BodyBounds { faces: 0, nodes: 0 },
        }
    }

    /// The content address of this subject's encoding.
    pub fn id(&self) -> SubjectId {
        SubjectId::of(&self.encode())
    }
}

/// What a subject's body is, read from its config and trained states.
struct BodyShape {
    /// Reservoir channels.
    dim: usize,
    /// Hull faces.
    faces: usize,
}

impl BodyShape {
    /// Restores both states (refusing any the config's robot did not make).
    fn of(config: &EvalConfig, states: &[RobotSnapshot; 2]) -> Result<BodyShape, SubjectError> {
        let invalid = |reason: String| SubjectError::Invalid {
            field: "initial_states",
            reason,
        };
        let mut shape = None;
        for state in states {
            let (model, _) = BodyModel::restoring(&config.robot, config.structure.as_ref(), state)
                .map_err(|e| invalid(e.to_string()))?;
            shape = Some(BodyShape {
                dim: model.measurement_dim(),
                faces: model.face_count(),
            });
        }
        Ok(shape.expect("two states"))
    }
}

/// The stored config, checked.
fn decode_config(json: &str) -> Result<EvalConfig, SubjectError> {
    let invalid = |reason: String| SubjectError::Invalid {
        field: "config",
        reason,
    };
    let config: EvalConfig = serde_json::from_str(json).map_err(|e| invalid(e.to_string()))?;
    config.validate().map_err(|e| invalid(e.to_string()))?;
    Ok(config)
}

/// The stored readout of `dim` channels, checked.
fn decode_readout(weights: &[f64], bias: [f64; 2], dim: usize) -> Result<Readout, SubjectError> {
    let invalid = |reason: String| SubjectError::Invalid {
        field: "readout",
        reason,
    };
    if weights.len() != 2 * dim {
        return Err(invalid(format!(
            "has {} weights, expected {}",
            weights.len(),
            2 * dim
        )));
    }
    if !weights.iter().chain(&bias).all(|w| w.is_finite()) {
        return Err(invalid("has non-finite weights".into()));
    }
    let mut readout = Readout::zeros_of(dim);
    for (c, row) in readout.weights.iter_mut().enumerate() {
        row.copy_from_slice(&weights[c * dim..(c + 1) * dim]);
    }
    readout.bias = bias;
    Ok(readout)
}

/// A one-line description of an evaluation failure for people.
pub fn describe_failure(failure: &EvalFailure) -> String {
    match failure {
        EvalFailure::InvalidConfig { message }
        | EvalFailure::InvalidPhenotype { message }
        | EvalFailure::Resting { message }
        | EvalFailure::Readout { message } => message.clone(),
        EvalFailure::OpenLoopDiverged { target, divergence } => {
            format!("open loop {target} diverged: {divergence}")
        }
        EvalFailure::ClosedLoopDiverged {
            target,
            step,
            reason,
        } => format!("closed loop {target} diverged at step {step}: {reason}"),
        EvalFailure::Metric { what, message } => format!("{what}: {message}"),
    }
}
