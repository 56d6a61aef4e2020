//! A subject's catalogue of distinct attractors: the closed loops of any of its studies
//! matched to one another by what their attractors look like, each attractor with a stable
//! number (`mfprc study catalog --of DIR...`).
//!
//! **The features** of a loop ([`AttractorFeatures::of`]): its class as `attractor_label`
//! names it without the face (`A`, `B`, a plan's target, `fixed_point`, `periodic`, `other`),
//! its final bottom face, the mean and the range (min, max) of `y1` and `y2` over its tail
//! (the final outputs a result keeps, 1 000 by default) and its final-window speed. Its ACF
//! peak lag is recorded but not matched: a loop stopped by early identification continues its
//! outputs with the whole body's recurrence period, so its ACF peaks there (575 to 2 875 steps
//! for one crawl whose full-length loops peak at 72).
//!
//! **The rule**: a loop joins the first entry (in catalogue order) with the same class and
//! final face whose representative (its first member) is within every tolerance of
//! [`CatalogTolerance`]; otherwise it starts a new entry, numbered after the last. Entries are
//! never renumbered or merged, so adding studies keeps every number (a catalogue read back and
//! extended gives the ids it had).

use serde::{Deserialize, Serialize};

use crate::closed_loop_result::ClosedLoopResult;
use mfprc_reservoir::{AttractorClass, ClassAmong};

/// How close two loops' features must be to be one attractor. Defaults in brackets.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CatalogTolerance {
    /// Largest difference of the mean of `y1` or of `y2` (0.05: a twentieth of the outputs'
    /// usual unit range).
    pub mean: f64,
    /// Largest difference of either end of the `y1` or `y2` range (0.1).
    pub range: f64,
    /// Largest difference of the final-window speed, m/s (0.01: the paper's crawl is about
    /// 0.5, an oscillation on the spot about 0).
    pub speed: f64,
}

impl Default for CatalogTolerance {
    fn default() -> Self {
        CatalogTolerance {
            mean: 0.05,
            range: 0.1,
            speed: 0.01,
        }
    }
}

/// What the catalogue matches a loop by (module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AttractorFeatures {
    /// The class: `A`, `B`, a plan's target name, `fixed_point`, `periodic` or `other`.
    pub class: String,
    /// The final bottom face.
    pub face: Option<u8>,
    /// Mean of `y1`, `y2` over the tail.
    pub mean: [f64; 2],
    /// `[min, max]` of `y1`, then of `y2`, over the tail.
    pub range: [[f64; 2]; 2],
    /// Final-window speed, m/s.
    pub speed: f64,
    /// The classifier's ACF peak lag, control steps (none for a fixed point; recorded, not
    /// matched: module docs).
    pub period: Option<f64>,
}

impl AttractorFeatures {
    /// The features of `result`; none for a loop that diverged, ran no closed-loop steps or
    /// kept no tail (nothing to match it by).
    pub fn of(result: &ClosedLoopResult) -> Option<AttractorFeatures> {
        if result.diverged.is_some() || result.steps == 0 || result.tail.is_empty() {
            return None;
        }
        let (class, lag) = match (&result.among, &result.classification) {
            (Some(among), _) => {
                let c = &among.classification;
                let name = match (&among.target, c.class) {
                    (Some(name), _) => name.clone(),
                    (None, ClassAmong::FixedPoint) => "fixed_point".into(),
                    (None, ClassAmong::Periodic) => "periodic".into(),
                    (None, _) => "other".into(),
                };
                let periodic = !matches!(c.class, ClassAmong::FixedPoint);
                (name, c.acf.lag.filter(|_| periodic))
            }
            (None, Some(c)) => {
                let name = match c.class {
                    AttractorClass::A => "A",
                    AttractorClass::B => "B",
                    AttractorClass::FixedPoint => "fixed_point",
                    AttractorClass::Periodic => "periodic",
                    AttractorClass::Other => "other",
                };
                let periodic = !matches!(c.class, AttractorClass::FixedPoint);
                (name.to_string(), c.acf.lag.filter(|_| periodic))
            }
            (None, None) => return None,
        };
        let n = result.tail.len() as f64;
        let mut mean = [0.0; 2];
        let mut range = [[f64::INFINITY, f64::NEG_INFINITY]; 2];
        for y in &result.tail {
            for i in 0..2 {
                mean[i] += y[i] / n;
                range[i][0] = range[i][0].min(y[i]);
                range[i][1] = range[i][1].max(y[i]);
            }
        }
        let period = lag.map(|l| l as f64);
        Some(AttractorFeatures {
            class,
            face: result.final_bottom_face,
            mean,
            range,
            speed: result.speed,
            period,
        })
    }

    /// Whether `other` is the same attractor under `tolerance` (module docs).
    pub fn matches(&self, other: &AttractorFeatures, tolerance: &CatalogTolerance) -> bool {
        let close = |a: f64, b: f64, tol: f64| (a - b).abs() <= tol;
        self.class == other.class
            && self.face == other.face
            && (0..2).all(|i| close(self.mean[i], other.mean[i], tolerance.mean))
            && (0..2).all(|i| {
                (0..2).all(|e| close(self.range[i][e], other.range[i][e], tolerance.range))
            })
            && close(self.speed, other.speed, tolerance.speed)
    }
}

/// One closed loop of a catalogued study.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct CatalogMember {
    /// The study, as the user named its folder.
    pub study: String,
    /// Its job.
    pub job: u64,
}

/// One distinct attractor.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CatalogEntry {
    /// Its number, 1 onwards, in order of first appearance.
    pub id: usize,
    /// Its first member's features (what later loops are matched against).
    pub features: AttractorFeatures,
    /// Every loop that reached it.
    pub members: Vec<CatalogMember>,
}

impl CatalogEntry {
    /// The studies its loops come from, in order of first appearance.
    pub fn studies(&self) -> Vec<&str> {
        let mut out: Vec<&str> = Vec::new();
        for m in &self.members {
            if !out.contains(&m.study.as_str()) {
                out.push(&m.study);
            }
        }
        out
    }

    /// Its name in tables and figures: `#3 periodic@16`.
    pub fn name(&self) -> String {
        let face = self
            .features
            .face
            .map_or_else(|| "none".to_string(), |f| f.to_string());
        match self.features.class.as_str() {
            "fixed_point" | "periodic" | "other" => {
                format!("#{} {}@{face}", self.id, self.features.class)
            }
            target => format!("#{} {target}", self.id),
        }
    }
}

/// A subject's catalogue (module docs).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Catalog {
    /// The matching rule's tolerances.
    pub tolerance: CatalogTolerance,
    /// The attractors, by id.
    pub entries: Vec<CatalogEntry>,
}

impl Catalog {
    /// An empty catalogue with these tolerances.
    pub fn new(tolerance: CatalogTolerance) -> Catalog {
        Catalog {
            tolerance,
            entries: Vec::new(),
        }
    }

    /// Files the loop `job` of `study` with `features` and returns its attractor's id. A loop
    /// already in the catalogue keeps its entry (adding a study twice changes nothing).
    pub fn add(&mut self, study: &str, job: u64, features: &AttractorFeatures) -> usize {
        let member = CatalogMember {
            study: study.to_string(),
            job,
        };
        if let Some(e) = self.entries.iter().find(|e| e.members.contains(&member)) {
            return e.id;
        }
        if let Some(id) = self.find(features) {
            self.entries[id - 1].members.push(member);
            return id;
        }
        let id = self.entries.len() + 1;
        self.entries.push(CatalogEntry {
            id,
            features: features.clone(),
            members: vec![member],
        });
        id
    }

    /// The attractor a loop with `features` would join, without filing it (none: it would be
    /// a new one).
    pub fn find(&self, features: &AttractorFeatures) -> Option<usize> {
        self.entries
            .iter()
            .find(|e| e.features.matches(features, &self.tolerance))
            .map(|e| e.id)
    }

    /// The entry `id`.
    pub fn entry(&self, id: usize) -> Option<&CatalogEntry> {
        id.checked_sub(1).and_then(|i| self.entries.get(i))
    }
}
