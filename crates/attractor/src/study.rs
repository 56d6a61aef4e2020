//! Studies: a deterministic list of closed loops of one subject (paper Sec. IV B-D).
//!
//! | kind | jobs, in order |
//! | --- | --- |
//! | `persistence` | from `s_A^I`, then from `s_B^I` (Fig. 3: both trained attractors; the paper gives no length); with `segments`, from each of those training segments' ends (a plan's subject) |
//! | `faces` | from rest on each face in `faces` (Fig. 5) |
//! | `basin` | from the end of a drive by `u_{p,q}` for each grid point, `q` rows outer, `p` inner (Figs. 7, 11) |
//! | `switch` | from `s_X^I` (`from`) unperturbed, then the same with the `pushes` (Fig. 6) |
//! | `stiffness` | post-learning: for each `(k_pas, k_act)` of a `grid x grid` map (`k_act` rows outer, `k_pas` inner), from `s_A^I` then `s_B^I` with the stiffness changed and the readout kept (Fig. 8a, c) |
//! | `region` | pre-learning: for each `(k_pas, k_act)` of a `grid x grid` map (order as `stiffness`), the whole training again on that body, then from `s_A^I` then `s_B^I` (Fig. 9) |
//! | `bifurcation` | post-learning: `k_pas = bifurcation_k_pas`, `k_act` from `k_act[0]` to `k_act[1]` by `k_act_step`, from `s_A^I` then `s_B^I` (Fig. 8b) |
//! | `touch` | the open-loop drives of `basin` alone (no closed loop), each reporting its `touch_windows` (Fig. 12) |
//! | `spectra` | the closed loops in `cases`, as given (one per distinct attractor of an earlier study, with a long `tail` for the ACF and power spectrum, Fig. 10) |
//! | `sweep` | beyond the paper: for each value of `sweep_param` from `sweep_range[0]` by `sweep_step` (outer), from rest on each face in `faces` (inner), the body built with that value (a parameter-selected behaviour's map) |
//! | `stability` | beyond the paper: `samples` drives by `u_{p,q}` of `drive_steps` from rest, `(p, q)` and face drawn with `seed` (`crate::study_stability`), each then a closed loop |
//! | `shock` | beyond the paper: one level of the minimal-shock search, from `s_X^I` (`from`) unperturbed, then once with each of `pushes` alone (`crate::study_shock`, `crate::shock`) |
//! | `lyapunov` | beyond the paper: from `s_A^I` and `s_B^I` (or each of `cases`, an earlier study's distinct attractors), a closed loop then its finite-time Lyapunov exponent; then the drives by `d_A` and `d_B` from the resting face, each then its conditional exponent (`crate::study_lyapunov`, `crate::lyapunov`) |
//! | `continuation` | beyond the paper: four chains (from `s_A^I` and `s_B^I`, up then down the values of `sweep_param`, each loop from the end state of the one before), then for each value `s_A^I`, `s_B^I` and the `samples` draws of `stability`, the value set after the initial condition (`crate::study_continuation`) |
//!
//! `overrides` (gravity, friction, stiffnesses, a label offset) builds the body of every rest or
//! drive start.
//!
//! Job `i` is candidate `i` of the study run; its result depends only on the subject and the
//! job, so a study's results are the same however and wherever its jobs run.

use mfprc_reservoir::plan::{MAX_SEGMENTS, Overrides};
use mfprc_reservoir::{Clipping, MAX_STEPS, TargetId};
use serde::{Deserialize, Serialize};

use crate::closed_loop_spec::{
    BodyBounds, ClosedLoopSpec, InitialCondition, Push, Stiffness, validate_clipping,
    validate_face, validate_stiffness,
};
use crate::early_stop::EarlyStop;
use crate::lyapunov::Lyapunov;
pub use crate::study_kind::StudyKind;
pub use crate::study_sweep::SweepParam;

/// Largest basin grid side (90 000 closed loops).
pub const MAX_GRID: usize = 300;

/// Most `k_act` values of a bifurcation study.
pub const MAX_BIFURCATION_VALUES: usize = 20_001;

/// Most closed loops of a `spectra` study.
pub const MAX_SPECTRA_CASES: usize = 256;

/// A study (the `[study]` table of a study run spec). Fields that another kind uses are
/// ignored; every field has the documented default.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StudySpec {
    /// What is varied.
    pub kind: StudyKind,
    /// Closed-loop steps of every job (80 000).
    pub steps: usize,
    /// Command clipping of every job (after divergence, 0.2..2.0).
    pub clipping: Clipping,
    /// Stiffness changed after training, for every job (None: unchanged).
    pub stiffness: Option<Stiffness>,
    /// Final window of distance, path and bottom face (1000).
    pub final_window: usize,
    /// Final outputs kept per job for figures (1000).
    pub tail: usize,
    /// Trace decimation (0: none; `persistence` and `switch` figures use it when set).
    pub trace_every: usize,
    /// `faces`: the faces (all 20).
    pub faces: Vec<u8>,
    /// `basin`: the range of `p` (0..1).
    pub p: [f64; 2],
    /// `basin`: the range of `q` (0..1).
    pub q: [f64; 2],
    /// `basin`: points per axis (12); the ends of each range are included.
    pub grid: usize,
    /// `basin`: resting face the drives start from (None: the subject's `robot.resting.face`,
    /// as the paper keeps one start state for all drives).
    pub drive_face: Option<u8>,
    /// `basin`: drive length (20 000).
    pub drive_steps: usize,
    /// `switch`, `shock`: which trained initial condition (B).
    pub from: TargetId,
    /// `switch`: the perturbation script; `shock`: the level's shocks, one job each.
    pub pushes: Vec<Push>,
    /// `stiffness`: the range of the passive stiffness, N/m (the paper's 350..400).
    pub k_pas: [f64; 2],
    /// `stiffness`, `bifurcation`: the range of the actuator stiffness, N/m (350..400).
    pub k_act: [f64; 2],
    /// `bifurcation`: the passive stiffness of the slice, N/m (375, the trained value).
    pub bifurcation_k_pas: f64,
    /// `bifurcation`: the step of `k_act`, N/m (0.5).
    pub k_act_step: f64,
    /// `touch` (and optionally `basin`): windows `[start, end)` of drive steps reported per
    /// drive (none).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub touch_windows: Vec<[usize; 2]>,
    /// `spectra`: the closed loops (none). The fields above do not apply to them.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub cases: Vec<ClosedLoopSpec>,
    /// Body and environment of every rest or drive start (none: the subject's robot).
    #[serde(skip_serializing_if = "Overrides::is_empty")]
    pub overrides: Overrides,
    /// `persistence` of a plan's subject: the training segments (plan positions) whose end
    /// states the loops start from (none: `s_A^I` and `s_B^I`).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub segments: Vec<usize>,
    /// `sweep`, `continuation`: the parameter varied (gravity).
    pub sweep_param: SweepParam,
    /// `sweep`, `continuation`: its range, both ends included when on the step (1.62..9.81 m/s^2, the Moon
    /// to the Earth).
    pub sweep_range: [f64; 2],
    /// `sweep`, `continuation`: the step (0.5).
    pub sweep_step: f64,
    /// `stability`: the samples drawn (100; `crate::study_stability`); `continuation`: the
    /// draws at each value (the same draws at every value).
    #[serde(skip_serializing_if = "is_default_samples")]
    pub samples: usize,
    /// `stability`, `continuation`: the sampler's seed (1).
    #[serde(skip_serializing_if = "is_default_seed")]
    pub seed: u64,
    /// Early attractor identification for every closed loop (`crate::early_stop`); None (the
    /// default): every loop runs its full length, bit for bit as without the field.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub early_stop: Option<EarlyStop>,
    /// `lyapunov`: how each exponent is measured (`crate::lyapunov`'s defaults).
    #[serde(skip_serializing_if = "is_default_lyapunov")]
    pub lyapunov: Lyapunov,
    /// Classify every loop by the strict rule (each output channel under the threshold;
    /// `mfprc_reservoir::classify`) instead of the paper's mean; false (the default): the
    /// paper's classes, bit for bit as without the field. The strict class is reported
    /// beside the paper's either way.
    #[serde(skip_serializing_if = "is_false")]
    pub strict_classes: bool,
}

impl Default for StudySpec {
    fn default() -> Self {
        let job = ClosedLoopSpec::default();
        StudySpec {
            kind: StudyKind::Faces,
            steps: job.steps,
            clipping: job.clipping,
            stiffness: None,
            final_window: job.final_window,
            tail: job.tail,
            trace_every: 0,
            faces: (1..=20).collect(),
            p: [0.0, 1.0],
            q: [0.0, 1.0],
            grid: 12,
            drive_face: None,
            drive_steps: 20_000,
            from: TargetId::B,
            pushes: Vec::new(),
            k_pas: [350.0, 400.0],
            k_act: [350.0, 400.0],
            bifurcation_k_pas: 375.0,
            k_act_step: 0.5,
            touch_windows: Vec::new(),
            cases: Vec::new(),
            overrides: Overrides::default(),
            segments: Vec::new(),
            sweep_param: SweepParam::Gravity,
            sweep_range: [1.62, 9.81],
            sweep_step: 0.5,
            samples: DEFAULT_SAMPLES,
            seed: DEFAULT_SEED,
            early_stop: None,
            lyapunov: Lyapunov::default(),
            strict_classes: false,
        }
    }
}

fn is_default_lyapunov(l: &Lyapunov) -> bool {
    *l == Lyapunov::default()
}

const DEFAULT_SAMPLES: usize = 100;
const DEFAULT_SEED: u64 = 1;

fn is_default_samples(n: &usize) -> bool {
    *n == DEFAULT_SAMPLES
}

fn is_default_seed(n: &u64) -> bool {
    *n == DEFAULT_SEED
}

pub(crate) fn is_false(b: &bool) -> bool {
    !b
}

/// A study spec that cannot be used; `field` is dotted from the `study` table.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("`{field}` {reason}")]
pub struct StudyError {
    /// The field, e.g. `study.grid`.
    pub field: String,
    /// What is wrong.
    pub reason: String,
}

pub(crate) fn bad(field: &str, reason: impl Into<String>) -> StudyError {
    StudyError {
        field: format!("study.{field}"),
        reason: reason.into(),
    }
}

impl StudySpec {
    /// A study of `kind` with every other field at its default.
    pub fn new(kind: StudyKind) -> StudySpec {
        StudySpec {
            kind,
            ..StudySpec::default()
        }
    }

    /// Checks every field the kind uses; the error names it.
    pub fn validate(&self) -> Result<(), StudyError> {
        self.validate_for(BodyBounds::SIX_BAR)
    }

    /// [`StudySpec::validate_for`] `subject`'s body: its faces and nodes.
    pub fn check_body(&self, subject: &crate::Subject) -> Result<(), StudyError> {
        self.validate_for(subject.bounds())
    }

    /// [`StudySpec::validate`] for a subject whose body has `body`'s faces and nodes.
    pub fn validate_for(&self, body: BodyBounds) -> Result<(), StudyError> {
        if self.kind == StudyKind::Spectra {
            if self.cases.is_empty() || self.cases.len() > MAX_SPECTRA_CASES {
                return Err(bad(
                    "cases",
                    format!(
                        "must hold 1..={MAX_SPECTRA_CASES} closed loops, got {}",
                        self.cases.len()
                    ),
                ));
            }
            for (i, c) in self.cases.iter().enumerate() {
                c.validate_for(body)
                    .map_err(|e| bad(&format!("cases[{i}].{}", e.field), e.reason))?;
            }
            return Ok(());
        }
        if !self.cases.is_empty() && self.kind != StudyKind::Lyapunov {
            return Err(bad("cases", "is for `spectra` and `lyapunov` studies only"));
        }
        if let Some(e) = &self.early_stop {
            e.validate().map_err(|(field, reason)| StudyError {
                field: format!("study.{field}"),
                reason,
            })?;
        }
        if !self.touch_windows.is_empty()
            && !matches!(self.kind, StudyKind::Basin | StudyKind::Touch)
        {
            return Err(bad(
                "touch_windows",
                "is for `touch` and `basin` studies (windows of their drives)",
            ));
        }
        if !self.overrides.is_empty() {
            self.overrides
                .validate("study.overrides")
                .map_err(|e| StudyError {
                    field: e.field,
                    reason: e.reason,
                })?;
            if !matches!(
                self.kind,
                StudyKind::Faces
                    | StudyKind::Basin
                    | StudyKind::Touch
                    | StudyKind::Sweep
                    | StudyKind::Stability
                    | StudyKind::Continuation
            ) {
                return Err(bad(
                    "overrides",
                    "build the body of rest and drive starts (`faces`, `basin`, `touch`, \
                     `sweep`, `stability`, `continuation`); this study starts from trained \
                     states",
                ));
            }
        }
        if !self.segments.is_empty() {
            if self.kind != StudyKind::Persistence {
                return Err(bad("segments", "is for `persistence` studies only"));
            }
            if self.segments.len() > MAX_SEGMENTS {
                return Err(bad("segments", format!("at most {MAX_SEGMENTS}")));
            }
            if let Some(i) = self.segments.iter().find(|&&i| i >= MAX_SEGMENTS) {
                return Err(bad(
                    "segments",
                    format!("must be below {MAX_SEGMENTS}, got {i}"),
                ));
            }
        }
        if self.kind == StudyKind::Touch && self.touch_windows.is_empty() {
            return Err(bad("touch_windows", "must name at least one window"));
        }
        if !(2..=MAX_STEPS).contains(&self.steps) {
            return Err(bad(
                "steps",
                format!("must be in 2..={MAX_STEPS}, got {}", self.steps),
            ));
        }
        validate_clipping("clipping", &self.clipping).map_err(|e| bad(&e.field, e.reason))?;
        if let Some(s) = &self.stiffness {
            validate_stiffness("stiffness", s).map_err(|e| bad(&e.field, e.reason))?;
        }
        match self.kind {
            StudyKind::Persistence => {}
            StudyKind::Faces | StudyKind::Sweep => {
                if self.kind == StudyKind::Sweep {
                    self.validate_sweep()?;
                }
                self.validate_faces(body)?;
            }
            StudyKind::Basin | StudyKind::Touch => {
                self.validate_drive()?;
                if !(1..=MAX_GRID).contains(&self.grid) {
                    return Err(bad(
                        "grid",
                        format!("must be in 1..={MAX_GRID}, got {}", self.grid),
                    ));
                }
                if let Some(f) = self.drive_face {
                    validate_face("", f, body.faces).map_err(|e| bad("drive_face", e.reason))?;
                }
            }
            StudyKind::Stability => self.validate_stability(body)?,
            StudyKind::Continuation => self.validate_continuation(body)?,
            StudyKind::Shock => self.validate_shock(body)?,
            StudyKind::Lyapunov => self.validate_lyapunov(body)?,
            StudyKind::Switch => {
                if self.pushes.is_empty() {
                    return Err(bad("pushes", "must hold at least one push"));
                }
            }
            StudyKind::Spectra => unreachable!("validated above"),
            StudyKind::Stiffness | StudyKind::Bifurcation | StudyKind::Region => {
                if self.stiffness.is_some() {
                    return Err(bad(
                        "stiffness",
                        "is set per job by this study's grid: leave it out",
                    ));
                }
                let ranges: &[(&str, [f64; 2])] = if self.kind != StudyKind::Bifurcation {
                    &[("k_pas", self.k_pas), ("k_act", self.k_act)]
                } else {
                    &[("k_act", self.k_act)]
                };
                for &(name, r) in ranges {
                    let ok = |k: f64| k.is_finite() && k > 0.0 && k <= 1e6;
                    if !(ok(r[0]) && ok(r[1]) && r[0] <= r[1]) {
                        return Err(bad(
                            name,
                            format!("needs 0 < low <= high <= 1e6 N/m, got {}..{}", r[0], r[1]),
                        ));
                    }
                }
                if self.kind != StudyKind::Bifurcation {
                    if !(1..=MAX_GRID).contains(&self.grid) {
                        return Err(bad(
                            "grid",
                            format!("must be in 1..={MAX_GRID}, got {}", self.grid),
                        ));
                    }
                } else {
                    let k = self.bifurcation_k_pas;
                    if !(k.is_finite() && k > 0.0 && k <= 1e6) {
                        return Err(bad(
                            "bifurcation_k_pas",
                            format!("must be in (0, 1e6] N/m, got {k}"),
                        ));
                    }
                    if !(self.k_act_step.is_finite() && self.k_act_step > 0.0) {
                        return Err(bad(
                            "k_act_step",
                            format!("must be a positive number of N/m, got {}", self.k_act_step),
                        ));
                    }
                    let n = self.bifurcation_values().len();
                    if n > MAX_BIFURCATION_VALUES {
                        return Err(bad(
                            "k_act_step",
                            format!(
                                "gives {n} values of k_act, more than {MAX_BIFURCATION_VALUES}"
                            ),
                        ));
                    }
                }
            }
        }
        // What every job shares (steps, windows, trace, pushes) must be valid on its own.
        let pushes = match self.kind {
            StudyKind::Switch => self.pushes.clone(),
            _ => Vec::new(),
        };
        self.job(InitialCondition::Trained { target: self.from }, pushes)
            .validate_for(body)
            .map_err(|e| bad(&e.field, e.reason))?;
        if matches!(self.kind, StudyKind::Basin | StudyKind::Touch) {
            // The drives' windows against the drive length, and a drive-only `touch` job.
            self.drive_job(self.p[0], self.q[0], 1)
                .validate_for(body)
                .map_err(|e| bad(&e.field, e.reason))?;
        }
        Ok(())
    }

    pub(crate) fn validate_sweep(&self) -> Result<(), StudyError> {
        let [lo, hi] = self.sweep_range;
        let param = self.sweep_param.as_str();
        let positive = self.sweep_param != SweepParam::Friction;
        let ok = |x: f64| x.is_finite() && if positive { x > 0.0 } else { x >= 0.0 };
        if !(ok(lo) && ok(hi) && lo <= hi) {
            return Err(bad(
                "sweep_range",
                format!(
                    "needs {} low <= high for {param}, got {lo}..{hi}",
                    if positive { "0 <" } else { "0 <=" }
                ),
            ));
        }
        if !(self.sweep_step.is_finite() && self.sweep_step > 0.0) {
            return Err(bad(
                "sweep_step",
                format!("must be a positive number, got {}", self.sweep_step),
            ));
        }
        let n = ((hi - lo) / self.sweep_step).floor() + 1.0;
        if n > MAX_BIFURCATION_VALUES as f64 {
            return Err(bad(
                "sweep_step",
                format!("gives {n} values, more than {MAX_BIFURCATION_VALUES}"),
            ));
        }
        let probe = self.sweep_param.set(self.overrides, hi);
        if let Err(e) = probe.validate("overrides") {
            return Err(bad("sweep_range", e.reason));
        }
        Ok(())
    }

    /// The values of a `sweep` study: from `sweep_range[0]` by `sweep_step` while not above
    /// `sweep_range[1]` (as `low + i * step`, like [`StudySpec::bifurcation_values`], the
    /// last one the high end itself when it is one within rounding).
    pub fn sweep_values(&self) -> Vec<f64> {
        let hi = self.sweep_range[1];
        let mut values = steps_from(self.sweep_range, self.sweep_step);
        // A last value within rounding of the high end is the high end (9.81, not
        // 9.809999999999999, for 1.62 + 8.19).
        if let Some(last) = values.last_mut()
            && (*last - hi).abs() <= self.sweep_step * 1e-9
        {
            *last = hi;
        }
        values
    }

    /// The grid coordinates of `basin` (ends included; a grid of 1 is the low end).
    pub fn axis(range: [f64; 2], grid: usize) -> Vec<f64> {
        if grid <= 1 {
            return vec![range[0]];
        }
        (0..grid)
            .map(|i| range[0] + (range[1] - range[0]) * i as f64 / (grid - 1) as f64)
            .collect()
    }

    /// The `k_act` values of a bifurcation study: from `k_act[0]` by `k_act_step` while not
    /// above `k_act[1]` (computed as `low + i * step`, so no error accumulates).
    pub fn bifurcation_values(&self) -> Vec<f64> {
        steps_from(self.k_act, self.k_act_step)
    }

    /// The `(k_pas, k_act)` of each job pair of a stiffness or bifurcation study, in job
    /// order (each pair is `s_A^I` then `s_B^I`).
    pub fn stiffness_points(&self) -> Vec<Stiffness> {
        match self.kind {
            StudyKind::Stiffness | StudyKind::Region => {
                let pas = StudySpec::axis(self.k_pas, self.grid);
                let act = StudySpec::axis(self.k_act, self.grid);
                act.iter()
                    .flat_map(|&actuator| {
                        pas.iter()
                            .map(move |&passive| Stiffness { passive, actuator })
                    })
                    .collect()
            }
            StudyKind::Bifurcation => self
                .bifurcation_values()
                .into_iter()
                .map(|actuator| Stiffness {
                    passive: self.bifurcation_k_pas,
                    actuator,
                })
                .collect(),
            _ => Vec::new(),
        }
    }

    pub(crate) fn job(&self, initial: InitialCondition, pushes: Vec<Push>) -> ClosedLoopSpec {
        let overrides = match initial {
            InitialCondition::Rest { .. } | InitialCondition::Drive { .. } => self.overrides,
            _ => Overrides::default(),
        };
        ClosedLoopSpec {
            initial,
            overrides,
            steps: self.steps,
            clipping: self.clipping,
            stiffness: self.stiffness,
            pushes,
            final_window: self.final_window,
            tail: self.tail,
            trace_every: self.trace_every,
            early_stop: self.early_stop,
            strict_classes: self.strict_classes,
            ..ClosedLoopSpec::default()
        }
    }

    /// The job of a `basin` or `touch` grid point (drive only for `touch`).
    pub(crate) fn drive_job(&self, p: f64, q: f64, face: u8) -> ClosedLoopSpec {
        let job = self.job(
            InitialCondition::Drive {
                p,
                q,
                face,
                steps: self.drive_steps,
            },
            Vec::new(),
        );
        ClosedLoopSpec {
            steps: if self.kind == StudyKind::Touch {
                0
            } else {
                job.steps
            },
            touch_windows: self.touch_windows.clone(),
            ..job
        }
    }

    /// `faces`: at least one, each a face label, none twice.
    pub(crate) fn validate_faces(&self, body: BodyBounds) -> Result<(), StudyError> {
        if self.faces.is_empty() {
            return Err(bad("faces", "must name at least one face"));
        }
        for (i, &f) in self.faces.iter().enumerate() {
            validate_face("", f, body.faces).map_err(|e| bad(&format!("faces[{i}]"), e.reason))?;
        }
        let mut sorted = self.faces.clone();
        sorted.sort_unstable();
        sorted.dedup();
        if sorted.len() != self.faces.len() {
            return Err(bad("faces", "names a face twice"));
        }
        Ok(())
    }

    /// The drives' `p` and `q` ranges and length.
    pub(crate) fn validate_drive(&self) -> Result<(), StudyError> {
        for (name, r) in [("p", self.p), ("q", self.q)] {
            if !(r[0].is_finite() && r[1].is_finite() && r[0] < r[1]) {
                return Err(bad(
                    name,
                    format!("needs finite low < high, got {}..{}", r[0], r[1]),
                ));
            }
            if r[0] < -10.0 || r[1] > 10.0 {
                return Err(bad(name, "must lie in [-10, 10]"));
            }
        }
        if !(1..=MAX_STEPS).contains(&self.drive_steps) {
            return Err(bad(
                "drive_steps",
                format!("must be in 1..={MAX_STEPS}, got {}", self.drive_steps),
            ));
        }
        Ok(())
    }

    /// The jobs, in candidate order (module docs); `default_face` is the subject's resting
    /// face, used by `basin` without `drive_face`.
    pub fn jobs(&self, default_face: u8) -> Vec<ClosedLoopSpec> {
        match self.kind {
            StudyKind::Persistence if !self.segments.is_empty() => self
                .segments
                .iter()
                .map(|&index| self.job(InitialCondition::Segment { index }, Vec::new()))
                .collect(),
            StudyKind::Persistence => TargetId::BOTH
                .map(|target| self.job(InitialCondition::Trained { target }, Vec::new()))
                .to_vec(),
            StudyKind::Sweep => self
                .sweep_values()
                .into_iter()
                .flat_map(|value| {
                    self.faces.iter().map(move |&face| ClosedLoopSpec {
                        overrides: self.sweep_param.set(self.overrides, value),
                        ..self.job(InitialCondition::Rest { face }, Vec::new())
                    })
                })
                .collect(),
            StudyKind::Faces => self
                .faces
                .iter()
                .map(|&face| self.job(InitialCondition::Rest { face }, Vec::new()))
                .collect(),
            StudyKind::Basin | StudyKind::Touch => {
                let face = self.drive_face.unwrap_or(default_face);
                let ps = StudySpec::axis(self.p, self.grid);
                let qs = StudySpec::axis(self.q, self.grid);
                let mut jobs = Vec::with_capacity(ps.len() * qs.len());
                for &q in &qs {
                    for &p in &ps {
                        jobs.push(self.drive_job(p, q, face));
                    }
                }
                jobs
            }
            StudyKind::Switch => {
                let initial = InitialCondition::Trained { target: self.from };
                vec![
                    self.job(initial, Vec::new()),
                    self.job(initial, self.pushes.clone()),
                ]
            }
            StudyKind::Stiffness | StudyKind::Bifurcation => self
                .stiffness_points()
                .into_iter()
                .flat_map(|k| {
                    TargetId::BOTH.map(|target| ClosedLoopSpec {
                        stiffness: Some(k),
                        ..self.job(InitialCondition::Trained { target }, Vec::new())
                    })
                })
                .collect(),
            StudyKind::Region => self
                .stiffness_points()
                .into_iter()
                .flat_map(|k| {
                    TargetId::BOTH.map(|target| ClosedLoopSpec {
                        retrain: Some(k),
                        ..self.job(InitialCondition::Trained { target }, Vec::new())
                    })
                })
                .collect(),
            StudyKind::Spectra => self.cases.clone(),
            StudyKind::Stability => (0..self.samples)
                .map(|i| {
                    let d = self.stability_draw(i);
                    self.drive_job(d.p, d.q, d.face)
                })
                .collect(),
            StudyKind::Continuation => self.continuation_jobs(),
            StudyKind::Shock => self.shock_jobs(),
            StudyKind::Lyapunov => self.lyapunov_jobs(default_face),
        }
    }

    /// Number of jobs.
    pub fn job_count(&self) -> usize {
        match self.kind {
            StudyKind::Persistence if !self.segments.is_empty() => self.segments.len(),
            StudyKind::Persistence | StudyKind::Switch => 2,
            StudyKind::Sweep => self.faces.len() * self.sweep_values().len(),
            StudyKind::Faces => self.faces.len(),
            StudyKind::Basin | StudyKind::Touch => self.grid * self.grid,
            StudyKind::Spectra => self.cases.len(),
            StudyKind::Stability => self.samples,
            StudyKind::Continuation => self.continuation_job_count(),
            StudyKind::Shock => 1 + self.pushes.len(),
            StudyKind::Lyapunov => self.cases.len().max(2) + 2,
            StudyKind::Stiffness | StudyKind::Region => 2 * self.grid * self.grid,
            StudyKind::Bifurcation => 2 * self.bifurcation_values().len(),
        }
    }
}

/// `range[0] + i * step` while not above `range[1]` (at most one more than
/// [`MAX_BIFURCATION_VALUES`], which validation refuses).
fn steps_from(range: [f64; 2], step: f64) -> Vec<f64> {
    let [lo, hi] = range;
    if !(step > 0.0 && lo <= hi) {
        return vec![lo];
    }
    // Half a step of slack keeps `hi` when it is a multiple of the step from `lo`.
    let n = ((hi - lo) / step + 0.5).floor() as usize + 1;
    (0..n.min(MAX_BIFURCATION_VALUES + 1))
        .map(|i| lo + i as f64 * step)
        .filter(|&k| k <= hi + step * 1e-9)
        .collect()
}

#[cfg(test)]
mod tests;
