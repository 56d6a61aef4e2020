//! The quality bars, on seeds 1..=10 (pop 64, 100 generations, 6 464 evaluations):
//! the paper preset's median final hypervolume within 5 % of DEAP 1.4.4's, the default
//! preset's at least pymoo 0.6.2's NSGA2 defaults, on ZDT1 and DTLZ2. The runs are
//! deterministic, so this is a fixed check, not a flaky one (about a second in release).

use mfprc_nsga2::problems::problem;
use mfprc_nsga2::{Engine, EngineConfig, Outcome, Preset, hypervolume, run_serial};

fn median_hv(name: &str, preset: Preset) -> f64 {
    let p = problem(name, None).unwrap();
    let mut hv: Vec<f64> = (1..=10)
        .map(|seed| {
            let config = EngineConfig::paper(p.bounds().clone(), p.directions(), seed)
                .with_preset(preset.clone());
            let mut engine = Engine::new(config).unwrap();
            run_serial(&mut engine, |x| Outcome::Objectives(p.evaluate(x))).unwrap();
            assert_eq!(engine.evaluations(), 6464);
            let front: Vec<Vec<f64>> = engine
                .pareto_front()
                .iter()
                .filter_map(|i| i.objectives().map(<[f64]>::to_vec))
                .collect();
            hypervolume(&front, &p.reference_point())
        })
        .collect();
    hv.sort_by(f64::total_cmp);
    0.5 * (hv[4] + hv[5])
}

#[test]
fn paper_preset_matches_deap_on_zdt1() {
    let hv = median_hv("zdt1", Preset::Paper);
    assert!(
        (hv / 0.572 - 1.0).abs() < 0.05,
        "paper zdt1 median {hv}, DEAP 0.572"
    );
}

#[test]
fn paper_preset_matches_deap_on_dtlz2() {
    let hv = median_hv("dtlz2", Preset::Paper);
    assert!(
        (hv / 0.673 - 1.0).abs() < 0.05,
        "paper dtlz2 median {hv}, DEAP 0.673"
    );
}

#[test]
fn default_preset_reaches_pymoo_on_zdt1() {
    let hv = median_hv("zdt1", Preset::Default);
    assert!(hv >= 0.811, "default zdt1 median {hv}, pymoo 0.811");
}

#[test]
fn default_preset_reaches_pymoo_on_dtlz2() {
    let hv = median_hv("dtlz2", Preset::Default);
    assert!(hv >= 0.672, "default dtlz2 median {hv}, pymoo 0.672");
}
