//! `mfprc structure`: reads a robot file with a `[structure]` (any tensegrity: bars, cables,
//! actuators, optional node coordinates), checks it, finds its stable prestressed form and
//! writes the form (`form.json`) and a figure of it (`structure.png`, `.svg`).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, bail};
use mfprc_tensegrity::structure::form_finding::{FormFinding, find_form};
use mfprc_tensegrity::structure::{MemberDefaults, parse_robot_file};

/// Arguments of `mfprc structure`.
#[derive(Debug, clap::Args)]
pub struct StructureArgs {
    /// A robot file with a `[structure]` table (robots/prism3.toml, robots/prism4.toml, ...).
    robot: PathBuf,
    /// Output folder for form.json and the figure.
    #[arg(long, default_value = "structure-out")]
    out: PathBuf,
}

pub fn run(args: StructureArgs) -> anyhow::Result<()> {
    let name = args.robot.display().to_string();
    let text = std::fs::read_to_string(&args.robot).with_context(|| format!("reading {name}"))?;
    let (spec, structure) = parse_robot_file(&text).with_context(|| format!("in {name}"))?;
    let Some(structure) = structure else {
        bail!(
            "{name} has no [structure]: it is the six-bar of robots/default.toml (see robots/prism3.toml for a structure)"
        );
    };
    let started = Instant::now();
    let form = find_form(
        &structure,
        &MemberDefaults::of(&spec),
        &FormFinding::default(),
    )
    .with_context(|| format!("in {name}"))?;
    let seconds = started.elapsed().as_secs_f64();
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let json = args.out.join("form.json");
    std::fs::write(&json, serde_json::to_string_pretty(&form)?)
        .with_context(|| format!("writing {}", json.display()))?;
    mfprc_figures::structure_figures(&args.out, &name, &structure, &form)?;
    let range = |v: &[f64]| {
        v.iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
                (lo.min(x), hi.max(x))
            })
    };
    let (t0, t1) = range(&form.cable_tensions);
    let (c0, c1) = range(&form.bar_compressions);
    println!(
        "{name}: {} bars, {} cables, {} actuators, {} nodes",
        structure.bars.len(),
        structure.cables.len(),
        structure.actuators.len(),
        form.nodes.len()
    );
    let from = if structure.nodes.is_some() && form.start == 0 {
        "from the file's coordinates".to_string()
    } else {
        format!("from start {}", form.start)
    };
    println!(
        "form found {from} in {} steps ({seconds:.2} s, residual {:.1e})",
        form.iterations, form.residual
    );
    println!(
        "faces              {} (triangles of the convex hull)",
        form.faces.len()
    );
    println!("cable tension      {t0:.2} .. {t1:.2} N");
    println!("bar compression    {c0:.2} .. {c1:.2} N");
    let lengths: Vec<String> = form
        .actuator_lengths
        .iter()
        .map(|l| format!("{l:.4}"))
        .collect();
    println!("actuator lengths   {} m (L of each)", lengths.join(", "));
    println!(
        "softest motion     {:.2} N/m (beyond the 6 rigid ones)",
        form.min_stiffness
    );
    println!(
        "wrote {} (form.json, structure.png, structure.svg)",
        args.out.display()
    );
    Ok(())
}
