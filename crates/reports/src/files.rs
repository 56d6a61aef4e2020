//! The files of a finished study run: `study.csv` (deterministic columns only, so 1 worker,
//! N workers and embedded give the same bytes), `study.json` (every result in full),
//! `jobs.csv` (who ran what, how long), `tails.csv` (final outputs, small studies),
//! `traces.csv` (the decimated traces, when recorded) and `touch.csv` (the drives' touch
//! windows, when asked for).

use std::io::Write;
use std::path::Path;

use anyhow::Context;
use mfprc_attractor::{
    ClosedLoopResult, InitialCondition, attractor_label, class_code, strict_class_code,
};
use mfprc_reservoir::Clipping;
use mfprc_runs::RunResults;
use serde::{Deserialize, Serialize};

/// One result row of a study.
#[derive(Debug, Serialize, Deserialize)]
pub struct StudyRow {
    /// Job index (candidate id).
    pub job: u64,
    /// `mfprc_attractor::attractor_label`.
    pub attractor: String,
    /// Everything the closed loop showed (None: the job has no result, see `failure`).
    pub result: Option<ClosedLoopResult>,
    /// The recorded failure (a diverged loop, or a job abandoned after repeated lease expiry).
    pub failure: Option<String>,
}

/// The rows of a finished study run, in job order. A job without a closed-loop result (one
/// abandoned after repeated lease expiry) is a row with attractor `failed`.
pub fn study_rows(results: &RunResults) -> Vec<StudyRow> {
    let mut evaluations: Vec<_> = results.evaluations.iter().collect();
    evaluations.sort_by_key(|e| e.candidate_id.0);
    evaluations
        .into_iter()
        .map(|e| {
            let result = serde_json::from_str::<ClosedLoopResult>(&e.diagnostics_json).ok();
            StudyRow {
                job: e.candidate_id.0,
                attractor: result
                    .as_ref()
                    .map_or_else(|| "failed".to_string(), attractor_label),
                result,
                failure: e.failure.clone(),
            }
        })
        .collect()
}

/// How long a study level took against its estimate, and what early identification saved
/// (`study.json`'s `timing`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StudyTiming {
    /// Estimated wall seconds before it started (None on a cluster of unknown size).
    pub estimate_s: Option<f64>,
    /// Estimated seconds of one core's time, all jobs.
    pub estimate_worker_s: f64,
    /// Jobs at once (embedded; None on a cluster).
    pub slots: Option<u32>,
    /// Measured wall seconds from submission to the last result (of a resumed level, this
    /// command's part only).
    pub wall_s: f64,
    /// Whether the level resumed from results already stored.
    pub resumed: bool,
    /// Closed-loop steps the jobs stand for.
    pub closed_loop_steps: u64,
    /// Closed-loop steps simulated (fewer with early identification).
    pub simulated_closed_loop_steps: u64,
    /// Closed loops early identification stopped (a chain's each).
    pub early_stopped_jobs: usize,
}

impl StudyTiming {
    /// The closed-loop steps of `rows` (a chain's every loop): represented, simulated, and the
    /// loops stopped early.
    pub fn steps_of(rows: &[StudyRow]) -> (u64, u64, usize) {
        let mut out = (0u64, 0u64, 0usize);
        let loops = rows
            .iter()
            .filter_map(|r| r.result.as_ref())
            .flat_map(|r| std::iter::once(r).chain(&r.continued));
        for r in loops {
            out.0 += r.steps as u64;
            out.1 += r.early_stop.map_or(r.steps, |e| e.simulated_steps) as u64;
            out.2 += usize::from(r.early_stop.is_some());
        }
        out
    }
}

/// `study.json`: the timing of the level and every row in full. (Studies written before the
/// timing was recorded hold the rows alone; [`read_study_json`] reads both.)
#[derive(Debug, Serialize, Deserialize)]
pub struct StudyJson {
    /// Estimate and measured wall time.
    pub timing: Option<StudyTiming>,
    /// The rows, in job order.
    pub rows: Vec<StudyRow>,
}

/// Reads a `study.json` of either form.
pub fn read_study_json(text: &str) -> serde_json::Result<Vec<StudyRow>> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Either {
        Rows(Vec<StudyRow>),
        File(StudyJson),
    }
    Ok(match serde_json::from_str(text)? {
        Either::Rows(rows) => rows,
        Either::File(file) => file.rows,
    })
}

/// A finished study folder's `study.toml` (the study exactly as submitted), read as `T`; the
/// error names the file and says where it comes from.
pub fn read_study_toml<T: serde::de::DeserializeOwned>(dir: &Path) -> anyhow::Result<T> {
    let path = dir.join("study.toml");
    let text = std::fs::read_to_string(&path).with_context(|| {
        format!(
            "reading {} (written by `mfprc study` into every study folder; run the study again to get it, its results come from the cache)",
            path.display()
        )
    })?;
    toml::from_str(&text).with_context(|| format!("in {}", path.display()))
}

/// A buffered file to write a CSV or report into; the error names the path.
pub fn create_file(path: &Path) -> anyhow::Result<std::io::BufWriter<std::fs::File>> {
    Ok(std::io::BufWriter::new(
        std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?,
    ))
}

pub fn opt<T: std::fmt::Display>(v: Option<T>) -> String {
    v.map_or_else(String::new, |v| v.to_string())
}

/// The per-channel columns, last in every `study.csv` (so the columns before them keep their
/// bytes): the strict class's code, then against A and B each channel's error at the mean's
/// best shift and at its own, then each output channel's range over the reconstruction
/// window and each target's.
const CHANNEL_COLUMNS: &str = ",strict_class,e1_a,e2_a,e1_b,e2_b,e1_a_own,e2_a_own,e1_b_own,e2_b_own,y1_range,y2_range,d1_range_a,d2_range_a,d1_range_b,d2_range_b";

/// How many cells [`CHANNEL_COLUMNS`] names.
const CHANNEL_CELLS: usize = 15;

/// A result's cells under [`CHANNEL_COLUMNS`] (empty where it has no classification or was
/// stored before channels were judged).
fn channel_cells(r: &ClosedLoopResult) -> Vec<String> {
    let c = r.classification.as_ref();
    let errors = c.map(|c| [c.error_a, c.error_b]);
    let channels = errors.and_then(|[a, b]| Some([a.channels?, b.channels?]));
    let mut cells = vec![opt(strict_class_code(r).map(|code| code as i64))];
    for k in 0..2 {
        for i in 0..2 {
            cells.push(opt(errors.map(|e| e[k].per_channel[i])));
        }
    }
    for k in 0..2 {
        for i in 0..2 {
            cells.push(opt(channels.map(|ch| ch[k][i].error)));
        }
    }
    for i in 0..2 {
        cells.push(opt(channels.map(|ch| ch[0][i].output_range)));
    }
    for k in 0..2 {
        for i in 0..2 {
            cells.push(opt(channels.map(|ch| ch[k][i].target_range)));
        }
    }
    debug_assert_eq!(cells.len(), CHANNEL_CELLS);
    cells
}

/// Writes `study.csv` (deterministic columns only), `study.json` (every row in full),
/// `jobs.csv` (worker, duration, cached: these differ between runs), for small studies
/// `tails.csv` (the final outputs of every job), and `traces.csv` when traces were recorded.
pub fn write_study_files(
    results: &RunResults,
    out: &Path,
    timing: Option<&StudyTiming>,
) -> anyhow::Result<Vec<StudyRow>> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let rows = study_rows(results);
    let path = out.join("study.csv");
    let mut f = create_file(&path)?;
    // Columns only studies with a built body or a plan's subject have, so every other
    // study's file keeps its bytes.
    let any =
        |f: fn(&ClosedLoopResult) -> bool| rows.iter().any(|r| r.result.as_ref().is_some_and(f));
    let with_body = any(|r| !r.overrides.is_empty());
    let with_plan = any(|r| r.among.is_some());
    let with_label = any(|r| r.overrides.command_offset.is_some());
    let with_param = any(|r| r.parameter.is_some());
    let extra = |on: bool, cells: usize| if on { ",".repeat(cells) } else { String::new() };
    writeln!(
        f,
        "job,initial,target,face,p,q,steps,clipping,clipped,clip_triggered,clipped_fraction,diverged_step,class,attractor,error_a,error_b,output_range,acf_peak,acf_lag,initial_bottom_face,final_bottom_face,distance,speed,path_length,y1_maxima,y1_minima,physics_steps,k_pas,k_act{}{}{}{}{}",
        if with_body {
            ",body_k_pas,body_k_act,gravity,friction"
        } else {
            ""
        },
        if with_plan {
            ",plan_target,plan_errors"
        } else {
            ""
        },
        if with_param {
            ",parameter,value,link"
        } else {
            ""
        },
        if with_label { ",command_offset" } else { "" },
        CHANNEL_COLUMNS,
    )?;
    for row in &rows {
        let Some(r) = &row.result else {
            // The job, 12 empty cells, the attractor `failed`, 15 empty cells.
            writeln!(
                f,
                "{}{}failed{}{}{}{}{}{}",
                row.job,
                ",".repeat(13),
                ",".repeat(15),
                extra(with_body, 4),
                extra(with_plan, 2),
                extra(with_param, 3),
                extra(with_label, 1),
                extra(true, CHANNEL_CELLS),
            )?;
            continue;
        };
        // A continuation chain's further loops follow its own, as rows of the same job.
        let links = std::iter::once(r).chain(&r.continued).enumerate();
        for (link, r) in links {
            let (initial, target, face, p, q) = match r.initial {
                InitialCondition::Trained { target } => (
                    "trained",
                    target.to_string(),
                    String::new(),
                    String::new(),
                    String::new(),
                ),
                InitialCondition::Segment { index } => (
                    "segment",
                    index.to_string(),
                    String::new(),
                    String::new(),
                    String::new(),
                ),
                InitialCondition::Rest { face } => (
                    "rest",
                    String::new(),
                    face.to_string(),
                    String::new(),
                    String::new(),
                ),
                InitialCondition::Drive { p, q, face, .. } => (
                    "drive",
                    String::new(),
                    face.to_string(),
                    p.to_string(),
                    q.to_string(),
                ),
            };
            let c = r.classification.as_ref();
            let clipping = match r.clipping {
                Clipping::Off => "off".to_string(),
                Clipping::Always { min, max } => format!("always {min}..{max}"),
                Clipping::AfterDivergence { min, max } => format!("after_divergence {min}..{max}"),
            };
            let cells = [
                row.job.to_string(),
                initial.to_string(),
                target,
                face,
                p,
                q,
                r.steps.to_string(),
                clipping,
                r.clipped.to_string(),
                r.clip_triggered.to_string(),
                r.clipped_fraction.to_string(),
                opt(r.diverged.as_ref().map(|d| d.step)),
                (class_code(r) as i64).to_string(),
                attractor_label(r),
                opt(c.map(|c| c.error_a.error)),
                opt(c.map(|c| c.error_b.error)),
                opt(c.map(|c| c.output_range)),
                opt(c.map(|c| c.acf.value)),
                opt(c.and_then(|c| c.acf.lag)),
                opt(r.initial_bottom_face),
                opt(r.final_bottom_face),
                r.distance.to_string(),
                r.speed.to_string(),
                r.path_length.to_string(),
                r.y1_maxima.len().to_string(),
                r.y1_minima.len().to_string(),
                r.physics_steps.to_string(),
                opt(r.stiffness.or(r.retrain).map(|k| k.passive)),
                opt(r.stiffness.or(r.retrain).map(|k| k.actuator)),
            ];
            let mut cells = cells.to_vec();
            if with_body {
                let o = &r.overrides;
                cells.extend([o.k_pas, o.k_act, o.gravity, o.friction].map(opt));
            }
            if with_plan {
                let among = r.among.as_ref();
                cells.push(opt(among.and_then(|a| a.target.clone())));
                cells.push(among.map_or_else(String::new, |a| {
                    a.classification
                        .errors
                        .iter()
                        .map(|e| e.error.to_string())
                        .collect::<Vec<_>>()
                        .join(";")
                }));
            }
            if with_param {
                cells.push(opt(r.parameter.map(|v| v.param.as_str())));
                cells.push(opt(r.parameter.map(|v| v.value)));
                cells.push(link.to_string());
            }
            if with_label {
                cells.push(
                    r.overrides
                        .command_offset
                        .map_or_else(String::new, |c| format!("{};{}", c[0], c[1])),
                );
            }
            cells.extend(channel_cells(r));
            writeln!(f, "{}", cells.join(","))?;
        }
    }
    f.flush()?;
    let timing = timing.map(|t| {
        let (closed, simulated, stopped) = StudyTiming::steps_of(&rows);
        StudyTiming {
            closed_loop_steps: closed,
            simulated_closed_loop_steps: simulated,
            early_stopped_jobs: stopped,
            ..t.clone()
        }
    });
    let file = StudyJson { timing, rows };
    std::fs::write(out.join("study.json"), serde_json::to_string(&file)?)
        .with_context(|| format!("writing {}", out.join("study.json").display()))?;
    let rows = file.rows;
    let path = out.join("jobs.csv");
    let mut f = create_file(&path)?;
    writeln!(f, "job,worker_id,duration_s,cached,failure")?;
    let mut evaluations: Vec<_> = results.evaluations.iter().collect();
    evaluations.sort_by_key(|e| e.candidate_id.0);
    for e in evaluations {
        writeln!(
            f,
            "{},{},{},{},\"{}\"",
            e.candidate_id.0,
            e.worker_id,
            e.duration_s,
            e.cached,
            e.failure
                .clone()
                .unwrap_or_default()
                .replace(['"', ','], ";")
        )?;
    }
    f.flush()?;
    if rows
        .iter()
        .any(|r| r.result.as_ref().is_some_and(|r| !r.trace.is_empty()))
    {
        let path = out.join("traces.csv");
        let mut f = create_file(&path)?;
        writeln!(f, "job,step,y1,y2,com_x,com_y,com_z,touch_mask")?;
        for row in &rows {
            let Some(r) = &row.result else { continue };
            for t in &r.trace {
                writeln!(
                    f,
                    "{},{},{},{},{},{},{},{}",
                    row.job, t.step, t.y[0], t.y[1], t.com[0], t.com[1], t.com[2], t.touch
                )?;
            }
        }
        f.flush()?;
    }
    if rows
        .iter()
        .any(|r| r.result.as_ref().is_some_and(|r| !r.drive_touch.is_empty()))
    {
        let path = out.join("touch.csv");
        let mut f = create_file(&path)?;
        let sensors: Vec<String> = (0..12).map(|s| format!("touch_rate_node_{s}")).collect();
        writeln!(
            f,
            "job,p,q,window_start,window_end,bottom_face,{}",
            sensors.join(",")
        )?;
        for row in &rows {
            let Some(r) = &row.result else { continue };
            let (p, q) = match r.initial {
                InitialCondition::Drive { p, q, .. } => (p.to_string(), q.to_string()),
                _ => (String::new(), String::new()),
            };
            for t in &r.drive_touch {
                let rates: Vec<String> = t.rates.iter().map(f64::to_string).collect();
                writeln!(
                    f,
                    "{},{p},{q},{},{},{},{}",
                    row.job,
                    t.start,
                    t.end,
                    opt(t.bottom_face),
                    rates.join(",")
                )?;
            }
        }
        f.flush()?;
    }
    if rows.len() <= 100 {
        let path = out.join("tails.csv");
        let mut f = create_file(&path)?;
        writeln!(f, "job,k,y1,y2")?;
        for row in &rows {
            let Some(r) = &row.result else { continue };
            for (k, y) in r.tail.iter().enumerate() {
                writeln!(f, "{},{k},{},{}", row.job, y[0], y[1])?;
            }
        }
        f.flush()?;
    }
    Ok(rows)
}
