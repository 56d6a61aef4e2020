//! A run spec from a TOML file and flags ([`SpecArgs`], flags win): what `mfprc submit` and
//! `mfprc evolve` send, assembled as TOML and checked by `mfprc_runs::RunPlan`.

use std::path::PathBuf;

use anyhow::Context;

/// A run spec from a file and flags (flags win).
#[derive(Debug, Clone, clap::Args)]
pub struct SpecArgs {
    /// Run spec (TOML); omitted: the paper's run (64 x 100 generations, full MF-PRC).
    pub spec: Option<PathBuf>,
    /// Small settings for a laptop: population 16, 8 generations, T = Tc = 1000 steps.
    #[arg(long)]
    pub quick: bool,
    /// Run name.
    #[arg(long)]
    pub name: Option<String>,
    /// Seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Population size (even).
    #[arg(long)]
    pub population: Option<i64>,
    /// Generations after the initial population.
    #[arg(long)]
    pub generations: Option<i64>,
    /// NSGA-II preset: paper or default.
    #[arg(long)]
    pub preset: Option<String>,
    /// Open-loop and closed-loop steps (T = Tc).
    #[arg(long)]
    pub steps: Option<i64>,
    /// Stop each closed loop that has settled or recurs and continue it from its attractor
    /// (`[evaluation.early_stop]` with its defaults; docs/evolution.md).
    #[arg(long)]
    pub early_stop: bool,
    /// Robot spec (TOML, see robots/default.toml), inlined into the run spec.
    #[arg(long)]
    pub robot: Option<PathBuf>,
    /// Training plan (TOML, see plans/): its free targets are the genome, its objectives the
    /// plan's (docs/plans.md); inlined into the run spec.
    #[arg(long)]
    pub plan: Option<PathBuf>,
    /// Evaluate a test problem (zdt1 .. dtlz7) instead of MF-PRC.
    #[arg(long)]
    pub problem: Option<String>,
    /// Objectives of a DTLZ problem.
    #[arg(long, requires = "problem")]
    pub n_obj: Option<i64>,
    /// Artificial cost of a test-problem evaluation, ms.
    #[arg(long, requires = "problem")]
    pub cost_ms: Option<i64>,
    /// Any key, e.g. `--set evaluation.ridge.beta=0.02` (the value is TOML; bare words are strings).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
}

fn table_at<'a>(table: &'a mut toml::Table, key: &str) -> anyhow::Result<&'a mut toml::Table> {
    let v = table
        .entry(key.to_string())
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    v.as_table_mut()
        .with_context(|| format!("`{key}` in the run spec is not a table"))
}

impl SpecArgs {
    /// The spec as a TOML table: the file, the `--quick` preset, then the flags.
    pub fn table(&self) -> anyhow::Result<toml::Table> {
        let mut t: toml::Table = match &self.spec {
            Some(path) => {
                let text = std::fs::read_to_string(path)
                    .with_context(|| format!("reading {}", path.display()))?;
                toml::from_str(&text).with_context(|| format!("parsing {}", path.display()))?
            }
            None => toml::Table::new(),
        };
        if self.quick {
            let evo = table_at(&mut t, "evolution")?;
            evo.insert("population_size".into(), 16.into());
            evo.insert("generations".into(), 8.into());
            let ev = table_at(&mut t, "evaluation")?;
            if !ev.contains_key("kind") {
                ev.insert("kind".into(), "mfprc".into());
            }
            if ev.get("kind").and_then(|k| k.as_str()) == Some("mfprc") {
                ev.insert("open_loop_steps".into(), 1000.into());
                ev.insert("closed_loop_steps".into(), 1000.into());
            }
        }
        if let Some(v) = &self.name {
            t.insert("name".into(), v.clone().into());
        }
        if let Some(v) = self.seed {
            let v = i64::try_from(v).context("--seed must fit a TOML integer (below 2^63)")?;
            t.insert("seed".into(), v.into());
        }
        if let Some(v) = self.population {
            table_at(&mut t, "evolution")?.insert("population_size".into(), v.into());
        }
        if let Some(v) = self.generations {
            table_at(&mut t, "evolution")?.insert("generations".into(), v.into());
        }
        if let Some(v) = &self.preset {
            table_at(&mut t, "evolution")?.insert("preset".into(), v.clone().into());
        }
        if let Some(p) = &self.problem {
            let ev = table_at(&mut t, "evaluation")?;
            ev.clear();
            ev.insert("kind".into(), "test_problem".into());
            ev.insert("problem".into(), p.clone().into());
            if let Some(m) = self.n_obj {
                ev.insert("n_obj".into(), m.into());
            }
            if let Some(c) = self.cost_ms {
                ev.insert("cost_ms".into(), c.into());
            }
        }
        if let Some(v) = self.steps {
            let ev = table_at(&mut t, "evaluation")?;
            ev.entry("kind").or_insert_with(|| "mfprc".into());
            ev.insert("open_loop_steps".into(), v.into());
            ev.insert("closed_loop_steps".into(), v.into());
        }
        if self.early_stop {
            let ev = table_at(&mut t, "evaluation")?;
            ev.entry("kind").or_insert_with(|| "mfprc".into());
            ev.entry("early_stop")
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        }
        if let Some(path) = &self.robot {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading the robot spec {}", path.display()))?;
            let mut robot: toml::Table = toml::from_str(&text)
                .with_context(|| format!("parsing the robot spec {}", path.display()))?;
            // A structure's file: its `[structure]` is the evaluation's, the rest its robot.
            let structure = robot.remove("structure");
            let ev = table_at(&mut t, "evaluation")?;
            ev.entry("kind").or_insert_with(|| "mfprc".into());
            ev.insert("robot".into(), toml::Value::Table(robot));
            if let Some(structure) = structure {
                ev.insert("structure".into(), structure);
            }
        }
        if let Some(path) = &self.plan {
            let plan = crate::plan_file::load_plan(path)?;
            let value = toml::Value::try_from(&plan).context("the plan as TOML")?;
            let ev = table_at(&mut t, "evaluation")?;
            ev.entry("kind").or_insert_with(|| "mfprc".into());
            ev.insert("plan".into(), value);
        }
        for set in &self.sets {
            let (key, value) = set
                .split_once('=')
                .with_context(|| format!("--set {set}: expected KEY=VALUE"))?;
            let value: toml::Value = toml::from_str::<toml::Table>(&format!("v = {value}"))
                .map(|mut t| t.remove("v").expect("parsed"))
                .unwrap_or_else(|_| toml::Value::String(value.to_string()));
            let mut parts: Vec<&str> = key.split('.').collect();
            let last = parts.pop().context("--set with an empty key")?;
            let mut cur = &mut t;
            for p in parts {
                cur = table_at(cur, p)?;
            }
            cur.insert(last.to_string(), value);
        }
        Ok(t)
    }

    /// The spec as TOML text.
    pub fn text(&self) -> anyhow::Result<String> {
        Ok(toml::to_string(&self.table()?)?)
    }
}

#[cfg(test)]
mod tests {
    use super::SpecArgs;
    use clap::Parser;
    use mfprc_runs::{EvaluationSpec, RunSpec};

    #[derive(Parser)]
    struct Flags {
        #[command(flatten)]
        spec: SpecArgs,
    }

    fn spec(args: &[&str]) -> RunSpec {
        let flags = Flags::parse_from(std::iter::once("mfprc").chain(args.iter().copied()));
        RunSpec::from_toml_str(&flags.spec.text().unwrap()).unwrap()
    }

    fn early_stop(spec: &RunSpec) -> Option<mfprc_reservoir::EarlyStop> {
        match &spec.evaluation {
            EvaluationSpec::Mfprc(config) => config.early_stop,
            EvaluationSpec::TestProblem(_) => panic!("an MF-PRC run"),
        }
    }

    #[test]
    fn early_stop_is_the_evaluations_and_off_unless_asked() {
        assert_eq!(early_stop(&spec(&["--steps", "3000"])), None);
        assert_eq!(
            early_stop(&spec(&["--steps", "3000", "--early-stop"])),
            Some(mfprc_reservoir::EarlyStop::default())
        );
        // A field set beside the flag is kept, and a bad one is refused by name.
        let tuned = spec(&[
            "--early-stop",
            "--set",
            "evaluation.early_stop.min_steps=3000",
        ]);
        assert_eq!(early_stop(&tuned).unwrap().min_steps, 3000);
        let flags = Flags::parse_from([
            "mfprc",
            "--early-stop",
            "--set",
            "evaluation.early_stop.check_every=0",
        ]);
        let err = RunSpec::from_toml_str(&flags.spec.text().unwrap()).unwrap_err();
        assert!(err.to_string().contains("check_every"), "{err}");
    }
}
