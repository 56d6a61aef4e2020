//! Figures of an evolution (the paper's Fig. 2), drawn with the same panels as the studies:
//! each objective's population mean +- std and best per generation (Fig. 2(d)), the
//! hypervolume per generation, the final population's objectives as pairwise scatter plots
//! coloured by non-domination rank, and each gene's spread per generation (over the
//! candidates evaluated in that generation).

use mfprc_nsga2::{Direction, GenerationStats, Individual};
use mfprc_runs::{EvaluationRecord, RunResults};

use std::path::Path;

use plotters::prelude::*;

use crate::error::Result;
use crate::panels::*;
use crate::style::*;

/// What the evolution figures are drawn from.
#[derive(Debug, Clone, Copy)]
pub struct EvolutionData<'a> {
    pub title: &'a str,
    pub objective_names: &'a [String],
    pub directions: &'a [Direction],
    pub history: &'a [GenerationStats],
    pub population: &'a [Individual],
    pub evaluations: &'a [EvaluationRecord],
    pub gene_names: &'a [String],
}

/// The names of a run's genes: the 16 Lissajous parameters of an MF-PRC phenotype
/// (`a1`, `omega1`, ...), else `x1`, `x2`, ...
pub fn gene_names(n: usize, is_mfprc: bool) -> Vec<String> {
    if is_mfprc && n == mfprc_reservoir::GENE_COUNT {
        (0..n)
            .filter_map(mfprc_reservoir::Gene::from_index)
            .map(|g| format!("{}{}", g.kind.symbol(), g.channel))
            .collect()
    } else {
        (1..=n).map(|i| format!("x{i}")).collect()
    }
}

/// A run's evolution figures from its results (what `mfprc export` and `mfprc evolve` write,
/// and the dashboard serves): the title names the run, directions come from its spec.
fn with_run_data<T>(results: &RunResults, draw: impl FnOnce(&EvolutionData) -> T) -> T {
    let s = &results.summary;
    let title = if s.name.is_empty() {
        format!("run {}", s.run_id)
    } else {
        format!("run {} {}", s.run_id, s.name)
    };
    let directions = s.directions();
    let n = results.evaluations.first().map_or(0, |e| e.genes.len());
    let names = gene_names(n, s.is_mfprc());
    draw(&EvolutionData {
        title: &title,
        objective_names: &s.objective_names,
        directions: &directions,
        history: &s.history,
        population: &results.population,
        evaluations: &results.evaluations,
        gene_names: &names,
    })
}

/// [`evolution_figures`] of a run's results.
pub fn run_evolution_figures(dir: &Path, results: &RunResults) -> Result<Vec<&'static str>> {
    with_run_data(results, |d| evolution_figures(dir, d))
}

/// [`evolution_figure_svg`] of a run's results.
pub fn run_evolution_figure_svg(stem: &str, results: &RunResults) -> Result<Option<String>> {
    with_run_data(results, |d| evolution_figure_svg(stem, d))
}

/// Most genes drawn in the gene figure (the first ones; all 16 of an MF-PRC phenotype).
const MAX_GENES: usize = 16;
const RANK_COLORS: [RGBColor; 3] = [COLOR_A, COLOR_B, COLOR_FIXED];

/// Writes `objectives`, `hypervolume` (when the run has one), `front` and `genes` (PNG +
/// SVG) in `dir`; returns the stems written.
pub fn evolution_figures(dir: &Path, d: &EvolutionData) -> Result<Vec<&'static str>> {
    evolution_figures_to(&mut Output::Dir(dir), d)
}

/// The SVG text of one evolution figure (`objectives`, `hypervolume`, `front` or `genes`);
/// `None` when the run has no such figure (no hypervolume, an empty population, or an
/// unknown name). What the dashboard serves.
pub fn evolution_figure_svg(stem: &str, d: &EvolutionData) -> Result<Option<String>> {
    let mut out = Output::Svg {
        stem: stem.to_string(),
        svg: None,
    };
    evolution_figures_to(&mut out, d)?;
    Ok(match out {
        Output::Svg { svg, .. } => svg,
        Output::Dir(_) => None,
    })
}

fn evolution_figures_to(out: &mut Output, d: &EvolutionData) -> Result<Vec<&'static str>> {
    let mut written = Vec::new();
    let generation = |s: &GenerationStats| s.generation as f64;
    // Integer tick labels only where ticks fall on whole generations.
    let integer_generations = d.history.len() > 6;
    // Fig. 2(d): mean +- std and best of each objective.
    let mut panels = Vec::new();
    for (i, name) in d.objective_names.iter().enumerate() {
        let stats: Vec<(f64, &mfprc_nsga2::ObjectiveStats)> = d
            .history
            .iter()
            .filter_map(|s| s.objectives.get(i).map(|o| (generation(s), o)))
            .collect();
        let maximize = d.directions.get(i) == Some(&Direction::Maximize);
        let best: Vec<(f64, f64)> = stats
            .iter()
            .map(|(g, o)| (*g, if maximize { o.max } else { o.min }))
            .collect();
        let band = |sign: f64| -> Vec<(f64, f64)> {
            stats
                .iter()
                .map(|(g, o)| (*g, o.mean + sign * o.std))
                .collect()
        };
        let mut upper = Curve::line("mean +- std", band(1.0), COLOR_A);
        upper.alpha = 0.45;
        let mut lower = Curve::line("", band(-1.0), COLOR_A);
        lower.alpha = 0.45;
        let mut mean = Curve::line(
            "mean",
            stats.iter().map(|(g, o)| (*g, o.mean)).collect(),
            COLOR_A,
        );
        mean.width = 2;
        let mut best = Curve::line(
            if maximize { "best (max)" } else { "best (min)" },
            best,
            COLOR_B,
        );
        best.width = 2;
        panels.push(Panel {
            title: name.clone(),
            x_label: "generation".into(),
            y_label: name.clone(),
            curves: vec![upper, lower, mean, best],
            integer_x_labels: true,
            ..Panel::default()
        });
    }
    out.put(
        "objectives",
        &Grid {
            title: format!(
                "{}: objectives of the population per generation (cf. the paper's Fig. 2(d))",
                d.title
            ),
            rows: vec![Row {
                title: None,
                panels,
            }],
            panel: (460, 360),
        },
    )?;
    written.push("objectives");
    // Hypervolume per generation.
    let hv: Vec<(f64, f64)> = d
        .history
        .iter()
        .filter_map(|s| Some((generation(s), s.hypervolume?)))
        .collect();
    if !hv.is_empty() {
        // Zero is the right value until a front point dominates the reference point; say so.
        let all_zero = hv.iter().all(|&(_, v)| v == 0.0);
        let mut curve = Curve::line("hypervolume", hv, COLOR_A);
        curve.width = 2;
        out.put_panel(
            "hypervolume",
            format!(
                "{}: hypervolume of the population's front per generation",
                d.title
            ),
            Panel {
                title: if all_zero {
                    "0 in every generation: no front point dominates the reference point yet".into()
                } else {
                    String::new()
                },
                x_label: "generation".into(),
                y_label: "hypervolume".into(),
                curves: vec![curve],
                integer_x_labels: integer_generations,
                ..Panel::default()
            },
            (640, 420),
        )?;
        written.push("hypervolume");
    }
    // The final population, pairwise, coloured by rank.
    let m = d.objective_names.len();
    let pairs: Vec<(usize, usize)> = (0..m)
        .flat_map(|i| (i + 1..m).map(move |j| (i, j)))
        .take(6)
        .collect();
    let mut panels = Vec::new();
    for &(i, j) in &pairs {
        let mut curves = Vec::new();
        let max_rank = d.population.iter().map(|p| p.rank).max().unwrap_or(0);
        for rank in (0..=max_rank).rev() {
            let points: Vec<(f64, f64)> = d
                .population
                .iter()
                .filter(|p| p.rank == rank)
                .filter_map(|p| {
                    let o = p.objectives()?;
                    Some((o[i], o[j]))
                })
                .collect();
            if points.is_empty() {
                continue;
            }
            let color = RANK_COLORS.get(rank).copied().unwrap_or(COLOR_GREY);
            let label = match rank {
                0..=2 => format!("rank {rank}"),
                3 => "rank 3+".into(),
                _ => String::new(),
            };
            let mut c = Curve::line(label, points, color);
            c.dots = true;
            c.width = if rank == 0 { 4 } else { 3 };
            c.alpha = if rank == 0 { 1.0 } else { 0.7 };
            curves.push(c);
        }
        panels.push(Panel {
            title: format!("{} vs {}", d.objective_names[j], d.objective_names[i]),
            x_label: d.objective_names[i].clone(),
            y_label: d.objective_names[j].clone(),
            curves,
            ..Panel::default()
        });
    }
    if !panels.is_empty() {
        out.put(
            "front",
            &Grid {
                title: format!(
                    "{}: final population, coloured by non-domination rank (rank 0 = the front)",
                    d.title
                ),
                rows: vec![Row {
                    title: None,
                    panels,
                }],
                panel: (440, 400),
            },
        )?;
        written.push("front");
    }
    // Each gene's spread per generation.
    let genes = d
        .evaluations
        .first()
        .map_or(0, |e| e.genes.len())
        .min(MAX_GENES);
    if genes > 0 {
        let last = d
            .evaluations
            .iter()
            .map(|e| e.generation)
            .max()
            .unwrap_or(0);
        let mut panels = Vec::new();
        for k in 0..genes {
            let mut mean = Vec::new();
            let mut upper = Vec::new();
            let mut lower = Vec::new();
            let mut dots = Vec::new();
            for g in 0..=last {
                let values: Vec<f64> = d
                    .evaluations
                    .iter()
                    .filter(|e| e.generation == g)
                    .filter_map(|e| e.genes.get(k).copied())
                    .filter(|x| x.is_finite())
                    .collect();
                if values.is_empty() {
                    continue;
                }
                let n = values.len() as f64;
                let mu = values.iter().sum::<f64>() / n;
                let sd = (values.iter().map(|x| (x - mu) * (x - mu)).sum::<f64>() / n).sqrt();
                mean.push((g as f64, mu));
                upper.push((g as f64, mu + sd));
                lower.push((g as f64, mu - sd));
                dots.extend(values.iter().map(|&x| (g as f64, x)));
            }
            let mut cloud = Curve::line("", dots, COLOR_GREY);
            cloud.dots = true;
            cloud.width = 1;
            cloud.alpha = 0.35;
            let mut m = Curve::line("", mean, COLOR_A);
            m.width = 2;
            let mut up = Curve::line("", upper, COLOR_A);
            up.alpha = 0.45;
            let mut lo = Curve::line("", lower, COLOR_A);
            lo.alpha = 0.45;
            panels.push(Panel {
                title: d.gene_names.get(k).cloned().unwrap_or_default(),
                x_label: "generation".into(),
                y_label: String::new(),
                curves: vec![cloud, up, lo, m],
                integer_x_labels: integer_generations,
                ..Panel::default()
            });
        }
        let rows = panels
            .chunks(4)
            .map(|c| Row {
                title: None,
                panels: c.to_vec(),
            })
            .collect();
        out.put(
            "genes",
            &Grid {
                title: format!(
                    "{}: genes of the candidates evaluated per generation (dots), mean +- std",
                    d.title
                ),
                rows,
                panel: (340, 250),
            },
        )?;
        written.push("genes");
    }
    Ok(written)
}
