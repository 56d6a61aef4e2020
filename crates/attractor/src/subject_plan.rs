//! The part of a subject that a training plan adds ([`SubjectPlan`]: the plan's K targets, its
//! free genes and where each training segment ended), and its stored form (format 2 of
//! `Subject::encode`, written only for a plan's subject, so a phenotype's subject keeps the
//! bytes and the id it has always had).
//!
//! A plan's subject is still a [`crate::Subject`]: its `phenotype` is the plan's first two
//! targets (`d_A` the first, `d_B` the second, or the first again when K = 1), so the paper's
//! drives `u_{p,q}` interpolate between them, and its `s_A^I`, `s_B^I` are the ends of their
//! first training segments. The closed loops of its studies are classified among all K targets.

use mfprc_reservoir::plan::{PlanSegmentEnd, PlanTraining, TrainingPlan};
use mfprc_reservoir::{EvalConfig, Phenotype, Target};
use mfprc_tensegrity::{BodyModel, RobotSnapshot};
use serde::{Deserialize, Serialize};

/// What a plan adds to a subject (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct SubjectPlan {
    /// The free targets' genes it was trained with (the plan's genome).
    pub genes: Vec<f64>,
    /// The K targets, in plan order.
    pub targets: Vec<Target>,
    /// Where each training segment ended, in plan order.
    pub segments: Vec<PlanSegmentEnd>,
}

impl SubjectPlan {
    /// The plan part of a trained plan.
    pub fn of(genes: &[f64], training: &PlanTraining) -> SubjectPlan {
        SubjectPlan {
            genes: genes.to_vec(),
            targets: training.targets.clone(),
            segments: training.ends.clone(),
        }
    }

    /// The positions of the segments that stand for `s_A^I` and `s_B^I`: the first segments
    /// of the first two targets (the first target's twice when K = 1).
    pub fn trained_segments(plan: &TrainingPlan) -> [usize; 2] {
        let firsts = plan.first_segments();
        [firsts[0], firsts[1.min(firsts.len() - 1)]]
    }

    /// The phenotype made of the first two targets (module docs).
    pub fn phenotype(&self) -> Phenotype {
        let a = &self.targets[0];
        let b = &self.targets[1.min(self.targets.len() - 1)];
        let pick = |f: fn(&mfprc_reservoir::Sinusoid) -> f64| {
            [
                f(&a.channels[0]),
                f(&a.channels[1]),
                f(&b.channels[0]),
                f(&b.channels[1]),
            ]
        };
        Phenotype {
            a: pick(|s| s.amplitude),
            omega: pick(|s| s.angular_frequency),
            phi: pick(|s| s.phase),
            b: pick(|s| s.offset),
        }
    }
}

/// One segment end as stored (its name and target are the plan's, in the same bytes).
#[derive(Serialize, Deserialize)]
pub(crate) struct SegmentWire {
    state: Vec<u8>,
    last_sample: Vec<f64>,
    step: u64,
    bottom_face: Option<u8>,
}

impl SegmentWire {
    pub(crate) fn of(end: &PlanSegmentEnd) -> SegmentWire {
        SegmentWire {
            state: end.state.bytes.clone(),
            last_sample: end.last_sample.to_vec(),
            step: end.step,
            bottom_face: end.bottom_face,
        }
    }
}

/// Format 2: a plan's subject. The config (with its plan) travels as JSON like format 1's;
/// `s_A^I`, `s_B^I` and the phenotype are not stored twice but derived from the segments.
#[derive(Serialize, Deserialize)]
pub(crate) struct PlanSubjectWire {
    pub(crate) format: u32,
    pub(crate) source: String,
    pub(crate) genes: Vec<f64>,
    pub(crate) config_json: String,
    pub(crate) weights: Vec<f64>,
    pub(crate) bias: [f64; 2],
    pub(crate) segments: Vec<SegmentWire>,
    pub(crate) teacher_forced_nrmse: [[f64; 2]; 2],
}

/// The plan part of stored segments, each checked against the config's body, and that body's
/// reservoir dimension; `Err((field, reason))`.
pub(crate) fn decode_plan(
    genes: Vec<f64>,
    config: &EvalConfig,
    segments: Vec<SegmentWire>,
) -> Result<(SubjectPlan, usize), (&'static str, String)> {
    let Some(plan) = &config.plan else {
        return Err(("config", "has no training plan".into()));
    };
    let targets = plan
        .targets_for(&genes, &config.bounds)
        .map_err(|e| ("genes", e.to_string()))?;
    if segments.len() != plan.train.len() {
        return Err((
            "segments",
            format!(
                "holds {} segment ends, the plan has {} segments",
                segments.len(),
                plan.train.len()
            ),
        ));
    }
    let mut ends = Vec::with_capacity(segments.len());
    let mut dim = 0;
    for (wire, segment) in segments.into_iter().zip(&plan.train) {
        let name = &segment.name;
        let state = RobotSnapshot { bytes: wire.state };
        // A segment's robot sections may be its overrides; its shape is the config's.
        let (model, _) = BodyModel::restoring_shape(config.structure.as_ref(), &state)
            .map_err(|e| ("segments", format!("{name}: {e}")))?;
        dim = model.measurement_dim();
        if wire.last_sample.len() != dim || !wire.last_sample.iter().all(|x| x.is_finite()) {
            return Err((
                "segments",
                format!("segment {name} needs {dim} finite last samples"),
            ));
        }
        let faces = model.face_count();
        if let Some(face) = wire
            .bottom_face
            .filter(|&f| f == 0 || usize::from(f) > faces)
        {
            return Err((
                "segments",
                format!("segment {name}: face {face} is not in 1..={faces}"),
            ));
        }
        ends.push(PlanSegmentEnd {
            name: name.clone(),
            target: plan.target_index(&segment.target).expect("validated"),
            state,
            last_sample: wire.last_sample,
            step: wire.step,
            bottom_face: wire.bottom_face,
        });
    }
    let part = SubjectPlan {
        genes,
        targets,
        segments: ends,
    };
    Ok((part, dim))
}
