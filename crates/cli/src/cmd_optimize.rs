//! `mfprc optimize`: NSGA-II presets on standard test problems (owned by the nsga2 work).
//!
//! Runs one preset on one named problem for one seed, writes the final population's
//! objectives as CSV (header `f1,f2[,f3...]`) so anyone can score the engine with their own
//! tools, and prints the final hypervolume against the problem's standard reference point
//! and the wall time.

use anyhow::{Context, bail};
use mfprc_nsga2::problems::{PROBLEM_NAMES, problem};
use mfprc_nsga2::{Engine, EngineConfig, Outcome, Preset, hypervolume, run_serial};
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

/// Which preset `mfprc optimize` runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum PresetArg {
    /// The paper's DEAP setup (Appendix B), as DEAP 1.4.4 runs it.
    Paper,
    /// The engine's stronger default.
    Default,
}

/// Arguments of `mfprc optimize`.
#[derive(Debug, clap::Args)]
pub struct OptimizeArgs {
    /// Test problem: zdt1, zdt2, zdt3, zdt4, zdt6, dtlz1 ... dtlz7.
    #[arg(long)]
    problem: String,
    /// Operator preset.
    #[arg(long, value_enum, default_value_t = PresetArg::Default)]
    preset: PresetArg,
    /// Seed of the run (the whole run follows from it).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Population size (parents and offspring per generation).
    #[arg(long, default_value_t = 64)]
    pop: usize,
    /// Generations after the initial population (pop * (generations + 1) evaluations).
    #[arg(long, default_value_t = 100)]
    generations: u32,
    /// Number of objectives of a DTLZ problem (ZDT problems have 2).
    #[arg(long)]
    objectives: Option<usize>,
    /// Hypervolume reference point, comma-separated; default: the problem's standard one.
    #[arg(long, value_delimiter = ',')]
    reference: Option<Vec<f64>>,
    /// CSV of the final population's objectives; "-" for standard output.
    #[arg(long, default_value = "front.csv")]
    out: PathBuf,
    /// Write only the final non-dominated members instead of the whole population.
    #[arg(long)]
    front_only: bool,
    /// Also write per-generation statistics as CSV to this file.
    #[arg(long)]
    history: Option<PathBuf>,
}

fn open(path: &PathBuf) -> std::io::Result<Box<dyn Write>> {
    if path.as_os_str() == "-" {
        return Ok(Box::new(std::io::stdout().lock()));
    }
    Ok(Box::new(std::io::BufWriter::new(std::fs::File::create(
        path,
    )?)))
}

pub fn run(args: OptimizeArgs) -> anyhow::Result<()> {
    let Some(p) = problem(&args.problem, args.objectives) else {
        bail!(
            "unknown problem {:?} (with {:?} objectives); known: {}",
            args.problem,
            args.objectives,
            PROBLEM_NAMES.join(", ")
        );
    };
    let reference = args
        .reference
        .clone()
        .unwrap_or_else(|| p.reference_point());
    if reference.len() != p.n_obj() {
        bail!(
            "reference point has {} values, {} has {} objectives",
            reference.len(),
            p.name(),
            p.n_obj()
        );
    }
    let preset = match args.preset {
        PresetArg::Paper => Preset::Paper,
        PresetArg::Default => Preset::Default,
    };
    let config = EngineConfig::paper(p.bounds().clone(), p.directions(), args.seed)
        .with_preset(preset)
        .with_population_size(args.pop)
        .with_generations(args.generations)
        .with_reference_point(reference.clone());
    let mut engine = Engine::new(config).context("invalid run configuration")?;

    let start = Instant::now();
    run_serial(&mut engine, |x| Outcome::Objectives(p.evaluate(x)))?;
    let wall = start.elapsed().as_secs_f64();

    let members: Vec<&[f64]> = engine
        .population()
        .iter()
        .filter(|i| !args.front_only || i.rank == 0)
        .filter_map(|i| i.objectives())
        .collect();
    let write_csv = || -> std::io::Result<()> {
        let mut out = open(&args.out)?;
        let header: Vec<String> = (1..=p.n_obj()).map(|j| format!("f{j}")).collect();
        writeln!(out, "{}", header.join(","))?;
        for f in &members {
            let row: Vec<String> = f.iter().map(|v| format!("{v:?}")).collect();
            writeln!(out, "{}", row.join(","))?;
        }
        out.flush()
    };
    match write_csv() {
        // A closed pipe (e.g. `| head`) is not an error.
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {}
        r => r.with_context(|| format!("cannot write {}", args.out.display()))?,
    }

    if let Some(path) = &args.history {
        let mut h = open(path).with_context(|| format!("cannot create {}", path.display()))?;
        let mut cols = vec![
            "generation".to_string(),
            "evaluations".into(),
            "failed".into(),
            "front_size".into(),
        ];
        for j in 1..=p.n_obj() {
            for s in ["min", "mean", "max", "std"] {
                cols.push(format!("f{j}_{s}"));
            }
        }
        cols.push("hypervolume".into());
        writeln!(h, "{}", cols.join(","))?;
        for g in engine.history() {
            let mut row = vec![
                g.generation.to_string(),
                g.evaluations.to_string(),
                g.failed.to_string(),
                g.front_size.to_string(),
            ];
            for s in &g.objectives {
                row.extend(
                    [s.min, s.mean, s.max, s.std]
                        .iter()
                        .map(|v| format!("{v:?}")),
                );
            }
            row.push(g.hypervolume.map(|v| format!("{v:?}")).unwrap_or_default());
            writeln!(h, "{}", row.join(","))?;
        }
        h.flush()?;
    }

    let front_members = engine.pareto_front();
    let front: Vec<&[f64]> = front_members
        .iter()
        .filter_map(|i| i.objectives())
        .collect();
    let hv = hypervolume(&front, &reference);
    let summary = format!(
        "{} ({} genes, {} objectives), preset {:?}, seed {}: {} evaluations, front {} of {}, \
         hypervolume {hv:.6} (reference {reference:?}{}), wall {wall:.3} s",
        p.name(),
        p.n_var(),
        p.n_obj(),
        args.preset,
        args.seed,
        engine.evaluations(),
        front.len(),
        engine.population().len(),
        p.true_front_hypervolume()
            .map(|t| format!(", true front {t:.6}"))
            .unwrap_or_default(),
    );
    if args.out.as_os_str() == "-" {
        eprintln!("{summary}");
    } else {
        println!("{summary}");
        println!("wrote {}", args.out.display());
    }
    Ok(())
}
