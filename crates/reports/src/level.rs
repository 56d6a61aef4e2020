//! One finished study level's report for every kind but the zoomed basin's levels and the
//! shock search (whose levels the command runs one after the other): the printed summary
//! (the rows' table, the loops the strict rule classes otherwise, a plan's face mapping, the
//! region of multifunctionality), then the kind's figures and report files.

use std::io::Write;
use std::path::Path;

use mfprc_attractor::{
    CLASS_NAMES, ClosedLoopResult, Multifunction, Stiffness, StudyKind, StudySpec, Subject,
    class_code, strict_class_code,
};

use crate::catalog_store::{CatalogStore, ids_by_class};
use crate::files::StudyRow;
use crate::report::{
    bifurcation_examples, bifurcation_slice, plan_mapping, print_rows, stiffness_map, sweep_map,
    touch_grid,
};

/// A finished study level as its report reads it.
#[derive(Debug, Clone, Copy)]
pub struct Level<'a> {
    /// The level's folder (where its `study.csv` is).
    pub dir: &'a Path,
    /// What the level ran.
    pub spec: &'a StudySpec,
    /// The trained system it ran on.
    pub subject: &'a Subject,
    /// Its rows, in job order.
    pub rows: &'a [StudyRow],
    /// The source job and label of each case of a study `--of` an earlier one (empty else).
    pub sources: &'a [(u64, String)],
    /// The line every figure carries (clipping, steps, subject).
    pub note: &'a str,
    /// A bifurcation slice's example `k_act` values (`--examples`).
    pub examples: Option<&'a str>,
}

/// Prints what the level found to `say`: the table of its rows (a stability, continuation or
/// Lyapunov study is summed up by its own report instead), a `faces` study of a plan's subject
/// against the plan's mapping, and a stiffness or region map's region of multifunctionality.
pub fn print_summary(level: &Level<'_>, say: &mut dyn Write) -> anyhow::Result<()> {
    let Level {
        spec,
        subject,
        rows,
        ..
    } = *level;
    if !matches!(
        spec.kind,
        StudyKind::Stability | StudyKind::Continuation | StudyKind::Lyapunov
    ) {
        print_rows(spec.kind, rows, say)?;
    }
    if let Some(line) = strict_line(rows, spec.strict_classes) {
        writeln!(say, "{line}")?;
    }
    if let (StudyKind::Faces, Some(plan)) = (spec.kind, &subject.config.plan) {
        let standard = subject.resting_face();
        if let Some(line) = plan_mapping(plan, standard, spec, rows) {
            writeln!(say, "{line}")?;
        }
    }
    if matches!(spec.kind, StudyKind::Stiffness | StudyKind::Region)
        && let Some(m) = Multifunction::of_results(
            rows.iter()
                .filter_map(|r| Some((r.result.as_ref()?, r.attractor.as_str()))),
        )
    {
        let trained = Stiffness {
            passive: subject.config.robot.passive.stiffness,
            actuator: subject.config.robot.actuators.stiffness,
        };
        writeln!(say, "{}", m.line(trained))?;
    }
    Ok(())
}

/// A class code of `result` in words: a plan's targets by their names, the rest by
/// [`CLASS_NAMES`].
fn class_word(code: f64, result: &ClosedLoopResult) -> String {
    let code = code as i64;
    let target = match code {
        0 | 1 => Some(code as usize),
        k if k >= 7 => Some((k - 5) as usize),
        _ => None,
    };
    if let Some(name) = result
        .among
        .as_ref()
        .zip(target)
        .and_then(|(among, k)| among.names.get(k))
    {
        return name.clone();
    }
    CLASS_NAMES
        .iter()
        .find(|(c, _)| *c == code)
        .map_or_else(|| format!("class {code}"), |(_, name)| name.to_string())
}

/// The loops whose class the other rule would change (the strict rule's, or with
/// `--strict-classes` the paper's), for people; None when no row was judged per channel.
fn strict_line(rows: &[StudyRow], strict: bool) -> Option<String> {
    let mut judged = 0;
    let mut changed = Vec::new();
    for row in rows {
        let Some(result) = &row.result else { continue };
        let Some(other) = strict_class_code(result) else {
            continue;
        };
        judged += 1;
        let class = class_code(result);
        if other != class {
            // With --strict-classes the class is the strict one, so the other is the paper's.
            let (paper, strict) = if strict {
                (class_word(other, result), class_word(class, result))
            } else {
                (class_word(class, result), class_word(other, result))
            };
            changed.push(format!("job {} ({paper}, strictly {strict})", row.job));
        }
    }
    if judged == 0 {
        return None;
    }
    let rule = "each output channel's error under the threshold, not only their mean";
    Some(if changed.is_empty() {
        format!("by the strict rule ({rule}): every class the same")
    } else {
        format!(
            "by the strict rule ({rule}): {} of {judged} loops class otherwise: {}",
            changed.len(),
            changed.join(", ")
        )
    })
}

/// Writes the level's figures and its kind's report files; `ids` are the rows' catalogue
/// numbers (empty without a catalogue, `catalog`). A basin level's own figure is drawn with
/// the levels before it (the command's, which decides the zoom); this draws its touch
/// windows. A shock search's report is [`crate::shock::report_shock`]. Summaries go to `say`,
/// rows a report leaves out (and why) to `warn`.
pub fn write_report(
    level: &Level<'_>,
    catalog: Option<&CatalogStore>,
    ids: &[Option<usize>],
    say: &mut dyn Write,
    warn: &mut dyn Write,
) -> anyhow::Result<()> {
    let Level {
        dir,
        spec,
        subject,
        rows,
        sources,
        note,
        examples,
    } = *level;
    let by_class = ids_by_class(rows, ids);
    let result_ids: Vec<Option<usize>> = rows
        .iter()
        .zip(ids)
        .filter(|(r, _)| r.result.is_some())
        .map(|(_, id)| *id)
        .collect();
    let results_only: Vec<ClosedLoopResult> =
        rows.iter().filter_map(|r| r.result.clone()).collect();
    // A plan's subject names its K targets in the legends (A and B without a plan).
    let targets = subject.target_names();
    match spec.kind {
        StudyKind::Persistence => {
            if results_only.len() == rows.len() && !rows.is_empty() {
                mfprc_figures::persistence_figures(dir, &results_only, &result_ids, note)?;
            }
        }
        StudyKind::Stability => {
            crate::stability::report_stability(dir, spec, rows, ids, note, say)?;
        }
        StudyKind::Continuation => {
            crate::continuation::report_continuation(dir, spec, rows, catalog, note, say)?;
        }
        StudyKind::Sweep => {
            let mut map = sweep_map(spec, rows);
            map.targets = targets;
            map.catalog = by_class;
            mfprc_figures::sweep_figures(dir, &map, note)?;
        }
        StudyKind::Faces => {
            let faces: Vec<u8> = rows
                .iter()
                .filter(|r| r.result.is_some())
                .filter_map(|r| spec.faces.get(r.job as usize).copied())
                .collect();
            mfprc_figures::faces_figures(dir, &faces, &results_only, &result_ids, note)?;
        }
        StudyKind::Switch => {
            let steps: Vec<usize> = spec.pushes.iter().map(|p| p.step).collect();
            if results_only.len() == 2 {
                mfprc_figures::switch_figures(dir, &results_only, &steps, note)?;
            }
        }
        StudyKind::Stiffness | StudyKind::Region => {
            let mut map = stiffness_map(spec, rows);
            map.targets = targets;
            map.catalog = by_class;
            mfprc_figures::stiffness_figures(dir, &map, note)?;
        }
        StudyKind::Bifurcation => {
            let mut slice = bifurcation_slice(spec, rows);
            slice.targets = targets;
            slice.catalog = by_class;
            mfprc_figures::bifurcation_figures(dir, &slice, note)?;
            if let Some(examples) = examples {
                let examples = bifurcation_examples(spec, rows, examples)?;
                mfprc_figures::bifurcation_example_figures(
                    dir,
                    spec.bifurcation_k_pas,
                    &examples,
                    note,
                )?;
            }
        }
        StudyKind::Touch => {
            mfprc_figures::touch_figures(dir, &touch_grid(spec, rows), note)?;
        }
        StudyKind::Spectra => {
            crate::spectra::write_spectra(dir, subject, sources, rows, ids, note, say, warn)?;
        }
        StudyKind::Lyapunov => {
            crate::lyapunov::report_lyapunov(
                dir,
                spec,
                rows,
                sources,
                catalog.map(|c| (c, ids)),
                note,
                say,
            )?;
        }
        StudyKind::Basin => {
            if !spec.touch_windows.is_empty() {
                mfprc_figures::touch_figures(dir, &touch_grid(spec, rows), note)?;
            }
        }
        StudyKind::Shock => {}
    }
    Ok(())
}
