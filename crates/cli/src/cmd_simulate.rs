//! `mfprc simulate`: open-loop drive of the robot file's body (the six-bar or any structure)
//! with a Lissajous signal: a CSV sized by the body (r1..rN for its N channels, a touch bit
//! per node, its faces), the summary and an optional 3D replay.

use anyhow::{Context, bail};
use mfprc_reservoir::metrics::{locomotion_distance, path_length};
use mfprc_reservoir::{Phenotype, Sinusoid, Target, TargetId};
use mfprc_tensegrity::FaceTally;
use serde::Serialize;
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

/// Steps over which the CSV's bottom-face column is named.
const FACE_WINDOW: usize = 100;

/// Arguments of `mfprc simulate`.
#[derive(Debug, clap::Args)]
pub struct SimulateArgs {
    /// Robot file (TOML): the six-bar's spec, or any structure with a `[structure]`
    /// (robots/prism3.toml); default: the built-in robot (robots/default.toml).
    #[arg(long)]
    pub(crate) robot: Option<PathBuf>,
    /// Bottom face label of the resting state: 1..=20 for the six-bar (default: the robot
    /// spec's), 1..=F for a structure's F hull faces (default 1).
    #[arg(long)]
    pub(crate) face: Option<u8>,
    /// Control steps (10 ms each).
    #[arg(long, default_value_t = 20_000)]
    pub(crate) steps: u64,
    /// Which target of the paper's phenotype (its Table 1) drives the robot: a or b.
    #[arg(long, default_value = "a")]
    pub(crate) target: String,
    /// Custom drive instead of Table 2: "a1,omega1,phi1,b1,a2,omega2,phi2,b2".
    #[arg(long)]
    pub(crate) lissajous: Option<String>,
    /// Window (final control steps) for distance, speed, path length and bottom face.
    #[arg(long, default_value_t = 5_000)]
    pub(crate) window: usize,
    /// CSV output: step, time, u, COM, bottom face (trailing 100 steps), touch mask, r1..r48
    /// (a structure: r1..r(2C) for its C cables).
    #[arg(long, default_value = "simulate.csv")]
    pub(crate) out: PathBuf,
    /// Also write the summary as JSON to this file.
    #[arg(long)]
    pub(crate) summary_json: Option<PathBuf>,
    #[command(flatten)]
    pub(crate) replay: crate::replay_file::ReplayArgs,
}

/// What `mfprc simulate` prints.
#[derive(Debug, Serialize)]
struct SimulationSummary {
    pub(crate) control_steps: u64,
    pub(crate) diverged: Option<String>,
    pub(crate) window: usize,
    pub(crate) distance_m: f64,
    pub(crate) speed_m_s: f64,
    pub(crate) path_length_m: f64,
    pub(crate) start_face: u8,
    pub(crate) bottom_face: Option<u8>,
    pub(crate) bottom_face_nodes: Option<[usize; 3]>,
    pub(crate) touch_rates: Vec<f64>,
    pub(crate) max_axial_spin_rad_s: f64,
    /// The whole command, settling and CSV included.
    pub(crate) wall_s: f64,
    /// Physics steps over the time spent stepping and sensing the robot (no CSV, no settling).
    pub(crate) physics_steps_per_s: f64,
}

fn parse_drive(args: &SimulateArgs) -> anyhow::Result<Target> {
    if let Some(text) = &args.lissajous {
        let values: Vec<f64> = text
            .split(',')
            .map(|v| v.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .context("--lissajous takes 8 comma-separated numbers")?;
        let [a1, w1, p1, b1, a2, w2, p2, b2] = values[..] else {
            bail!("--lissajous takes 8 numbers, got {}", values.len());
        };
        if values.iter().any(|v| !v.is_finite()) {
            bail!("--lissajous values must be finite");
        }
        let channel = |amplitude, angular_frequency, phase, offset| Sinusoid {
            amplitude,
            angular_frequency,
            phase,
            offset,
        };
        return Ok(Target {
            channels: [channel(a1, w1, p1, b1), channel(a2, w2, p2, b2)],
        });
    }
    let id = match args.target.to_ascii_lowercase().as_str() {
        "a" => TargetId::A,
        "b" => TargetId::B,
        other => bail!("--target must be a or b, got `{other}`"),
    };
    Ok(Target::from_phenotype(&Phenotype::table2(), id))
}

/// The drive on the robot file's body (the six-bar or a structure, `BodyModel`).
pub(crate) fn run(args: SimulateArgs) -> anyhow::Result<()> {
    let file = crate::robot_file::load_robot_file(args.robot.as_deref())?;
    let spec = &file.spec;
    let model = &file.body;
    let name = args.robot.as_ref().map_or_else(
        || "the built-in robot".to_string(),
        |p| p.display().to_string(),
    );
    let motors = model.motor_count();
    if motors != 2 {
        bail!(
            "{name} has {motors} actuators: the drive (Table 1's targets, --lissajous) has two \
             channels, so a structure needs exactly two actuators to be simulated"
        );
    }
    let label = args.face.unwrap_or_else(|| model.resting_face());
    if model.check_face(label).is_err() {
        bail!(
            "--face {label} is not one of {name}'s faces 1..={}",
            model.face_count()
        );
    }
    let drive = parse_drive(&args)?;
    let started = Instant::now();
    let mut robot = model
        .resting_on(label)
        .context("building the resting state")?;
    let mut replay = args.replay.recorder(model)?;
    let segment = replay.as_mut().map(|r| r.begin("open loop", 0));
    let file = std::fs::File::create(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let mut csv = std::io::BufWriter::new(file);
    write!(
        csv,
        "step,time_s,u1,u2,com_x,com_y,com_z,bottom_face,touch_mask"
    )?;
    for k in 1..=robot.measurement_dim() {
        write!(csv, ",r{k}")?;
    }
    writeln!(csv)?;

    let faces = model.faces();
    let nodes = model.node_count();
    let mut obs = robot.new_observation();
    let mut com = Vec::with_capacity(args.steps as usize);
    // One node after the other, one step after the other.
    let mut touch: Vec<bool> = Vec::with_capacity(args.steps as usize * nodes);
    let mut max_spin: f64 = 0.0;
    let mut diverged = None;
    // The simulation's own time (stepping and sensing), not the CSV's: what `physics
    // steps/s` reports, comparable with the MuJoCo reference's bench_open_loop.py.
    let mut physics_wall = 0.0;
    for t in 0..args.steps {
        let u = drive.at_step(t as i64);
        let stepping = Instant::now();
        robot.observe(&mut obs);
        physics_wall += stepping.elapsed().as_secs_f64();
        com.push(obs.com);
        touch.extend_from_slice(&obs.touch);
        max_spin = obs.axial_spin.iter().fold(max_spin, |m, s| m.max(s.abs()));
        let face = faces
            .bottom_face_over(&touch, nodes, FACE_WINDOW)
            .unwrap_or(0);
        let mask = obs
            .touch
            .iter()
            .enumerate()
            .fold(0u64, |m, (i, &on)| m | (u64::from(on) << i));
        write!(
            csv,
            "{t},{:.2},{},{},{},{},{},{face},{mask}",
            t as f64 * spec.control_period(),
            u[0],
            u[1],
            obs.com[0],
            obs.com[1],
            obs.com[2]
        )?;
        for v in &obs.measurement {
            write!(csv, ",{v}")?;
        }
        writeln!(csv)?;
        if let (Some(r), Some(s)) = (replay.as_mut(), segment) {
            r.record_nodes(s, &obs.nodes, &obs.touch, u, None, Some(u));
        }
        let stepping = Instant::now();
        let stepped = robot.step(&u);
        physics_wall += stepping.elapsed().as_secs_f64();
        if let Err(e) = stepped {
            diverged = Some(e.to_string());
            break;
        }
    }
    csv.flush()?;
    let window = args.window.min(com.len());
    let distance = locomotion_distance(&com, window);
    let mut tally = FaceTally::new(nodes, faces.clone());
    for step in touch.chunks_exact(nodes).skip(com.len() - window) {
        tally.add(step);
    }
    let face = tally.bottom_face();
    let summary = SimulationSummary {
        control_steps: robot.control_step(),
        diverged,
        window,
        distance_m: distance,
        speed_m_s: distance / (window as f64 * spec.control_period()),
        path_length_m: path_length(&com, window),
        start_face: label,
        bottom_face: face,
        bottom_face_nodes: face.and_then(|f| faces.corners(f)),
        touch_rates: tally.rates(),
        max_axial_spin_rad_s: max_spin,
        wall_s: started.elapsed().as_secs_f64(),
        physics_steps_per_s: robot.physics_steps() as f64 / physics_wall,
    };
    let face_line = match face {
        Some(f) => faces.describe(f),
        None => "none (top three touching nodes are not a face)".to_string(),
    };
    let replay = replay.map(|r| r.finish());
    report(&args, &summary, &face_line, replay.as_ref())
}

/// Prints the summary, writes the replay and the summary's JSON, and fails if it diverged.
fn report(
    args: &SimulateArgs,
    summary: &SimulationSummary,
    face_line: &str,
    replay: Option<&mfprc_replay::Replay>,
) -> anyhow::Result<()> {
    println!("wrote {}", args.out.display());
    println!("control steps      {}", summary.control_steps);
    if let Some(why) = &summary.diverged {
        println!("DIVERGED           {why}");
    }
    println!("final window       {} steps", summary.window);
    println!("distance           {:.3} m", summary.distance_m);
    println!("speed              {:.4} m/s", summary.speed_m_s);
    println!("path length        {:.3} m", summary.path_length_m);
    println!("bottom face        {face_line}");
    println!(
        "max axial spin     {:.1} rad/s",
        summary.max_axial_spin_rad_s
    );
    println!("wall time          {:.2} s", summary.wall_s);
    println!("physics steps/s    {:.0}", summary.physics_steps_per_s);
    if let (Some(path), Some(r)) = (&args.replay.replay, replay) {
        crate::replay_file::write_replay(
            path,
            r,
            &format!("mfprc simulate: {} control steps", summary.control_steps),
        )?;
    }
    if let Some(path) = &args.summary_json {
        std::fs::write(path, serde_json::to_string_pretty(summary)?)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    if summary.diverged.is_some() {
        bail!("the simulation diverged");
    }
    Ok(())
}
