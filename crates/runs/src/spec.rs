//! The run spec: what a client submits (TOML), how it is validated, and the NSGA-II engine
//! configuration and objectives it stands for.
//!
//! ```toml
//! name = "paper"
//! seed = 1
//!
//! [evolution]
//! population_size = 64      # even, 4..=100000
//! generations = 100         # 1..=100000
//! preset = "paper"          # or "default" (mfprc_nsga2::Preset)
//! # reference_point = [0.0, 0.0, -20.0]   # hypervolume reference; default: the worst case
//!
//! [evaluation]
//! kind = "mfprc"            # every other key is mfprc_reservoir::EvalConfig (paper defaults)
//! open_loop_steps = 20000
//! closed_loop_steps = 20000
//! # [evaluation.robot] ...  # a robot spec (robots/default.toml), inline
//! ```
//!
//! or `kind = "test_problem"` with `problem = "zdt1"`, optional `n_obj` and `cost_ms`.
//! Every omitted key takes its default; an unknown key anywhere is refused.

use mfprc_nsga2::{Bounds, Direction, EngineConfig, Preset};
use mfprc_reservoir::{EvalConfig, Fitness};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The names of an MF-PRC evolution's three objectives (F1, F2, F3), in order.
pub const MFPRC_OBJECTIVES: [&str; 3] = ["locomotion", "behavior_difference", "reconstruction"];

/// Largest population a run may ask for.
pub const MAX_POPULATION: usize = 100_000;
/// Most generations a run may ask for.
pub const MAX_GENERATIONS: u32 = 100_000;
/// Most evaluations in all (`population_size * (generations + 1)`).
pub const MAX_EVALUATIONS: u64 = 10_000_000;
/// Longest artificial cost of a test-problem evaluation, ms.
pub const MAX_COST_MS: u32 = 600_000;
/// Longest run name.
pub const MAX_NAME_LEN: usize = 200;

/// A whole run: seed, evolution settings and what each candidate's evaluation is.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSpec {
    /// Free-form label shown by `mfprc runs`.
    #[serde(default)]
    pub name: String,
    /// The one seed of the run (NSGA-II's RNG).
    #[serde(default = "default_seed")]
    pub seed: u64,
    #[serde(default)]
    pub evolution: EvolutionSpec,
    #[serde(default)]
    pub evaluation: EvaluationSpec,
}

fn default_seed() -> u64 {
    1
}

impl Default for RunSpec {
    /// The paper's run: 64 x 100 generations, DEAP preset, the full MF-PRC evaluation.
    fn default() -> RunSpec {
        RunSpec {
            name: String::new(),
            seed: default_seed(),
            evolution: EvolutionSpec::default(),
            evaluation: EvaluationSpec::default(),
        }
    }
}

/// NSGA-II settings of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EvolutionSpec {
    pub population_size: usize,
    pub generations: u32,
    pub preset: Preset,
    /// Hypervolume reference point in the objectives' own directions; `None`: the
    /// evaluation's worst case ([`Fitness::WORST`] for MF-PRC, the problem's usual point
    /// for test problems).
    pub reference_point: Option<Vec<f64>>,
}

impl Default for EvolutionSpec {
    fn default() -> EvolutionSpec {
        EvolutionSpec {
            population_size: 64,
            generations: 100,
            preset: Preset::Paper,
            reference_point: None,
        }
    }
}

/// What evaluating one candidate means.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum EvaluationSpec {
    /// The MF-PRC procedure of `mfprc_reservoir::evaluate` (16 genes, 3 maximised objectives).
    Mfprc(Box<EvalConfig>),
    /// A standard test problem (all objectives minimised).
    TestProblem(TestProblemSpec),
}

impl Default for EvaluationSpec {
    fn default() -> EvaluationSpec {
        EvaluationSpec::Mfprc(Box::default())
    }
}

/// A test problem from `mfprc_nsga2::problems`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TestProblemSpec {
    /// `zdt1` .. `dtlz7`.
    pub problem: String,
    /// Objectives of a DTLZ problem (default 3); must be 2 or absent for ZDT.
    #[serde(default)]
    pub n_obj: Option<usize>,
    /// Time a worker spends per evaluation, ms (a stand-in for an expensive simulation).
    #[serde(default)]
    pub cost_ms: u32,
}

impl TestProblemSpec {
    /// The problem it names, if it exists.
    pub fn problem(&self) -> Option<mfprc_nsga2::problems::Problem> {
        mfprc_nsga2::problems::problem(&self.problem, self.n_obj)
    }
}

/// Why a run spec was refused: the dotted field it is about and what is wrong.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
#[error("invalid run spec: `{field}` {reason}")]
pub struct SpecError {
    pub field: String,
    pub reason: String,
}

impl SpecError {
    pub(crate) fn new(field: impl Into<String>, reason: impl Into<String>) -> SpecError {
        SpecError {
            field: field.into(),
            reason: reason.into(),
        }
    }
}

impl RunSpec {
    /// Parses and validates a run spec from TOML (omitted keys take their defaults).
    pub fn from_toml_str(text: &str) -> Result<RunSpec, SpecError> {
        let mut value: toml::Table = toml::from_str(text).map_err(|e| {
            SpecError::new(
                "spec",
                format!("is not valid TOML: {}", e.to_string().trim()),
            )
        })?;
        check_finite(&value)?;
        // Every omitted key takes the paper's value, the evaluation's kind included.
        let kind_given = match value.get_mut("evaluation") {
            Some(toml::Value::Table(t)) if !t.contains_key("kind") => {
                t.insert("kind".into(), toml::Value::String("mfprc".into()));
                false
            }
            _ => true,
        };
        // Errors inside the evaluation (an internally tagged enum) carry no position:
        // parse it on its own to name the field.
        if let Some(e) = evaluation_error(&value) {
            return Err(e);
        }
        // Parsing the text directly gives errors with positions, hence field names.
        if kind_given && let Err(e) = toml::from_str::<RunSpec>(text) {
            let mut err = parse_error(&e, Some(&value));
            if err.field == "spec" {
                err = text_error(&e, text);
            }
            return Err(err);
        }
        RunSpec::from_table(value)
    }

    /// Parses and validates a run spec from a TOML table.
    pub fn from_table(table: toml::Table) -> Result<RunSpec, SpecError> {
        let spec: RunSpec = toml::Value::Table(table.clone())
            .try_into()
            .map_err(|e: toml::de::Error| parse_error(&e, Some(&table)))?;
        // serde refuses unknown keys where a type says so; some nested settings types
        // (ridge, classifier, algorithm) do not, so compare the keys given with the keys the
        // parsed spec has.
        let canonical = toml::Table::try_from(&spec)
            .map_err(|e| SpecError::new("spec", format!("does not serialise: {e}")))?;
        if let Some(path) = unknown_key(&table, &canonical, "") {
            return Err(SpecError::new(path, "is not a known key"));
        }
        spec.validate()?;
        Ok(spec)
    }

    /// The spec as TOML with every key written out (the form that is stored).
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("a run spec always serialises to toml")
    }

    /// The spec as JSON (lossless floats), for storage and hashing.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("a run spec always serialises to json")
    }

    /// Parses the JSON of [`RunSpec::to_json`] and validates it.
    pub fn from_json(json: &str) -> Result<RunSpec, SpecError> {
        let spec: RunSpec =
            serde_json::from_str(json).map_err(|e| SpecError::new("spec", e.to_string()))?;
        spec.validate()?;
        Ok(spec)
    }

    /// Checks every value; the error names the first bad field.
    pub fn validate(&self) -> Result<(), SpecError> {
        validate_name(&self.name)?;
        let evo = &self.evolution;
        let pop = evo.population_size;
        if !(4..=MAX_POPULATION).contains(&pop) {
            return Err(SpecError::new(
                "evolution.population_size",
                format!("must be in 4..={MAX_POPULATION}, got {pop}"),
            ));
        }
        if !pop.is_multiple_of(2) {
            return Err(SpecError::new(
                "evolution.population_size",
                format!("must be even (offspring are made in pairs), got {pop}"),
            ));
        }
        if !(1..=MAX_GENERATIONS).contains(&evo.generations) {
            return Err(SpecError::new(
                "evolution.generations",
                format!("must be in 1..={MAX_GENERATIONS}, got {}", evo.generations),
            ));
        }
        let total = pop as u64 * (evo.generations as u64 + 1);
        if total > MAX_EVALUATIONS {
            return Err(SpecError::new(
                "evolution.generations",
                format!(
                    "population_size * (generations + 1) = {total} exceeds {MAX_EVALUATIONS} evaluations"
                ),
            ));
        }
        if let Err(e) = evo.preset.algorithm().validate() {
            return Err(SpecError::new("evolution.preset", e.to_string()));
        }
        match &self.evaluation {
            EvaluationSpec::Mfprc(config) => {
                config.validate().map_err(|e| {
                    SpecError::new(format!("evaluation.{}", e.field), e.reason.clone())
                })?;
                if config.plan.as_ref().is_some_and(|p| p.gene_count() == 0) {
                    return Err(SpecError::new(
                        "evaluation.plan",
                        "fixes every target: an evolution needs a free one (omit its a, omega, phi and b)",
                    ));
                }
            }
            EvaluationSpec::TestProblem(tp) => {
                if mfprc_nsga2::problems::problem(&tp.problem, None).is_none() {
                    return Err(SpecError::new(
                        "evaluation.problem",
                        format!(
                            "must be one of {}, got `{}`",
                            mfprc_nsga2::problems::PROBLEM_NAMES.join(", "),
                            tp.problem
                        ),
                    ));
                }
                if tp.problem().is_none() {
                    let n = tp.n_obj.map_or("absent".to_string(), |n| n.to_string());
                    return Err(SpecError::new(
                        "evaluation.n_obj",
                        format!(
                            "{n} is impossible for {} (ZDT problems have exactly 2 objectives, DTLZ at least 2)",
                            tp.problem
                        ),
                    ));
                }
                if tp.n_obj.is_some_and(|m| m > 10) {
                    return Err(SpecError::new("evaluation.n_obj", "must be at most 10"));
                }
                if tp.cost_ms > MAX_COST_MS {
                    return Err(SpecError::new(
                        "evaluation.cost_ms",
                        format!("must be at most {MAX_COST_MS}, got {}", tp.cost_ms),
                    ));
                }
            }
        }
        if evo.reference_point.is_some() && !hypervolume_affordable(pop, self.n_objectives()) {
            return Err(SpecError::new(
                "evolution.reference_point",
                format!(
                    "asks for the exact hypervolume of {pop} points in {} objectives every generation, \
                     which costs about N^(M-2) log N > {MAX_HYPERVOLUME_COST:e} steps: omit it (no hypervolume \
                     is reported then) or use fewer objectives or a smaller population",
                    self.n_objectives()
                ),
            ));
        }
        if let Some(r) = &evo.reference_point {
            let m = self.n_objectives();
            if r.len() != m {
                return Err(SpecError::new(
                    "evolution.reference_point",
                    format!("needs {m} values (one per objective), got {}", r.len()),
                ));
            }
            if r.iter().any(|x| !x.is_finite()) {
                return Err(SpecError::new(
                    "evolution.reference_point",
                    "must be finite",
                ));
            }
        }
        self.engine_config()
            .validate()
            .map_err(|e| SpecError::new("evolution", e.to_string()))?;
        Ok(())
    }

    /// Number of objectives of an evaluation.
    pub fn n_objectives(&self) -> usize {
        match &self.evaluation {
            EvaluationSpec::Mfprc(_) => 3,
            EvaluationSpec::TestProblem(tp) => tp.problem().map_or(0, |p| p.n_obj()),
        }
    }

    /// The objectives' names, in order.
    pub fn objective_names(&self) -> Vec<String> {
        match &self.evaluation {
            EvaluationSpec::Mfprc(_) => MFPRC_OBJECTIVES.map(String::from).to_vec(),
            EvaluationSpec::TestProblem(_) => {
                (1..=self.n_objectives()).map(|i| format!("f{i}")).collect()
            }
        }
    }

    /// The NSGA-II configuration of the run (valid once the spec is).
    pub fn engine_config(&self) -> EngineConfig {
        let (bounds, directions, reference) = match &self.evaluation {
            EvaluationSpec::Mfprc(config) => {
                let (lower, upper) = config.gene_bounds();
                (
                    Bounds { lower, upper },
                    vec![Direction::Maximize; 3],
                    Fitness::WORST.to_array().to_vec(),
                )
            }
            EvaluationSpec::TestProblem(tp) => match tp.problem() {
                Some(p) => (p.bounds().clone(), p.directions(), p.reference_point()),
                None => (
                    Bounds {
                        lower: Vec::new(),
                        upper: Vec::new(),
                    },
                    Vec::new(),
                    Vec::new(),
                ),
            },
        };
        EngineConfig {
            bounds,
            directions,
            population_size: self.evolution.population_size,
            generations: self.evolution.generations,
            preset: self.evolution.preset.clone(),
            seed: self.seed,
            // The default reference is dropped where the exact hypervolume would stall the
            // coordinator (an explicit one is refused by `validate` there).
            reference_point: self.evolution.reference_point.clone().or_else(|| {
                hypervolume_affordable(self.evolution.population_size, reference.len())
                    .then_some(reference)
            }),
        }
    }

    /// Evaluations of the whole run.
    pub fn total_evaluations(&self) -> u64 {
        self.evolution.population_size as u64 * (self.evolution.generations as u64 + 1)
    }
}

/// Largest estimated cost (elementary steps) of one exact hypervolume computation.
pub const MAX_HYPERVOLUME_COST: f64 = 1e8;

/// Whether the exact hypervolume of `n` points in `m` objectives (`O(N^(M-2) log N)` for
/// M > 3, `O(N log N)` below) stays within [`MAX_HYPERVOLUME_COST`].
pub fn hypervolume_affordable(n: usize, m: usize) -> bool {
    let n = n.max(2) as f64;
    let cost = n.powi(m.saturating_sub(2).max(1) as i32) * n.log2();
    cost <= MAX_HYPERVOLUME_COST
}

/// The first non-finite float of a spec (`nan`, `inf` are legal TOML), as a field error.
pub(crate) fn check_finite(table: &toml::Table) -> Result<(), SpecError> {
    fn walk(value: &toml::Value, path: &str) -> Option<(String, f64)> {
        match value {
            toml::Value::Float(x) if !x.is_finite() => Some((path.to_string(), *x)),
            toml::Value::Table(t) => t.iter().find_map(|(k, v)| {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                walk(v, &p)
            }),
            toml::Value::Array(items) => items
                .iter()
                .enumerate()
                .find_map(|(i, v)| walk(v, &format!("{path}[{i}]"))),
            _ => None,
        }
    }
    match walk(&toml::Value::Table(table.clone()), "") {
        Some((path, x)) => Err(SpecError::new(
            path,
            format!("must be a finite number, got {x}"),
        )),
        None => Ok(()),
    }
}

/// The evaluation table parsed on its own, by kind, so an error names its inner field.
fn evaluation_error(table: &toml::Table) -> Option<SpecError> {
    let eval = table.get("evaluation")?.as_table()?;
    let mut inner = eval.clone();
    let kind = inner.remove("kind")?;
    let text = toml::to_string(&inner).ok()?;
    let error = match kind.as_str()? {
        "mfprc" => toml::from_str::<EvalConfig>(&text).err(),
        "test_problem" => toml::from_str::<TestProblemSpec>(&text).err(),
        _ => None,
    }?;
    let mut e = parse_error(&error, Some(&inner));
    if e.field == "spec" {
        e = text_error(&error, &text);
    }
    e.field = if e.field == "spec" {
        "evaluation".to_string()
    } else {
        format!("evaluation.{}", e.field)
    };
    Some(e)
}

/// Checks a run name (evolution or study).
pub(crate) fn validate_name(name: &str) -> Result<(), SpecError> {
    if name.chars().count() > MAX_NAME_LEN {
        return Err(SpecError::new(
            "name",
            format!("is longer than {MAX_NAME_LEN} characters"),
        ));
    }
    if name.chars().any(char::is_control) {
        return Err(SpecError::new("name", "contains control characters"));
    }
    Ok(())
}

/// A TOML error as a [`SpecError`]: the field is the unknown key serde names (as a dotted
/// path when `given` has it), else `spec`; the reason is serde's message.
pub(crate) fn parse_error(e: &toml::de::Error, given: Option<&toml::Table>) -> SpecError {
    let message = e.message().trim().to_string();
    let field = message
        .strip_prefix("unknown field `")
        .and_then(|rest| rest.split('`').next())
        .map(|key| {
            given
                .and_then(|t| find_key(t, key, ""))
                .unwrap_or_else(|| key.to_string())
        })
        .unwrap_or_else(|| "spec".to_string());
    SpecError::new(field, message)
}

/// A TOML error with a position: the field is the dotted key at that position.
pub(crate) fn text_error(e: &toml::de::Error, text: &str) -> SpecError {
    let message = e.message().trim().to_string();
    let field = e
        .span()
        .and_then(|span| key_at(text, span.start))
        .unwrap_or_else(|| "spec".to_string());
    SpecError::new(field, message)
}

/// The dotted key whose line holds byte `offset` of `text` (with its `[table]` prefix).
fn key_at(text: &str, offset: usize) -> Option<String> {
    let before = text.get(..offset.min(text.len()))?;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[line_start..]
        .find('\n')
        .map_or(text.len(), |i| line_start + i);
    let line = text[line_start..line_end].trim();
    let header = |l: &str| {
        let l = l.trim();
        (l.starts_with('[') && !l.starts_with("[["))
            .then(|| l.trim_matches(|c| c == '[' || c == ']').trim().to_string())
    };
    let table = text[..line_start].lines().rev().find_map(header);
    if let Some(h) = header(line) {
        return Some(h);
    }
    let key = line.split('=').next()?.trim().trim_matches('"');
    if key.is_empty() {
        return table;
    }
    Some(match table {
        Some(t) if !t.is_empty() => format!("{t}.{key}"),
        _ => key.to_string(),
    })
}

/// The dotted path of the first key called `key` in `table` (depth first).
fn find_key(table: &toml::Table, key: &str, prefix: &str) -> Option<String> {
    for (k, v) in table {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        if k == key {
            return Some(path);
        }
        if let toml::Value::Table(t) = v
            && let Some(p) = find_key(t, key, &path)
        {
            return Some(p);
        }
    }
    None
}

/// The dotted path of the first key in `given` that `known` lacks.
pub(crate) fn unknown_key(
    given: &toml::Table,
    known: &toml::Table,
    prefix: &str,
) -> Option<String> {
    for (key, value) in given {
        let path = if prefix.is_empty() {
            key.clone()
        } else {
            format!("{prefix}.{key}")
        };
        match known.get(key) {
            None => return Some(path),
            Some(known_value) => {
                if let (toml::Value::Table(g), toml::Value::Table(k)) = (value, known_value)
                    && let Some(p) = unknown_key(g, k, &path)
                {
                    return Some(p);
                }
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_finite_floats_are_refused_with_their_field() {
        let e = RunSpec::from_toml_str(
            "[evaluation]\nkind = \"mfprc\"\n[evaluation.classifier]\nthreshold = nan\n",
        )
        .unwrap_err();
        assert_eq!(e.field, "evaluation.classifier.threshold", "{e}");
        assert!(e.reason.contains("finite"), "{e}");
        let e =
            RunSpec::from_toml_str("[evolution]\nreference_point = [0.0, inf, 1.0]\n").unwrap_err();
        assert_eq!(e.field, "evolution.reference_point[1]", "{e}");
    }

    #[test]
    fn an_evaluation_table_without_kind_is_the_paper_kind() {
        let spec = RunSpec::from_toml_str("[evaluation]\nopen_loop_steps = 1000\n").unwrap();
        assert!(matches!(spec.evaluation, EvaluationSpec::Mfprc(_)));
        let e = RunSpec::from_toml_str("[evaluation]\nopen_loop_steps = \"many\"\n").unwrap_err();
        assert_eq!(e.field, "evaluation.open_loop_steps", "{e}");
        let e = RunSpec::from_toml_str(
            "[evaluation]\nkind = \"test_problem\"\nproblem = \"zdt1\"\ncost_ms = -1\n",
        )
        .unwrap_err();
        assert_eq!(e.field, "evaluation.cost_ms", "{e}");
    }

    #[test]
    fn impossible_objective_counts_read_as_numbers() {
        let e = RunSpec::from_toml_str(
            "[evaluation]\nkind = \"test_problem\"\nproblem = \"zdt1\"\nn_obj = 5\n",
        )
        .unwrap_err();
        assert_eq!(e.field, "evaluation.n_obj");
        assert!(e.reason.starts_with("5 is impossible"), "{e}");
        assert!(!e.to_string().contains("Some("), "{e}");
    }

    #[test]
    fn hypervolume_is_bounded() {
        let many = "[evolution]\npopulation_size = 1000\n[evaluation]\nkind = \"test_problem\"\nproblem = \"dtlz2\"\nn_obj = 8\n";
        let spec = RunSpec::from_toml_str(many).unwrap();
        assert_eq!(
            spec.engine_config().reference_point,
            None,
            "no hypervolume then"
        );
        let explicit = many.replace(
            "population_size = 1000\n",
            "population_size = 1000\nreference_point = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]\n",
        );
        let e = RunSpec::from_toml_str(&explicit).unwrap_err();
        assert_eq!(e.field, "evolution.reference_point");
        let small = RunSpec::from_toml_str(
            "[evaluation]\nkind = \"test_problem\"\nproblem = \"dtlz2\"\nn_obj = 4\n",
        )
        .unwrap();
        assert!(small.engine_config().reference_point.is_some());
    }

    #[test]
    fn empty_spec_is_the_paper() {
        let spec = RunSpec::from_toml_str("").unwrap();
        assert_eq!(spec, RunSpec::default());
        assert_eq!(spec.total_evaluations(), 64 * 101);
        assert_eq!(spec.n_objectives(), 3);
    }

    #[test]
    fn round_trips_through_toml_and_json() {
        let text = r#"
            seed = 7
            [evolution]
            population_size = 8
            generations = 3
            [evaluation]
            kind = "mfprc"
            open_loop_steps = 300
            closed_loop_steps = 300
        "#;
        let spec = RunSpec::from_toml_str(text).unwrap();
        let again = RunSpec::from_toml_str(&spec.to_toml_string()).unwrap();
        assert_eq!(spec, again);
        assert_eq!(RunSpec::from_json(&spec.to_json()).unwrap(), spec);
    }

    #[test]
    fn the_robot_file_fits_into_a_spec() {
        let robot: toml::Table =
            toml::from_str(include_str!("../../../robots/default.toml")).unwrap();
        let mut t: toml::Table =
            toml::from_str("[evaluation]\nkind = \"mfprc\"\nopen_loop_steps = 300\n").unwrap();
        t["evaluation"]
            .as_table_mut()
            .unwrap()
            .insert("robot".into(), toml::Value::Table(robot));
        let spec = RunSpec::from_table(t).unwrap();
        let EvaluationSpec::Mfprc(config) = &spec.evaluation else {
            panic!("mfprc")
        };
        assert_eq!(config.robot, mfprc_tensegrity::RobotSpec::default());
    }

    #[test]
    fn test_problem_spec() {
        let spec = RunSpec::from_toml_str(
            "[evaluation]\nkind = \"test_problem\"\nproblem = \"dtlz2\"\nn_obj = 3\n",
        )
        .unwrap();
        assert_eq!(spec.n_objectives(), 3);
        assert_eq!(spec.objective_names(), ["f1", "f2", "f3"]);
    }

    fn field_of(text: &str) -> String {
        RunSpec::from_toml_str(text).unwrap_err().field
    }

    #[test]
    fn type_errors_name_the_field() {
        assert_eq!(field_of("seed = \"one\""), "seed");
        assert_eq!(
            field_of("[evolution]\npopulation_size = -8"),
            "evolution.population_size"
        );
        assert_eq!(
            field_of("[evolution]\npreset = \"fancy\""),
            "evolution.preset"
        );
        assert!(field_of("[evaluation]\nkind = \"teleport\"").starts_with("evaluation"));
        assert_eq!(field_of("this is not toml"), "spec");
    }

    #[test]
    fn errors_name_the_field() {
        assert_eq!(field_of("bogus = 1"), "bogus");
        assert_eq!(field_of("[evolution]\nmutation = 1"), "evolution.mutation");
        assert_eq!(
            field_of("[evolution]\npopulation_size = 7"),
            "evolution.population_size"
        );
        assert_eq!(
            field_of(
                "[evaluation]\nkind = \"mfprc\"\nridge = { beta = 0.01, bias = false, x = 1 }"
            ),
            "evaluation.ridge.x"
        );
        assert_eq!(
            field_of("[evaluation]\nkind = \"mfprc\"\nopen_loop_steps = 1000000000"),
            "evaluation.open_loop_steps"
        );
        assert_eq!(
            field_of("[evaluation]\nkind = \"mfprc\"\n[evaluation.robot.bars]\nlength = -1.0"),
            "evaluation.robot"
        );
        assert_eq!(
            field_of("[evaluation]\nkind = \"mfprc\"\n[evaluation.robot]\nwheels = 4"),
            "evaluation.robot.wheels"
        );
    }
}
