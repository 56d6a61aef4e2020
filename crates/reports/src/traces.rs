//! The time series of a reproduce, one schema for every CSV of one (the paper's procedure's
//! `open_loop_X.csv` and `closed_loop_X.csv`, a plan's `train_NAME.csv` and
//! `closed_loop_NAME.csv`) on every body: `step,time_s,d1,d2,u1,u2,y1,y2,com_x,com_y,com_z`
//! and the reservoir channels written (`r1..rN`, 1-based).

use std::io::Write;
use std::path::Path;

use anyhow::Context;
use mfprc_figures::EvaluationTrace;
use mfprc_reservoir::{RESERVOIR_STEP_SECONDS, Target};

/// The reservoir channels (0-based, of `dim`: the body's cable lengths, then their rates) the
/// CSVs carry: all of them, or by default the first four cables' lengths and their rates
/// (r1-r4 and r25-r28 on the six-bar; fewer on a body with fewer cables).
pub fn written_channels(dim: usize, all: bool) -> Vec<usize> {
    let cables = dim / 2;
    if all {
        (0..dim).collect()
    } else {
        let first = cables.min(4);
        (0..first).chain(cables..cables + first).collect()
    }
}

/// Writes one simulation's trace, the one schema of every reproduce CSV (the paper's
/// procedure's and a plan's, every body's): step, time, the target `d` (NaN where the
/// simulation has none), `u`, `y` (NaN in an open loop), the centre of mass and the reservoir
/// `channels` (`r1..rN`, 1-based).
pub fn write_trace_csv(
    path: &Path,
    trace: &EvaluationTrace,
    target: Option<&Target>,
    channels: &[usize],
) -> anyhow::Result<()> {
    let file =
        std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
    let mut out = std::io::BufWriter::new(file);
    write!(out, "step,time_s,d1,d2,u1,u2,y1,y2,com_x,com_y,com_z")?;
    for c in channels {
        write!(out, ",r{}", c + 1)?;
    }
    writeln!(out)?;
    for (n, &step) in trace.step.iter().enumerate() {
        let d = target.map_or([f64::NAN; 2], |t| t.at_step(step as i64));
        let (u, y, c) = (trace.u[n], trace.y[n], trace.com[n]);
        write!(
            out,
            "{step},{:.2},{},{},{},{},{},{},{},{},{}",
            step as f64 * RESERVOIR_STEP_SECONDS,
            d[0],
            d[1],
            u[0],
            u[1],
            y[0],
            y[1],
            c[0],
            c[1],
            c[2]
        )?;
        for &ch in channels {
            write!(out, ",{}", trace.channel(n, ch))?;
        }
        writeln!(out)?;
    }
    out.flush()?;
    Ok(())
}
