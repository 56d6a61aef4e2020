//! `mfprc study shock --from a|b`: the minimal critical shock (`mfprc_attractor::shock`), a
//! bisection run as one `shock` study per level (`level-K/`, each resumable like any study),
//! then `shock.csv` (each ray's bracket and destination), `shock-attractors.csv` (each
//! destination's smallest shock), `shock-labels.csv` (the same by label, class and face),
//! `shock.json` (the whole search), the printed summary and
//! `shock.png`.

use std::io::Write;
use std::path::Path;
use std::sync::Arc;

use anyhow::{Context, bail};
use mfprc_attractor::{
    Catalog, CatalogTolerance, ClosedLoopResult, ShockBracket, ShockGrid, ShockSearch, StudyKind,
    StudySpec, Subject, class_code, label_order,
};
use mfprc_figures::{ShockChart, ShockDestination, ShockRayResult};
use mfprc_runs::{EncodedSubject, StudyRun};

use crate::catalog_store::CatalogStore;
use crate::study_files::{StudyRow, create_file, write_study_files};
use crate::study_level::{Cluster, run_level, timing_line};

/// The flags of the shock search (all `shock` only).
#[derive(Debug, Default, clap::Args)]
pub struct ShockArgs {
    /// `shock`: the nodes pushed, e.g. `0,7,11` (default all 12).
    #[arg(long)]
    pub nodes: Option<String>,
    /// `shock`: horizontal push directions per node, evenly spaced azimuths from +x
    /// (default 8, every 45 degrees).
    #[arg(long)]
    pub directions: Option<usize>,
    /// `shock`: the largest impulse tried, N s (default 24).
    #[arg(long)]
    pub max_impulse: Option<f64>,
    /// `shock`: bisection levels after the first, each halving every bracket (default 6).
    #[arg(long)]
    pub bisections: Option<usize>,
    /// `shock`: the closed-loop step before which the push acts (default 1000, as Fig. 6's).
    #[arg(long)]
    pub shock_step: Option<usize>,
}

impl ShockArgs {
    fn any(&self) -> bool {
        self.nodes.is_some()
            || self.directions.is_some()
            || self.max_impulse.is_some()
            || self.bisections.is_some()
            || self.shock_step.is_some()
    }

    /// The grid the flags describe, checked against the loops' `steps`; an error names the
    /// flag.
    pub fn grid(&self, kind: StudyKind, steps: usize) -> anyhow::Result<Option<ShockGrid>> {
        if kind != StudyKind::Shock {
            if self.any() {
                bail!(
                    "--nodes, --directions, --max-impulse, --bisections and --shock-step are for `shock`"
                );
            }
            return Ok(None);
        }
        let mut grid = ShockGrid::default();
        if let Some(n) = &self.nodes {
            grid.nodes = n
                .split(',')
                .map(|s| s.trim().parse::<u8>())
                .collect::<Result<_, _>>()
                .map_err(|_| {
                    anyhow::anyhow!("--nodes must be node numbers like `0,7,11`, got `{n}`")
                })?;
        }
        grid.directions = self.directions.unwrap_or(grid.directions);
        grid.max_impulse = self.max_impulse.unwrap_or(grid.max_impulse);
        grid.bisections = self.bisections.unwrap_or(grid.bisections);
        grid.shock_step = self.shock_step.unwrap_or(grid.shock_step);
        grid.validate(steps)
            .map_err(|e| anyhow::anyhow!("--{} {}", e.field.replace('_', "-"), e.reason))?;
        Ok(Some(grid))
    }
}

/// The first level's spec: every ray at the maximum.
pub fn first_level(mut spec: StudySpec, grid: &ShockGrid) -> StudySpec {
    let search = ShockSearch::new(grid.clone(), CatalogTolerance::default());
    spec.pushes = search.tests().into_iter().map(|t| search.push(t)).collect();
    spec
}

/// Runs every level of the search from `spec` (its pushes are replaced level by level) and
/// writes the report; returns the last level's spec (for `--replay`). Each level's loops
/// are filed in the subject's `catalog` when given.
#[allow(clippy::too_many_arguments)] // the study's parts, as `cmd_study::run_all` holds them
pub async fn run_shock(
    cluster: &Cluster,
    spec: &StudySpec,
    grid: ShockGrid,
    encoded: &Arc<EncodedSubject>,
    subject: &Subject,
    out: &Path,
    note: &str,
    mut catalog: Option<&mut CatalogStore>,
) -> anyhow::Result<StudySpec> {
    let source = subject.source.as_str();
    let train_steps = subject.config.open_loop_steps;
    let mut search = ShockSearch::new(grid, CatalogTolerance::default());
    let mut level_spec = spec.clone();
    let mut levels: Vec<Vec<StudyRow>> = Vec::new();
    loop {
        let tests = search.tests();
        if tests.is_empty() {
            break;
        }
        let level = levels.len();
        level_spec.pushes = tests.iter().map(|&t| search.push(t)).collect();
        let run = StudyRun::new(
            format!("shock of {source}, level {level}"),
            level_spec.clone(),
            encoded.clone(),
        )
        .map_err(|e| anyhow::anyhow!("{e}"))?;
        let dir = out.join(format!("level-{level}"));
        let label = if level == 0 {
            format!(
                "level 0: {} rays at {} N s",
                tests.len(),
                search.grid.max_impulse
            )
        } else {
            format!("level {level}: {} rays bisected", tests.len())
        };
        let (_, results, timing) = run_level(cluster, &run, &label, train_steps).await?;
        let rows = write_study_files(&results, &dir, Some(&timing))?;
        eprintln!("{}", timing_line(&timing, &rows));
        std::fs::write(dir.join("study.toml"), run.to_toml_string())
            .with_context(|| format!("writing {}", dir.join("study.toml").display()))?;
        if let Some(c) = catalog.as_deref_mut() {
            c.file_level(&dir, &rows)?;
        }
        let by_job: Vec<Option<&ClosedLoopResult>> = (0..=tests.len() as u64)
            .map(|j| rows.iter().find(|r| r.job == j)?.result.as_ref())
            .collect();
        search.record(&tests, &by_job)?;
        let open = search.tests().len();
        eprintln!(
            "level {level}: {} of {} rays have left the source attractor at some magnitude, {open} still to bisect",
            search
                .brackets
                .iter()
                .filter(|b| b.leaves.is_some())
                .count(),
            search.brackets.len()
        );
        levels.push(rows);
    }
    report_shock(out, &search, &levels, catalog.map(|c| &c.catalog), note)?;
    Ok(level_spec)
}

/// How many of `brackets` left, and the one that left with the smallest push (the first of
/// equals).
fn smallest<'a>(
    brackets: impl Iterator<Item = &'a ShockBracket>,
) -> Option<(usize, &'a ShockBracket)> {
    let left: Vec<&ShockBracket> = brackets.filter(|b| b.leaves.is_some()).collect();
    let best = left
        .iter()
        .copied()
        .min_by(|a, b| a.leaves.partial_cmp(&b.leaves).expect("finite magnitudes"))?;
    Some((left.len(), best))
}

/// `2.625 < shock <= 3 N s (node 5, 45 degrees)`.
fn bracket_text(b: &ShockBracket) -> String {
    format!(
        "{} < shock <= {} N s (node {}, {} degrees)",
        b.stays,
        b.leaves.unwrap_or_default(),
        b.ray.node,
        b.ray.azimuth
    )
}

/// Prints one line of a group of rays (`indent` before it) and writes its row: the group's
/// name, how many of its rays left, and its smallest shock.
fn group_row<'a>(
    f: &mut impl Write,
    indent: &str,
    name: &str,
    brackets: impl Iterator<Item = &'a ShockBracket>,
) -> anyhow::Result<()> {
    let Some((rays, best)) = smallest(brackets) else {
        return Ok(());
    };
    println!(
        "{indent}{name:<18} {rays:>3} rays, smallest {}",
        bracket_text(best)
    );
    writeln!(
        f,
        "{name},{rays},{},{},{},{}",
        best.stays,
        best.leaves.unwrap_or_default(),
        best.ray.node,
        best.ray.azimuth
    )?;
    Ok(())
}

/// Writes `shock.csv`, `shock-attractors.csv`, `shock-labels.csv`, `shock.json`, the
/// figure, and prints the summary; attractors are numbered by the subject's catalogue when
/// given (its levels' loops already filed in it), else by a catalogue of this search alone.
fn report_shock(
    out: &Path,
    search: &ShockSearch,
    levels: &[Vec<StudyRow>],
    subject_catalog: Option<&Catalog>,
    note: &str,
) -> anyhow::Result<()> {
    let result_of = |level: usize, job: u64| -> Option<&ClosedLoopResult> {
        levels
            .get(level)?
            .iter()
            .find(|r| r.job == job)?
            .result
            .as_ref()
    };
    // The catalogue of the search: the source is #1, destinations follow in ray order. A copy
    // of the subject's gives its numbers instead: each loop joins the entry it was filed in.
    let mut catalog = subject_catalog
        .cloned()
        .unwrap_or_else(|| Catalog::new(search.tolerance));
    let source_features = search
        .source
        .as_ref()
        .context("the search recorded no level")?;
    let source_id = catalog.add("level-0", 0, source_features);
    let source_name = catalog
        .entry(source_id)
        .map(|e| e.name())
        .unwrap_or_default();
    let mut destinations: Vec<ShockDestination> = Vec::new();
    let mut ray_destination: Vec<Option<usize>> = Vec::new();
    for b in &search.brackets {
        let Some((level, job)) = b.destination_job else {
            ray_destination.push(None);
            continue;
        };
        let label = match &b.destination {
            Some(f) => {
                let id = catalog.add(&format!("level-{level}"), job, f);
                catalog.entry(id).map(|e| e.name()).unwrap_or_default()
            }
            None => "diverged".to_string(),
        };
        let k = match destinations.iter().position(|d| d.label == label) {
            Some(k) => k,
            None => {
                destinations.push(ShockDestination {
                    label: label.clone(),
                    class_code: result_of(level, job).map_or(6, |r| class_code(r) as i64),
                });
                destinations.len() - 1
            }
        };
        ray_destination.push(Some(k));
    }

    let path = out.join("shock.csv");
    let mut f = create_file(&path)?;
    writeln!(
        f,
        "ray,node,azimuth_deg,direction_x,direction_y,stays_n_s,leaves_n_s,bracket_n_s,destination,destination_attractor,destination_level,destination_job,failed"
    )?;
    for (i, (b, d)) in search.brackets.iter().zip(&ray_destination).enumerate() {
        let opt = |v: Option<String>| v.unwrap_or_default();
        writeln!(
            f,
            "{i},{},{},{},{},{},{},{},{},{},{},{},{}",
            b.ray.node,
            b.ray.azimuth,
            b.ray.direction[0],
            b.ray.direction[1],
            b.stays,
            opt(b.leaves.map(|l| l.to_string())),
            opt(b.leaves.map(|l| (l - b.stays).to_string())),
            opt(d.map(|k| destinations[k].label.clone())),
            opt(b.destination_label.clone()),
            opt(b.destination_job.map(|(l, _)| l.to_string())),
            opt(b.destination_job.map(|(_, j)| j.to_string())),
            b.failed
        )?;
    }
    f.flush()?;

    println!(
        "minimal critical shock from {source_name}: {} rays ({} nodes x {} horizontal directions), pushes before closed-loop step {}, up to {} N s, {} bisections",
        search.brackets.len(),
        search.grid.nodes.len(),
        search.grid.directions,
        search.grid.shock_step,
        search.grid.max_impulse,
        search.grid.bisections
    );
    let left = search
        .brackets
        .iter()
        .filter(|b| b.leaves.is_some())
        .count();
    let failed = search.brackets.iter().filter(|b| b.failed).count();
    println!(
        "  {left} of {} rays leave it{}",
        search.brackets.len(),
        if failed > 0 {
            format!("; {failed} stopped at a job with no result")
        } else {
            String::new()
        }
    );
    let path = out.join("shock-attractors.csv");
    let mut f = create_file(&path)?;
    writeln!(
        f,
        "destination,rays,min_stays_n_s,min_leaves_n_s,node,azimuth_deg"
    )?;
    match search.minimal() {
        Some(i) => {
            let m = &search.brackets[i];
            println!(
                "  smallest: {}, into {}",
                bracket_text(m),
                ray_destination[i].map_or("?", |k| destinations[k].label.as_str())
            )
        }
        None => println!("  no push up to {} N s leaves it", search.grid.max_impulse),
    }
    for (k, d) in destinations.iter().enumerate() {
        let mine = search
            .brackets
            .iter()
            .zip(&ray_destination)
            .filter(|(_, rd)| **rd == Some(k))
            .map(|(b, _)| b);
        group_row(&mut f, "  into ", &d.label, mine)?;
    }
    f.flush()?;
    // By label (class and face): the crawls the catalogue tells apart by speed are one `A`
    // here, which is the trained-to-trained threshold the paper's Fig. 6 switch crosses.
    let mut labels: Vec<&str> = search
        .brackets
        .iter()
        .filter_map(|b| b.destination_label.as_deref())
        .collect();
    labels.sort_by_key(|l| label_order(l));
    labels.dedup();
    let path = out.join("shock-labels.csv");
    let mut f = create_file(&path)?;
    writeln!(
        f,
        "attractor,rays,min_stays_n_s,min_leaves_n_s,node,azimuth_deg"
    )?;
    println!("  by label:");
    for label in labels {
        let mine = search
            .brackets
            .iter()
            .filter(|b| b.destination_label.as_deref() == Some(label));
        group_row(&mut f, "    ", label, mine)?;
    }
    f.flush()?;

    #[derive(serde::Serialize)]
    struct ShockJson<'a> {
        search: &'a ShockSearch,
        catalog: &'a Catalog,
    }
    std::fs::write(
        out.join("shock.json"),
        serde_json::to_string_pretty(&ShockJson {
            search,
            catalog: &catalog,
        })?,
    )
    .with_context(|| format!("writing {}", out.join("shock.json").display()))?;

    let chart = ShockChart {
        source: source_name,
        rays: search
            .brackets
            .iter()
            .zip(&ray_destination)
            .map(|(b, d)| ShockRayResult {
                node: b.ray.node,
                azimuth: b.ray.azimuth,
                stays: b.stays,
                leaves: b.leaves,
                destination: *d,
            })
            .collect(),
        destinations,
        max_impulse: search.grid.max_impulse,
    };
    mfprc_figures::shock_figures(out, &chart, note)?;
    Ok(())
}
