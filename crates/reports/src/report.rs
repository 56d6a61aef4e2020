//! What `mfprc study` reports about a study level: the cost estimate printed before it
//! starts (from `mfprc_attractor::StudyCost`), the table of its rows, and the inputs of its
//! figures (basin levels, post-learning maps and bifurcation slices) built from the rows in
//! job order.

use std::io::Write;

use mfprc_attractor::{
    InitialCondition, SECONDS_PER_STEP, StudyCost, StudyKind, StudySpec, class_code,
    early_stop_fraction,
};

use crate::files::{StudyRow, opt};
use mfprc_figures::BasinLevel;

/// What a study will cost, estimated before it starts.
#[derive(Clone, Debug)]
pub struct CostEstimate {
    /// The line printed.
    pub text: String,
    /// Seconds of one core's time, all jobs.
    pub worker_seconds: f64,
    /// Wall seconds with `slots` jobs at once (None: a cluster of unknown size).
    pub wall_seconds: Option<f64>,
}

/// Seconds for people: "42 s", "17 min", "3.1 h".
pub fn human_seconds(s: f64) -> String {
    if s < 120.0 {
        format!("{s:.0} s")
    } else if s < 7200.0 {
        format!("{:.0} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}

/// What a study will cost before it starts (`mfprc_attractor::StudyCost`): jobs x estimated
/// seconds / slots; `step_ratio` scales the six-bar's step cost to the subject's body
/// (`crate::body_cost`; 1 for the six-bar).
pub fn cost_estimate(
    spec: &StudySpec,
    slots: Option<u32>,
    train_steps: usize,
    step_ratio: f64,
) -> CostEstimate {
    let cost = StudyCost::of(spec, 1, train_steps);
    // The model's basis, as measured (crates/attractor/src/study_plan.rs).
    let per_80k = SECONDS_PER_STEP * 80_000.0 * step_ratio;
    let (jobs, per_job, total) = (
        cost.jobs,
        cost.seconds_per_job() * step_ratio,
        cost.seconds * step_ratio,
    );
    let early = if spec.early_stop.is_some() {
        format!(
            ", early identification simulating ~{:.0} % of the closed-loop steps",
            100.0 * early_stop_fraction(spec.kind)
        )
    } else {
        String::new()
    };
    let wall_seconds = slots.map(|n| total / f64::from(n.max(1)));
    let text = match (slots, wall_seconds) {
        (Some(n), Some(wall)) => format!(
            "cost estimate: {jobs} jobs x ~{per_job:.1} s / {n} at once = ~{} (at {per_80k:.1} s per 80 000 steps per core, measured on a 2-core machine{early})",
            human_seconds(wall)
        ),
        _ => format!(
            "cost estimate: {jobs} jobs x ~{per_job:.1} s = ~{} of worker time, divided by the cluster's slots (at {per_80k:.1} s per 80 000 steps per core{early})",
            human_seconds(total)
        ),
    };
    CostEstimate {
        text,
        worker_seconds: total,
        wall_seconds,
    }
}

pub fn print_rows(kind: StudyKind, rows: &[StudyRow], say: &mut dyn Write) -> anyhow::Result<()> {
    let post_learning = matches!(
        kind,
        StudyKind::Stiffness | StudyKind::Bifurcation | StudyKind::Region
    );
    let (pn, qn) = if post_learning {
        ("k_pas", "k_act")
    } else {
        ("p", "q")
    };
    writeln!(
        say,
        "{:>4}  {:<9} {:>7} {:>7} {:<16} {:>8} {:>8} {:>6} {:>6} {:>9}  clip",
        "job", "initial", pn, qn, "attractor", "E_A", "E_B", "face0", "face", "speed m/s"
    )?;
    for row in rows {
        let Some(r) = &row.result else {
            writeln!(
                say,
                "{:>4}  failed: {}",
                row.job,
                row.failure.as_deref().unwrap_or("no result")
            )?;
            continue;
        };
        let (initial, p, q) = match r.initial {
            InitialCondition::Trained { target } => (format!("s_{target}^I"), None, None),
            InitialCondition::Segment { index } => (format!("segment {index}"), None, None),
            InitialCondition::Rest { face } => (format!("rest {face}"), None, None),
            InitialCondition::Drive { p, q, .. } => ("drive".to_string(), Some(p), Some(q)),
        };
        let (p, q) = match r.stiffness.or(r.retrain) {
            Some(k) if post_learning => (Some(k.passive), Some(k.actuator)),
            _ => (p, q),
        };
        let c = r.classification.as_ref();
        let f = |v: Option<f64>| v.map_or_else(|| "-".to_string(), |v| format!("{v:.3}"));
        writeln!(
            say,
            "{:>4}  {:<9} {:>7} {:>7} {:<16} {:>8} {:>8} {:>6} {:>6} {:>9.3}  {}",
            row.job,
            initial,
            p.map_or_else(|| "-".into(), |v| format!("{v:.3}")),
            q.map_or_else(|| "-".into(), |v| format!("{v:.3}")),
            row.attractor,
            f(c.map(|c| c.error_a.error)),
            f(c.map(|c| c.error_b.error)),
            opt(r.initial_bottom_face),
            opt(r.final_bottom_face),
            r.speed,
            if r.clip_triggered {
                "rerun clipped"
            } else if r.clipped {
                "clipped"
            } else {
                "raw"
            }
        )?;
    }
    let mut labels: Vec<&str> = rows.iter().map(|r| r.attractor.as_str()).collect();
    labels.sort_unstable();
    labels.dedup();
    if kind == StudyKind::Touch {
        writeln!(
            say,
            "{} open-loop drives: {} distinct final bottom face{} ({})",
            rows.len(),
            labels.len(),
            if labels.len() == 1 { "" } else { "s" },
            labels.join(", ")
        )?;
        return Ok(());
    }
    writeln!(
        say,
        "{} {}: {} distinct attractor{} ({})",
        rows.len(),
        match kind {
            StudyKind::Faces => "faces",
            StudyKind::Sweep => "rest starts",
            _ => "closed loops",
        },
        labels.len(),
        if labels.len() == 1 { "" } else { "s" },
        labels.join(", ")
    )?;
    Ok(())
}

/// The post-learning map of a stiffness study's rows (k_act rows, k_pas columns, A then B).
pub fn stiffness_map(spec: &StudySpec, rows: &[StudyRow]) -> mfprc_figures::StiffnessMap {
    let k_pas = StudySpec::axis(spec.k_pas, spec.grid);
    let k_act = StudySpec::axis(spec.k_act, spec.grid);
    let n = k_pas.len();
    let empty_c = vec![vec![6i64; n]; k_act.len()];
    let empty_d = vec![vec![f64::NAN; n]; k_act.len()];
    let mut classes = [empty_c.clone(), empty_c];
    let mut distance = [empty_d.clone(), empty_d];
    for row in rows {
        let (point, ic) = (row.job as usize / 2, row.job as usize % 2);
        let (ai, pi) = (point / n, point % n);
        if ai < k_act.len()
            && let Some(r) = &row.result
        {
            classes[ic][ai][pi] = class_code(r) as i64;
            distance[ic][ai][pi] = r.distance;
        }
    }
    mfprc_figures::StiffnessMap {
        k_pas,
        k_act,
        classes,
        distance,
        window: spec.final_window,
        pre_learning: spec.kind == StudyKind::Region,
        targets: Vec::new(),
        catalog: mfprc_figures::ClassIds::new(),
    }
}

/// The bifurcation slice of a bifurcation study's rows (per k_act, A then B).
pub fn bifurcation_slice(spec: &StudySpec, rows: &[StudyRow]) -> mfprc_figures::BifurcationSlice {
    let k_act = spec.bifurcation_values();
    let n = k_act.len();
    let mut extrema = [vec![Vec::new(); n], vec![Vec::new(); n]];
    let mut classes = [vec![6i64; n], vec![6i64; n]];
    for row in rows {
        let (i, ic) = (row.job as usize / 2, row.job as usize % 2);
        if i < n
            && let Some(r) = &row.result
        {
            classes[ic][i] = class_code(r) as i64;
            extrema[ic][i] = r.y1_maxima.iter().chain(&r.y1_minima).copied().collect();
        }
    }
    mfprc_figures::BifurcationSlice {
        k_pas: spec.bifurcation_k_pas,
        k_act,
        extrema,
        classes,
        targets: Vec::new(),
        catalog: mfprc_figures::ClassIds::new(),
    }
}

/// The basin level of a grid's rows (q-major).
pub fn basin_level(spec: &StudySpec, rows: &[StudyRow]) -> BasinLevel {
    let ps = StudySpec::axis(spec.p, spec.grid);
    let qs = StudySpec::axis(spec.q, spec.grid);
    let n = ps.len();
    let mut classes = vec![vec![6i64; n]; qs.len()];
    let mut faces = vec![vec![None; n]; qs.len()];
    for row in rows {
        let (i, j) = (row.job as usize / n, row.job as usize % n);
        if i < qs.len()
            && let Some(r) = &row.result
        {
            classes[i][j] = class_code(r) as i64;
            faces[i][j] = r.initial_bottom_face;
        }
    }
    BasinLevel {
        ps,
        qs,
        classes,
        faces,
        next_box: None,
        targets: Vec::new(),
        catalog: mfprc_figures::ClassIds::new(),
    }
}

/// The sweep of a `sweep` study's rows (values outer, faces inner).
pub fn sweep_map(spec: &StudySpec, rows: &[StudyRow]) -> mfprc_figures::SweepMap {
    let values = spec.sweep_values();
    let n = spec.faces.len().max(1);
    let mut classes = vec![vec![6i64; n]; values.len()];
    let mut extrema = vec![vec![Vec::new(); n]; values.len()];
    for row in rows {
        let (v, f) = (row.job as usize / n, row.job as usize % n);
        if v < values.len()
            && let Some(r) = &row.result
        {
            classes[v][f] = class_code(r) as i64;
            extrema[v][f] = r.y1_maxima.iter().chain(&r.y1_minima).copied().collect();
        }
    }
    mfprc_figures::SweepMap {
        param: spec.sweep_param.as_str().into(),
        unit: spec.sweep_param.unit().into(),
        values,
        faces: spec.faces.clone(),
        classes,
        extrema,
        targets: Vec::new(),
        catalog: mfprc_figures::ClassIds::new(),
    }
}

/// The touch windows of a `touch` (or `basin`) grid's rows (q-major), for Fig. 12.
pub fn touch_grid(spec: &StudySpec, rows: &[StudyRow]) -> mfprc_figures::TouchGrid {
    let ps = StudySpec::axis(spec.p, spec.grid);
    let qs = StudySpec::axis(spec.q, spec.grid);
    let n = ps.len();
    let w = spec.touch_windows.len();
    let mut rates = vec![vec![vec![None; n]; qs.len()]; w];
    let mut faces = vec![vec![vec![None; n]; qs.len()]; w];
    for row in rows {
        let (i, j) = (row.job as usize / n, row.job as usize % n);
        let Some(r) = &row.result else { continue };
        if i >= qs.len() {
            continue;
        }
        for (k, t) in r.drive_touch.iter().enumerate().take(w) {
            rates[k][i][j] = Some(t.rates.clone());
            faces[k][i][j] = t.bottom_face;
        }
    }
    mfprc_figures::TouchGrid {
        ps,
        qs,
        windows: spec.touch_windows.clone(),
        rates,
        faces,
    }
}

/// The example attractors of a bifurcation slice at the `k_act` values of `--examples`
/// (`K1,K2,...`; each the nearest value of the slice).
pub fn bifurcation_examples(
    spec: &StudySpec,
    rows: &[StudyRow],
    text: &str,
) -> anyhow::Result<Vec<mfprc_figures::BifurcationExample>> {
    let values = spec.bifurcation_values();
    text.split(',')
        .map(|v| {
            let k: f64 = v.trim().parse().map_err(|_| {
                anyhow::anyhow!("--examples must be k_act values `K1,K2,...` in N/m, got `{v}`")
            })?;
            let i = (0..values.len())
                .min_by(|&a, &b| (values[a] - k).abs().total_cmp(&(values[b] - k).abs()))
                .ok_or_else(|| anyhow::anyhow!("the slice has no k_act values"))?;
            let result = |ic: usize| {
                rows.iter()
                    .find(|r| r.job as usize == 2 * i + ic)
                    .and_then(|r| r.result.clone())
            };
            Ok(mfprc_figures::BifurcationExample {
                k_act: values[i],
                results: [result(0), result(1)],
            })
        })
        .collect()
}

/// A `faces` study of a plan's subject counted against the plan's mapping: each face that a
/// check of the plan starts from at rest, with the study's body (its overrides), and expects
/// a target of (`standard`: the face of a check that names none); None when the plan maps not
/// every face of the study.
pub fn plan_mapping(
    plan: &mfprc_reservoir::plan::TrainingPlan,
    standard: u8,
    spec: &StudySpec,
    rows: &[StudyRow],
) -> Option<String> {
    use mfprc_reservoir::plan::Start;
    let mut hits = Vec::new();
    let mut misses = Vec::new();
    for (job, &face) in spec.faces.iter().enumerate() {
        let expected =
            plan.closed_loop
                .iter()
                .find_map(|check| match (&check.start, &check.expect) {
                    (Start::Rest { face: f }, Some(expect))
                        if f.unwrap_or(standard) == face && check.overrides == spec.overrides =>
                    {
                        Some(expect)
                    }
                    _ => None,
                })?;
        let got = rows
            .iter()
            .find(|r| r.job as usize == job)
            .map_or("failed", |r| r.attractor.as_str());
        if got == expected {
            hits.push(face.to_string());
        } else {
            misses.push(format!("{face} ({got})"));
        }
    }
    let n = hits.len() + misses.len();
    Some(format!(
        "against the plan's mapping: {} of {n} faces reach their designated attractor{}{}",
        hits.len(),
        if hits.is_empty() {
            String::new()
        } else {
            format!(" (faces {})", hits.join(", "))
        },
        if misses.is_empty() {
            String::new()
        } else {
            format!("; the others end elsewhere: {}", misses.join(", "))
        }
    ))
}
