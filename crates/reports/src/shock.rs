//! The report of a `shock` search (`mfprc_attractor::shock`): `shock.csv` (each ray's
//! bracket and destination), `shock-attractors.csv` (each destination's smallest shock),
//! `shock-labels.csv` (the same by label, class and face), `shock.json` (the whole search),
//! the printed summary and `shock.png`.

use std::io::Write;
use std::path::Path;

use anyhow::Context;
use mfprc_attractor::{
    Catalog, ClosedLoopResult, ShockBracket, ShockDestinations, ShockSearch, class_code,
    label_order,
};
use mfprc_figures::{ShockChart, ShockDestination, ShockRayResult};

use crate::files::{StudyRow, create_file};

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
    say: &mut dyn Write,
) -> anyhow::Result<()> {
    let Some((rays, best)) = smallest(brackets) else {
        return Ok(());
    };
    writeln!(
        say,
        "{indent}{name:<18} {rays:>3} rays, smallest {}",
        bracket_text(best)
    )?;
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
pub fn report_shock(
    out: &Path,
    search: &ShockSearch,
    levels: &[Vec<StudyRow>],
    subject_catalog: Option<&Catalog>,
    note: &str,
    say: &mut dyn Write,
) -> anyhow::Result<()> {
    let result_of = |level: usize, job: u64| -> Option<&ClosedLoopResult> {
        levels
            .get(level)?
            .iter()
            .find(|r| r.job == job)?
            .result
            .as_ref()
    };
    let numbered = search
        .number_destinations(subject_catalog.cloned(), |level, job| {
            result_of(level, job).map(|r| class_code(r) as i64)
        })
        .context("the search recorded no level")?;
    let ShockDestinations {
        catalog,
        source_name,
        destinations,
        ray_destination,
    } = numbered;
    let destinations: Vec<ShockDestination> = destinations
        .into_iter()
        .map(|d| ShockDestination {
            label: d.label,
            class_code: d.class_code,
        })
        .collect();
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

    writeln!(
        say,
        "minimal critical shock from {source_name}: {} rays ({} nodes x {} horizontal directions), pushes before closed-loop step {}, up to {} N s, {} bisections",
        search.brackets.len(),
        search.grid.nodes.len(),
        search.grid.directions,
        search.grid.shock_step,
        search.grid.max_impulse,
        search.grid.bisections
    )?;
    let left = search
        .brackets
        .iter()
        .filter(|b| b.leaves.is_some())
        .count();
    let failed = search.brackets.iter().filter(|b| b.failed).count();
    writeln!(
        say,
        "  {left} of {} rays leave it{}",
        search.brackets.len(),
        if failed > 0 {
            format!("; {failed} stopped at a job with no result")
        } else {
            String::new()
        }
    )?;
    let path = out.join("shock-attractors.csv");
    let mut f = create_file(&path)?;
    writeln!(
        f,
        "destination,rays,min_stays_n_s,min_leaves_n_s,node,azimuth_deg"
    )?;
    match search.minimal() {
        Some(i) => {
            let m = &search.brackets[i];
            writeln!(
                say,
                "  smallest: {}, into {}",
                bracket_text(m),
                ray_destination[i].map_or("?", |k| destinations[k].label.as_str())
            )?
        }
        None => writeln!(
            say,
            "  no push up to {} N s leaves it",
            search.grid.max_impulse
        )?,
    }
    for (k, d) in destinations.iter().enumerate() {
        let mine = search
            .brackets
            .iter()
            .zip(&ray_destination)
            .filter(|(_, rd)| **rd == Some(k))
            .map(|(b, _)| b);
        group_row(&mut f, "  into ", &d.label, mine, say)?;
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
    writeln!(say, "  by label:")?;
    for label in labels {
        let mine = search
            .brackets
            .iter()
            .filter(|b| b.destination_label.as_deref() == Some(label));
        group_row(&mut f, "    ", label, mine, say)?;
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
