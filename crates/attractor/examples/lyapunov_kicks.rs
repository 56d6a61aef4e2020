//! Why a Lyapunov measurement's perturbation cannot be tiny on this body: after 20 000 steps of
//! Table 1's drive `d_B`, one copy is displaced from the reference by a fixed body tangent of
//! each size (1e-2 down to 1e-6, the neutral motions projected out), and both are driven on.
//! The printed reservoir-state distances grow alike for every size over the first steps, then
//! the small ones jump to an absolute floor of ~1e-4 to 1e-2 at random steps (contact events),
//! whatever their size (docs/studies.md, "Lyapunov exponents").
//!
//! ```sh
//! cargo run --release -p mfprc-attractor --example lyapunov_kicks
//! ```

use mfprc_attractor::{Subject, drive_signal, project_neutral};
use mfprc_reservoir::{EvalConfig, Evaluator, Phenotype};
use mfprc_tensegrity::{Face, Observation, Robot, TANGENT_DIM};

fn reservoir_state(robot: &Robot) -> Vec<f64> {
    let mut observation = Observation::default();
    robot.observe(&mut observation);
    observation.measurement.0.to_vec()
}

fn distance(a: &Robot, b: &Robot) -> f64 {
    let (x, y) = (reservoir_state(a), reservoir_state(b));
    x.iter()
        .zip(&y)
        .map(|(p, q)| (p - q) * (p - q))
        .sum::<f64>()
        .sqrt()
}

fn main() {
    let subject = Subject::train(
        "table2",
        &Phenotype::table2(),
        &EvalConfig::default(),
        &mut Evaluator::new(),
        &mut (),
    )
    .expect("Table 1's pair trains");
    let drive = drive_signal(&subject, 1.0, 1.0);
    let face = Face::from_label(subject.config.robot.resting.face.label()).expect("a face");
    let mut reference = Robot::resting_on(&subject.config.robot, face).expect("a resting state");
    for t in 0..20_000 {
        reference.step(drive.at_step(t)).expect("the drive runs");
    }
    println!("reservoir-state distance at steps 0, 1, 2, 3, 6, 11, ..., 56 after the displacement");
    for size in [1e-2, 1e-3, 1e-4, 1e-5, 1e-6] {
        let body = reference.body_state();
        let mut tangent = [0.0; TANGENT_DIM];
        for (i, v) in tangent.iter_mut().enumerate() {
            *v = ((i * 7919) as f64).sin();
        }
        project_neutral(&body, &mut tangent);
        let norm = tangent.iter().map(|x| x * x).sum::<f64>().sqrt();
        let tangent = tangent.map(|x| x / norm * size);
        let mut a = Robot::restore(&reference.snapshot()).expect("restores");
        let mut b = Robot::restore(&reference.snapshot()).expect("restores");
        b.set_body_state(&body.displaced(&tangent));
        let mut out = vec![format!("{:.2e}", distance(&a, &b))];
        for s in 0..60 {
            let u = drive.at_step(20_000 + s);
            a.step(u).expect("the drive runs");
            b.step(u).expect("the drive runs");
            if s < 3 || s % 5 == 0 {
                out.push(format!("{:.2e}", distance(&a, &b)));
            }
        }
        println!("size {size:.0e}: {}", out.join(" "));
    }
}
