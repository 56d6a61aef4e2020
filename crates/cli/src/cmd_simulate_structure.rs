//! `mfprc simulate --robot FILE` for a structure (a robot file with a `[structure]`): the
//! open-loop drive of `cmd_simulate` on a `StructureRobot`, with the CSV, the summary and the
//! 3D replay sized by the structure (r1..r(2C) for C cables, a touch bit per node, its hull's
//! faces, its bars and cables drawn).

use crate::cmd_simulate::{SimulateArgs, SimulationSummary, parse_drive, report};
use crate::robot_file::StructureBody;
use anyhow::{Context, bail};
use mfprc_reservoir::metrics::{locomotion_distance, path_length};
use mfprc_tensegrity::RobotSpec;
use mfprc_tensegrity::structure::StructureRobot;
use std::io::Write;
use std::time::Instant;

/// Steps over which the CSV's bottom-face column is named, as the six-bar's.
const FACE_WINDOW: usize = 100;

pub(crate) fn run(
    args: SimulateArgs,
    spec: &RobotSpec,
    body: &StructureBody,
) -> anyhow::Result<()> {
    let name = args
        .robot
        .as_ref()
        .map_or_else(String::new, |p| p.display().to_string());
    let motors = body.structure.actuators.len();
    if motors != 2 {
        bail!(
            "{name} has {motors} actuators: the drive (Table 1's targets, --lissajous) has two \
             channels, so a structure needs exactly two actuators to be simulated"
        );
    }
    let faces = body.form.faces.len();
    let label = match args.face {
        None => 1,
        Some(f) if (1..=faces).contains(&usize::from(f)) => usize::from(f),
        Some(f) => bail!("--face {f} is not one of {name}'s faces 1..={faces}"),
    };
    let drive = parse_drive(&args)?;
    let started = Instant::now();
    let mut robot = StructureRobot::resting_on(spec, &body.structure, &body.form, label)
        .context("building the resting state")?;
    let model = mfprc_tensegrity::BodyModel::with_form(spec, &body.structure, body.form.clone());
    let mut replay = args.replay.recorder(&model)?;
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

    let mut obs = robot.new_observation();
    let nodes = obs.touch.len();
    let mut com = Vec::with_capacity(args.steps as usize);
    // One node after the other, one step after the other (`StructureRobot::touch_counts`).
    let mut touch: Vec<bool> = Vec::with_capacity(args.steps as usize * nodes);
    let mut max_spin: f64 = 0.0;
    let mut diverged = None;
    let mut physics_wall = 0.0;
    for t in 0..args.steps {
        let u = drive.at_step(t as i64);
        let stepping = Instant::now();
        robot.observe(&mut obs);
        physics_wall += stepping.elapsed().as_secs_f64();
        com.push(obs.com);
        touch.extend_from_slice(&obs.touch);
        max_spin = obs.axial_spin.iter().fold(max_spin, |m, s| m.max(s.abs()));
        let face = robot
            .bottom_face(&robot.touch_counts(&touch, FACE_WINDOW))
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
    let counts = robot.touch_counts(&touch, window);
    let face = robot.bottom_face(&counts);
    let corners = face.map(|f| body.form.faces[f - 1]);
    let summary = SimulationSummary {
        control_steps: robot.control_step(),
        diverged,
        window,
        distance_m: distance,
        speed_m_s: distance / (window as f64 * spec.control_period()),
        path_length_m: path_length(&com, window),
        start_face: u8::try_from(label).unwrap_or(u8::MAX),
        bottom_face: face.map(|f| u8::try_from(f).unwrap_or(u8::MAX)),
        bottom_face_nodes: corners,
        touch_rates: counts
            .iter()
            .map(|&c| f64::from(c) / window.max(1) as f64)
            .collect(),
        max_axial_spin_rad_s: max_spin,
        wall_s: started.elapsed().as_secs_f64(),
        physics_steps_per_s: robot.physics_steps() as f64 / physics_wall,
    };
    let face_line = match (face, corners) {
        (Some(f), Some([a, b, c])) => format!("{f} of {faces} (nodes {a}, {b}, {c})"),
        _ => "none (top three touching nodes are not a face)".to_string(),
    };
    let replay = replay.map(|r| r.finish());
    report(&args, &summary, &face_line, replay.as_ref())
}
