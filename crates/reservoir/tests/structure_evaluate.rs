//! The paper's procedure on other bodies (`StructureEvaluator`): the shipped prisms train a
//! readout on their own reservoir and close the loop; the evaluation is deterministic, and
//! what cannot run is a recorded failure.

use mfprc_reservoir::{EvalConfig, EvalFailure, Phenotype, StructureBody, StructureEvaluator};
use mfprc_tensegrity::RobotSpec;
use mfprc_tensegrity::structure::form_finding::{Form, FormFinding, find_form};
use mfprc_tensegrity::structure::{MemberDefaults, StructureSpec, parse_robot_file};

fn body(file: &str) -> (RobotSpec, StructureSpec, Form) {
    let path = format!("{}/../../robots/{file}", env!("CARGO_MANIFEST_DIR"));
    let (spec, structure) = parse_robot_file(&std::fs::read_to_string(path).unwrap()).unwrap();
    let structure = structure.unwrap();
    let form = find_form(
        &structure,
        &MemberDefaults::of(&spec),
        &FormFinding::default(),
    )
    .unwrap();
    (spec, structure, form)
}

#[test]
fn explore() {
    for file in ["prism3.toml", "prism4.toml"] {
        let (spec, structure, form) = body(file);
        let mut config = EvalConfig::default();
        config.robot = spec;
        let t = std::time::Instant::now();
        let e = StructureEvaluator::new().evaluate(
            &Phenotype::table2(),
            &config,
            StructureBody {
                structure: &structure,
                form: &form,
                face: 1,
            },
        );
        println!(
            "{file}: {:?} failures {:?} {:.1}s steps {} open {:?} closed {:?}",
            e.fitness,
            e.failures,
            t.elapsed().as_secs_f64(),
            e.physics_steps,
            e.open_loop,
            e.closed_loop
                .iter()
                .map(|c| c.as_ref().map(|c| (
                    c.classification.as_ref().map(|k| format!("{:?}", k.class)),
                    c.bottom_face,
                    c.distance
                )))
                .collect::<Vec<_>>()
        );
    }
}
