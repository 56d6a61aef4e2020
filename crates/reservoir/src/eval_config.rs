//! `EvalConfig`: every setting of the MF-PRC procedure (paper defaults), its closed-loop
//! clipping policy, and its validation (errors name the dotted field).

use crate::classify::ClassifierConfig;
use crate::early_stop::EarlyStop;
use crate::fitness::FitnessConfig;
use crate::phenotype::PhenotypeBounds;
use crate::plan::TrainingPlan;
use crate::ridge::RidgeConfig;
use mfprc_tensegrity::structure::{MemberDefaults, StructureSpec};
use mfprc_tensegrity::{BodyError, BodyModel, RobotSpec};
use serde::{Deserialize, Serialize};

/// Touch samples over which `Training::final_bottom_faces` is taken (the final 10 s).
pub const TRAINING_FACE_WINDOW: usize = 1000;

/// Clipping of the closed-loop command `u = clip(y)`; the raw `y` is always what is scored.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case", tag = "mode", deny_unknown_fields)]
pub enum Clipping {
    /// `u = y` (the paper's default).
    #[default]
    Off,
    /// `u = clamp(y, min, max)` throughout.
    Always {
        /// Lower bound.
        min: f64,
        /// Upper bound.
        max: f64,
    },
    /// Run unclipped; if a closed loop diverges, rerun both closed loops from their initial
    /// states clipped (the MuJoCo reference's policy, with 0.2 and 2.0).
    AfterDivergence {
        /// Lower bound.
        min: f64,
        /// Upper bound.
        max: f64,
    },
}

/// The command a closed loop applies for the readout output `y`: `y` itself, or `y` clamped
/// into `[lo, hi]` per channel.
pub fn clipped_command(y: [f64; 2], clip: Option<[f64; 2]>) -> [f64; 2] {
    match clip {
        Some([lo, hi]) => [y[0].clamp(lo, hi), y[1].clamp(lo, hi)],
        None => y,
    }
}

/// Why a closed loop's readout output `y` ends it as diverged (non-finite, or `|y_i|` above
/// `config.max_output`), or `None`: one check for every body's closed loop.
pub(crate) fn output_diverged(y: [f64; 2], config: &EvalConfig) -> Option<String> {
    let finite = y[0].is_finite() && y[1].is_finite();
    (!finite || y[0].abs() > config.max_output || y[1].abs() > config.max_output)
        .then(|| format!("readout output {y:?} beyond {}", config.max_output))
}

/// Every setting of one evaluation; `Default` is the paper's procedure.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EvalConfig {
    /// The robot.
    pub robot: RobotSpec,
    /// `T`: open-loop control steps per simulation (20 000).
    pub open_loop_steps: usize,
    /// `Tc`: closed-loop control steps per simulation (20 000).
    pub closed_loop_steps: usize,
    /// Ridge regression (beta = 0.01, no bias).
    pub ridge: RidgeConfig,
    /// Closed-loop command clipping (off).
    pub clipping: Clipping,
    /// A readout output with `|y_i|` above this ends the closed loop as diverged (1000, the
    /// reference's value; rest lengths of 1000 L are meaningless).
    pub max_output: f64,
    /// Windows and shifts of F1, F2, F3.
    pub fitness: FitnessConfig,
    /// Appendix C classifier.
    pub classifier: ClassifierConfig,
    /// Bounds a phenotype must lie in (Appendix B).
    pub bounds: PhenotypeBounds,
    /// A training plan in place of the paper's procedure (none: the paper's; see
    /// [`crate::plan`]). Absent from the JSON and TOML when none, so configs without one keep
    /// their text and their cache keys.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plan: Option<TrainingPlan>,
    /// Another body than the six-bar: a robot file's `[structure]`, resting on its hull face
    /// 1 (`mfprc_tensegrity::STRUCTURE_RESTING_FACE`), with `robot` as its member defaults
    /// and settings. Absent when none, so the six-bar's configs keep their text and their
    /// cache keys. [`EvalConfig::body_model`] makes the body.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub structure: Option<StructureSpec>,
    /// Early identification of the closed loops (none: every closed loop runs all `Tc`
    /// steps). A loop, or a plan's check, whose state has settled or recurs stops simulating
    /// and is continued from its identified attractor, so every score reads `Tc` steps
    /// ([`crate::early_stop`]; the statistical rule is the studies' only). Absent when none, so
    /// configs without it keep their text and their cache keys.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub early_stop: Option<EarlyStop>,
}

impl Default for EvalConfig {
    fn default() -> Self {
        EvalConfig {
            robot: RobotSpec::default(),
            open_loop_steps: 20_000,
            closed_loop_steps: 20_000,
            ridge: RidgeConfig::default(),
            clipping: Clipping::Off,
            max_output: 1e3,
            fitness: FitnessConfig::default(),
            classifier: ClassifierConfig::default(),
            bounds: PhenotypeBounds::default(),
            plan: None,
            structure: None,
            early_stop: None,
        }
    }
}

impl EvalConfig {
    /// The body this config evaluates: the six-bar of `robot`, or `structure` with its form
    /// found (the one place a config's body is decided; callers cache it).
    pub fn body_model(&self) -> Result<BodyModel, BodyError> {
        BodyModel::new(&self.robot, self.structure.as_ref())
    }

    /// Makes `model` the config's body: its robot sections and its structure, if any (a
    /// robot file's body, `--robot`).
    pub fn set_body(&mut self, model: &BodyModel) {
        self.robot = model.spec().clone();
        self.structure = model.structure().cloned();
    }
}

pub use crate::limits::MAX_STEPS;

/// An evaluation config that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid evaluation config: `{field}` {reason}")]
pub struct EvalConfigError {
    /// Dotted field name.
    pub field: &'static str,
    /// What is wrong.
    pub reason: String,
}

impl EvalConfig {
    /// The paper's procedure shortened to `steps` open-loop and `steps` closed-loop steps, for
    /// tests and quick runs (windows larger than the records use the whole record).
    pub fn quick(steps: usize) -> EvalConfig {
        EvalConfig {
            open_loop_steps: steps,
            closed_loop_steps: steps,
            ..EvalConfig::default()
        }
    }

    /// The optimiser's gene bounds: the phenotype's 16 genes, or the genes of the plan's
    /// free targets ([`TrainingPlan::gene_bounds`]).
    pub fn gene_bounds(&self) -> (Vec<f64>, Vec<f64>) {
        match &self.plan {
            Some(plan) => plan.gene_bounds(&self.bounds),
            None => self.bounds.gene_bounds(),
        }
    }

    /// Checks every setting; the error names the field.
    pub fn validate(&self) -> Result<(), EvalConfigError> {
        let err = |field, reason: String| Err(EvalConfigError { field, reason });
        for (field, steps) in [
            ("open_loop_steps", self.open_loop_steps),
            ("closed_loop_steps", self.closed_loop_steps),
        ] {
            if !(2..=MAX_STEPS).contains(&steps) {
                return err(field, format!("must be in 2..={MAX_STEPS}, got {steps}"));
            }
        }
        if !(self.ridge.beta.is_finite() && self.ridge.beta >= 0.0) {
            return err(
                "ridge.beta",
                format!("must be finite and >= 0, got {}", self.ridge.beta),
            );
        }
        if let Clipping::Always { min, max } | Clipping::AfterDivergence { min, max } =
            self.clipping
            && !(min.is_finite() && max.is_finite() && min < max)
        {
            return err(
                "clipping",
                format!("needs finite min < max, got {min}..{max}"),
            );
        }
        if !(self.max_output.is_finite() && self.max_output > 0.0) {
            return err(
                "max_output",
                format!("must be finite and > 0, got {}", self.max_output),
            );
        }
        let f = &self.fitness;
        for (field, value) in [
            ("fitness.locomotion_window", f.locomotion_window),
            ("fitness.reconstruction_window", f.reconstruction_window),
            ("fitness.behavior.window", f.behavior.window),
            (
                "classifier.reconstruction_window",
                self.classifier.reconstruction_window,
            ),
            (
                "classifier.fixed_point_window",
                self.classifier.fixed_point_window,
            ),
            ("classifier.acf_window", self.classifier.acf_window),
        ] {
            if !(1..=MAX_STEPS).contains(&value) {
                return err(field, format!("must be in 1..={MAX_STEPS}, got {value}"));
            }
        }
        self.robot.validate().map_err(|e| EvalConfigError {
            field: "robot",
            reason: e.to_string(),
        })?;
        if let Some(structure) = &self.structure {
            structure
                .validate(&MemberDefaults::of(&self.robot))
                .map_err(|e| EvalConfigError {
                    field: "structure",
                    reason: format!("`{}` {}", e.field, e.reason),
                })?;
            if structure.actuators.len() != 2 {
                return err(
                    "structure.actuators",
                    format!(
                        "the targets have two channels, so a structure needs two actuators, not {}",
                        structure.actuators.len()
                    ),
                );
            }
        }
        if let Some(plan) = &self.plan {
            let named = |e: crate::plan::PlanError| EvalConfigError {
                field: "plan",
                reason: format!("{}: {}", e.field, e.reason),
            };
            plan.validate().map_err(named)?;
            plan.total_steps(self.open_loop_steps, self.closed_loop_steps)
                .map_err(named)?;
        }
        if let Some(early_stop) = &self.early_stop {
            early_stop
                .validate()
                .map_err(|(field, reason)| EvalConfigError {
                    field: "early_stop",
                    reason: format!("`{}` {reason}", field.trim_start_matches("early_stop.")),
                })?;
        }
        let b = &self.bounds;
        for (field, iv) in [
            ("bounds.a", b.a),
            ("bounds.omega", b.omega),
            ("bounds.phi", b.phi),
            ("bounds.b", b.b),
        ] {
            if !(iv.low.is_finite() && iv.high.is_finite() && iv.low < iv.high) {
                return err(
                    field,
                    format!("needs finite low < high, got {}..{}", iv.low, iv.high),
                );
            }
        }
        Ok(())
    }
}
