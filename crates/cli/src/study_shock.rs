//! `mfprc study shock --from a|b`: the minimal critical shock (`mfprc_attractor::shock`), a
//! bisection run as one `shock` study per level (`level-K/`, each resumable like any study),
//! then its report (`mfprc_reports::shock`: `shock.csv`, `shock-attractors.csv`,
//! `shock-labels.csv`, `shock.json`, the printed summary and `shock.png`).

use std::path::Path;
use std::sync::Arc;

use anyhow::{Context, bail};
use mfprc_attractor::{
    CatalogTolerance, ClosedLoopResult, ShockGrid, ShockSearch, StudyKind, StudySpec, Subject,
};
use mfprc_runs::{EncodedSubject, StudyRun};

use crate::study_level::{Cluster, run_level, timing_line};
use mfprc_reports::catalog_store::CatalogStore;
use mfprc_reports::files::{StudyRow, write_study_files};
use mfprc_reports::shock::report_shock;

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
            c.file_level(&dir, &rows, &mut std::io::stdout())?;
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
    report_shock(
        out,
        &search,
        &levels,
        catalog.map(|c| &c.catalog),
        note,
        &mut std::io::stdout(),
    )?;
    Ok(level_spec)
}
