//! The bodies and resting states an [`crate::Evaluator`] has made, kept for the next
//! evaluation: finding a structure's form and settling a body cost thousands of physics
//! steps, and a run evaluates thousands of phenotypes on the same one.

use mfprc_tensegrity::structure::StructureSpec;
use mfprc_tensegrity::{BodyFaces, BodyModel, RobotSnapshot, RobotSpec};

/// A plan visits a handful of bodies (its overrides) and of faces; the caches stay small
/// anyway, dropping the oldest entry when full.
const MODELS_KEPT: usize = 16;
const RESTING_KEPT: usize = 64;

/// A body made from robot sections and a structure, with its face labels.
#[derive(Clone, Debug)]
pub(crate) struct CachedModel {
    pub(crate) model: BodyModel,
    pub(crate) faces: BodyFaces,
}

/// Bodies by (robot sections, structure) and resting states by (body, face); failures are
/// kept too, since the same inputs fail the same way.
#[derive(Debug, Default)]
pub(crate) struct BodyCache {
    models: Vec<(
        RobotSpec,
        Option<StructureSpec>,
        Result<CachedModel, String>,
    )>,
    resting: Vec<(BodyModel, u8, Result<RobotSnapshot, String>)>,
}

impl BodyCache {
    /// The body of `spec` with `structure`, made once.
    pub(crate) fn model(
        &mut self,
        spec: &RobotSpec,
        structure: Option<&StructureSpec>,
    ) -> Result<CachedModel, String> {
        if let Some((_, _, model)) = self
            .models
            .iter()
            .find(|(s, st, _)| s == spec && st.as_ref() == structure)
        {
            return model.clone();
        }
        let model = BodyModel::new(spec, structure)
            .map(|model| CachedModel {
                faces: model.faces(),
                model,
            })
            .map_err(|e| e.to_string());
        if self.models.len() >= MODELS_KEPT {
            drop(self.models.remove(0));
        }
        self.models
            .push((spec.clone(), structure.cloned(), model.clone()));
        model
    }

    /// `model` settled on face `face` at time 0, made once.
    pub(crate) fn resting(&mut self, model: &BodyModel, face: u8) -> Result<RobotSnapshot, String> {
        if let Some((_, _, snapshot)) = self
            .resting
            .iter()
            .find(|(m, f, _)| *f == face && m == model)
        {
            return snapshot.clone();
        }
        let snapshot = model
            .resting_on(face)
            .map(|body| body.snapshot())
            .map_err(|e| e.to_string());
        if self.resting.len() >= RESTING_KEPT {
            drop(self.resting.remove(0));
        }
        self.resting.push((model.clone(), face, snapshot.clone()));
        snapshot
    }
}
