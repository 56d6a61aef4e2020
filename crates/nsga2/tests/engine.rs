//! Ask/tell behaviour: ids, errors, tell-order independence, checkpoints, failures.

use mfprc_nsga2::problems::problem;
use mfprc_nsga2::*;

fn zdt1_config(preset: Preset, seed: u64) -> EngineConfig {
    let p = problem("zdt1", None).unwrap();
    EngineConfig::paper(p.bounds().clone(), p.directions(), seed)
        .with_preset(preset)
        .with_population_size(16)
        .with_generations(12)
        .with_reference_point(p.reference_point())
}

fn eval(x: &[f64]) -> Outcome {
    Outcome::Objectives(problem("zdt1", None).unwrap().evaluate(x))
}

/// A deterministic evaluation that sometimes fails or returns non-finite values.
fn flaky(x: &[f64]) -> Outcome {
    let f = problem("zdt1", None).unwrap().evaluate(x);
    let tag = (x[1] * 1000.0) as u64 % 10;
    match tag {
        0 => Outcome::Failed,
        1 => Outcome::Objectives(vec![f[0], f64::NAN]),
        2 => Outcome::Objectives(vec![f64::INFINITY, f[1]]),
        3 => Outcome::Objectives(vec![f[0], f64::NEG_INFINITY]),
        _ => Outcome::Objectives(f),
    }
}

fn state(e: &Engine) -> Vec<u8> {
    bincode::serde::encode_to_vec(e, bincode::config::standard()).unwrap()
}

#[test]
fn paper_run_counts_and_ids() {
    let p = problem("zdt1", None).unwrap();
    let mut e = Engine::new(EngineConfig::paper(p.bounds().clone(), p.directions(), 3)).unwrap();
    assert_eq!(e.generation(), 0);
    let first: Vec<u64> = e.pending().iter().map(|c| c.id.0).collect();
    assert_eq!(first, (0..64).collect::<Vec<_>>());
    assert_eq!(e.ask(), e.pending().to_vec());
    let mut next = 0u64;
    let mut generations_seen = 0;
    while !e.is_finished() {
        let batch = e.ask();
        assert_eq!(batch.len(), 64);
        for c in &batch {
            assert_eq!(c.id.0, next, "ids are a running counter");
            assert!(p.bounds().contains(&c.genes));
            next += 1;
        }
        for c in batch {
            e.tell(c.id, eval(&c.genes)).unwrap();
        }
        generations_seen += 1;
    }
    assert_eq!(generations_seen, 101);
    assert_eq!(e.evaluations(), 6464);
    assert_eq!(e.generation(), 100);
    assert_eq!(e.history().len(), 101);
    assert_eq!(e.history()[100].evaluations, 6464);
    assert_eq!(e.population().len(), 64);
    assert!(e.pending().is_empty());
    assert_eq!(
        e.tell(CandidateId(0), eval(&[0.0; 30])),
        Err(TellError::Finished)
    );
}

#[test]
fn tell_progress_and_errors_leave_state_unchanged() {
    let mut e = Engine::new(zdt1_config(Preset::Default, 1)).unwrap();
    let batch = e.ask();
    let before = state(&e);
    assert_eq!(
        e.tell(CandidateId(999), eval(&batch[0].genes)),
        Err(TellError::UnknownId(CandidateId(999)))
    );
    assert_eq!(
        e.tell(batch[0].id, Outcome::Objectives(vec![1.0])),
        Err(TellError::WrongLength {
            id: batch[0].id,
            expected: 2,
            got: 1
        })
    );
    assert_eq!(state(&e), before);
    assert_eq!(
        e.tell(batch[3].id, eval(&batch[3].genes)),
        Ok(TellProgress::Waiting { remaining: 15 })
    );
    let after_one = state(&e);
    assert_eq!(
        e.tell(batch[3].id, eval(&batch[3].genes)),
        Err(TellError::AlreadyTold(batch[3].id))
    );
    assert_eq!(state(&e), after_one);
    assert!(e.pending().iter().all(|c| c.id != batch[3].id));
    assert!(e.pending().windows(2).all(|w| w[0].id < w[1].id));
    let mut last = None;
    for c in e.ask() {
        last = Some(e.tell(c.id, eval(&c.genes)).unwrap());
    }
    assert_eq!(last, Some(TellProgress::Advanced { completed: 0 }));
    assert_eq!(e.generation(), 1);
    // Ids of the finished generation are now unknown, not "already told".
    assert_eq!(
        e.tell(batch[0].id, eval(&batch[0].genes)),
        Err(TellError::UnknownId(batch[0].id))
    );
    let message = TellError::AlreadyTold(CandidateId(7)).to_string();
    assert_eq!(message, "candidate 7 was already told");
}

/// Tells a whole generation in the order given by `perm` (a permutation of its positions).
fn tell_generation(e: &mut Engine, f: fn(&[f64]) -> Outcome, perm: &dyn Fn(usize) -> Vec<usize>) {
    let batch = e.ask();
    for i in perm(batch.len()) {
        e.tell(batch[i].id, f(&batch[i].genes)).unwrap();
    }
}

#[test]
fn tell_order_does_not_matter() {
    for preset in [Preset::Paper, Preset::Default] {
        for f in [eval as fn(&[f64]) -> Outcome, flaky] {
            let mut a = Engine::new(zdt1_config(preset.clone(), 7)).unwrap();
            let mut b = Engine::new(zdt1_config(preset.clone(), 7)).unwrap();
            while !a.is_finished() {
                tell_generation(&mut a, f, &|n| (0..n).collect());
                tell_generation(&mut b, f, &|n| {
                    // reversed, then a random shuffle of that
                    let mut v: Vec<usize> = (0..n).rev().collect();
                    let mut r = Rng::seed_from_u64(n as u64);
                    for i in (1..n).rev() {
                        v.swap(i, r.index(i + 1));
                    }
                    v
                });
                assert_eq!(
                    state(&a),
                    state(&b),
                    "{preset:?} generation {}",
                    a.generation()
                );
            }
            assert!(b.is_finished());
        }
    }
}

#[test]
fn restore_between_any_two_tells_continues_bit_identically() {
    for preset in [Preset::Paper, Preset::Default] {
        // The uninterrupted reference run.
        let mut reference = Engine::new(zdt1_config(preset.clone(), 11)).unwrap();
        run_serial(&mut reference, flaky).unwrap();
        let final_state = state(&reference);
        // Checkpoint after every k-th tell, restore (bincode and JSON alternately), go on.
        for k in [1usize, 7, 16, 17, 50] {
            let mut e = Engine::new(zdt1_config(preset.clone(), 11)).unwrap();
            let mut told = 0usize;
            let mut use_json = false;
            while !e.is_finished() {
                let c = e.pending()[0].clone();
                e.tell(c.id, flaky(&c.genes)).unwrap();
                told += 1;
                if told.is_multiple_of(k) {
                    e = if use_json {
                        let text = serde_json::to_string(&e).unwrap();
                        serde_json::from_str(&text).unwrap()
                    } else {
                        let bytes = state(&e);
                        let (back, _): (Engine, usize) =
                            bincode::serde::decode_from_slice(&bytes, bincode::config::standard())
                                .unwrap();
                        assert_eq!(state(&back), bytes);
                        back
                    };
                    use_json = !use_json;
                }
            }
            assert_eq!(
                state(&e),
                final_state,
                "{preset:?} checkpoint every {k} tells"
            );
        }
    }
}

#[test]
fn json_checkpoint_keeps_non_finite_values() {
    let mut e = Engine::new(zdt1_config(Preset::Paper, 5)).unwrap();
    let batch = e.ask();
    e.tell(batch[0].id, Outcome::Objectives(vec![f64::NAN, 1.0]))
        .unwrap();
    e.tell(
        batch[1].id,
        Outcome::Objectives(vec![f64::INFINITY, f64::NEG_INFINITY]),
    )
    .unwrap();
    e.tell(batch[2].id, Outcome::Failed).unwrap();
    let text = serde_json::to_string(&e).unwrap();
    assert!(text.contains("\"nan\"") && text.contains("\"inf\"") && text.contains("\"-inf\""));
    let back: Engine = serde_json::from_str(&text).unwrap();
    assert_eq!(serde_json::to_string(&back).unwrap(), text);
    // After the generation completes, infinite crowding distances survive JSON too.
    let mut e = back;
    for c in e.ask() {
        e.tell(c.id, eval(&c.genes)).unwrap();
    }
    assert!(e.population().iter().any(|i| i.crowding.is_infinite()));
    let text = serde_json::to_string(&e).unwrap();
    let back: Engine = serde_json::from_str(&text).unwrap();
    assert_eq!(state(&back), state(&e));
}

#[test]
fn corrupt_checkpoints_are_refused() {
    let e = Engine::new(zdt1_config(Preset::Paper, 5)).unwrap();
    let mut v: serde_json::Value = serde_json::to_value(&e).unwrap();
    v["pending"][0]["id"] = serde_json::json!(12345);
    assert!(serde_json::from_value::<Engine>(v).is_err());
    let mut v: serde_json::Value = serde_json::to_value(&e).unwrap();
    v["config"]["population_size"] = serde_json::json!(1);
    assert!(serde_json::from_value::<Engine>(v).is_err());
}

#[test]
fn same_seed_same_run_different_seed_different_run() {
    let run = |seed| {
        let mut e = Engine::new(zdt1_config(Preset::Default, seed)).unwrap();
        run_serial(&mut e, eval).unwrap();
        state(&e)
    };
    assert_eq!(run(1), run(1));
    assert_ne!(run(1), run(2));
}

#[test]
fn failures_and_non_finite_rank_behind_finite() {
    for preset in [Preset::Paper, Preset::Default] {
        let mut e = Engine::new(zdt1_config(preset.clone(), 2)).unwrap();
        run_serial(&mut e, flaky).unwrap();
        // Plenty of valid candidates exist, so none of the invalid ones survive.
        assert!(e.population().iter().all(|i| i.is_valid()), "{preset:?}");
        assert!(e.history().iter().any(|h| h.failed > 0));
        let front = e.pareto_front();
        assert!(!front.is_empty() && front.iter().all(|i| i.rank == 0 && i.is_valid()));
    }
    // A generation that is mostly invalid keeps every valid member and ranks the rest last.
    let mut e = Engine::new(zdt1_config(Preset::Paper, 3)).unwrap();
    let batch = e.ask();
    for (i, c) in batch.iter().enumerate() {
        let outcome = match i % 4 {
            0 => eval(&c.genes),
            1 => Outcome::Failed,
            2 => Outcome::Objectives(vec![f64::NAN, f64::NAN]),
            _ => Outcome::Objectives(vec![-f64::INFINITY, 0.0]),
        };
        e.tell(c.id, outcome).unwrap();
    }
    let worst_valid = e
        .population()
        .iter()
        .filter(|i| i.is_valid())
        .map(|i| i.rank)
        .max()
        .unwrap();
    for ind in e.population() {
        if !ind.is_valid() {
            assert_eq!(ind.rank, worst_valid + 1);
            assert_eq!(ind.crowding, 0.0);
            assert!(ind.objectives().is_none());
        }
    }
    assert_eq!(e.history()[0].failed, 12);
    // Everything failing still runs to the end without panicking.
    let mut e = Engine::new(zdt1_config(Preset::Default, 4)).unwrap();
    run_serial(&mut e, |_| Outcome::Failed).unwrap();
    assert!(e.pareto_front().is_empty());
    assert!(
        e.history()
            .iter()
            .all(|h| h.objectives.is_empty() && h.hypervolume == Some(0.0))
    );
}

#[test]
fn maximisation_is_respected() {
    // Maximise (x0, 1 - x0) plus a penalty-free bonus: the front must move to the upper bound
    // of x1 when the objectives reward it.
    let bounds = Bounds::uniform(3, 0.0, 1.0).unwrap();
    let dirs = vec![Direction::Maximize, Direction::Maximize];
    for preset in [Preset::Paper, Preset::Default] {
        let cfg = EngineConfig::paper(bounds.clone(), dirs.clone(), 1)
            .with_preset(preset.clone())
            .with_generations(40)
            .with_population_size(20)
            .with_reference_point(vec![0.0, 0.0]);
        let mut e = Engine::new(cfg).unwrap();
        run_serial(&mut e, |x| {
            Outcome::Objectives(vec![x[0] * x[1], (1.0 - x[0]) * x[1]])
        })
        .unwrap();
        let mean_x1: f64 = e.population().iter().map(|i| i.genes[1]).sum::<f64>() / 20.0;
        assert!(mean_x1 > 0.95, "{preset:?}: {mean_x1}");
        let hv = e.history().last().unwrap().hypervolume.unwrap();
        assert!(hv > 0.45, "{preset:?}: {hv}"); // the true front x + y = 1 has 0.5
    }
}

#[test]
fn invalid_configs_are_refused() {
    let b = Bounds::uniform(2, 0.0, 1.0).unwrap();
    let d = vec![Direction::Minimize; 2];
    let ok = EngineConfig::paper(b.clone(), d.clone(), 0);
    assert!(Engine::new(ok.clone()).is_ok());
    assert_eq!(
        Bounds::new(vec![0.0], vec![1.0, 2.0]),
        Err(ConfigError::BoundsLength { lower: 1, upper: 2 })
    );
    assert!(Bounds::new(vec![1.0], vec![0.0]).is_err());
    assert!(Bounds::new(vec![f64::NAN], vec![0.0]).is_err());
    assert!(Bounds::new(vec![], vec![]).is_err());
    assert!(Engine::new(ok.clone().with_population_size(1)).is_err());
    assert!(
        Engine::new(EngineConfig {
            directions: vec![],
            ..ok.clone()
        })
        .is_err()
    );
    assert!(Engine::new(ok.clone().with_reference_point(vec![1.0])).is_err());
    let mut bad = Algorithm::paper();
    bad.variation = Variation::Or {
        crossover_prob: 1.5,
    };
    assert!(Engine::new(ok.clone().with_preset(Preset::Custom(bad))).is_err());
    assert_eq!(
        ConfigError::PopulationSize(1).to_string(),
        "population size must be at least 2, got 1"
    );
}

#[test]
fn fixed_genes_and_custom_operators_work() {
    let b = Bounds::new(vec![0.0, 0.5, 0.0], vec![1.0, 0.5, 1.0]).unwrap();
    let d = vec![Direction::Minimize; 2];
    for crossover in [
        Crossover::Uniform { swap_prob: 0.5 },
        Crossover::Blend { alpha: 0.5 },
        Crossover::Sbx {
            eta: 20.0,
            gene_prob: 0.5,
        },
    ] {
        let alg = Algorithm {
            crossover,
            ..Algorithm::paper()
        };
        let cfg = EngineConfig::paper(b.clone(), d.clone(), 9)
            .with_preset(Preset::Custom(alg))
            .with_generations(10);
        let mut e = Engine::new(cfg).unwrap();
        let mut seen = 0;
        while !e.is_finished() {
            for c in e.ask() {
                assert!(b.contains(&c.genes) && c.genes[1] == 0.5);
                seen += 1;
                e.tell(
                    c.id,
                    Outcome::Objectives(vec![c.genes[0], 1.0 - c.genes[0] + c.genes[2]]),
                )
                .unwrap();
            }
        }
        assert_eq!(seen, 64 * 11);
    }
}

#[test]
fn statistics_are_consistent() {
    let mut e = Engine::new(zdt1_config(Preset::Default, 8)).unwrap();
    run_serial(&mut e, eval).unwrap();
    for (g, h) in e.history().iter().enumerate() {
        assert_eq!(h.generation as usize, g);
        assert_eq!(h.evaluations, 16 * (g as u64 + 1));
        assert_eq!(h.objectives.len(), 2);
        for s in &h.objectives {
            assert!(s.min <= s.mean && s.mean <= s.max && s.std >= 0.0);
        }
        assert!(h.front_size >= 1 && h.front_size <= 16);
    }
    let last = e.history().last().unwrap();
    let front: Vec<Vec<f64>> = e
        .pareto_front()
        .iter()
        .map(|i| i.objectives().unwrap().to_vec())
        .collect();
    assert_eq!(last.front_size, front.len());
    assert_eq!(last.hypervolume, Some(hypervolume(&front, &[1.1, 1.1])));
    let f1: Vec<f64> = e
        .population()
        .iter()
        .map(|i| i.objectives().unwrap()[0])
        .collect();
    let mean = f1.iter().sum::<f64>() / 16.0;
    assert!((last.objectives[0].mean - mean).abs() < 1e-15);
    // ZDT1 from a random start: the final front is at least as good as the initial one.
    assert!(last.hypervolume.unwrap() >= e.history()[0].hypervolume.unwrap());
}

#[test]
fn pinned_trajectory() {
    // Pins the exact output for a seed: any change to the RNG, the operators or the
    // selection shows up here. The values hold on every IEEE-754 machine (the operators use
    // the crate's own exp/ln, not the platform libm).
    let mut e = Engine::new(zdt1_config(Preset::Paper, 2024)).unwrap();
    run_serial(&mut e, eval).unwrap();
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    for ind in e.population() {
        for g in &ind.genes {
            h = (h ^ g.to_bits()).wrapping_mul(0x100_0000_01b3);
        }
    }
    let mut d = Engine::new(zdt1_config(Preset::Default, 2024)).unwrap();
    run_serial(&mut d, eval).unwrap();
    let mut hd = 0xcbf2_9ce4_8422_2325u64;
    for ind in d.population() {
        for g in &ind.genes {
            hd = (hd ^ g.to_bits()).wrapping_mul(0x100_0000_01b3);
        }
    }
    assert_eq!(
        (h, hd),
        (12138115493497383997, 8849956624448106147),
        "update the pinned hashes only for an intended change"
    );
}

#[test]
fn degenerate_objectives_and_other_objective_counts() {
    // Constant objectives (everything ties), one objective, and four objectives with a
    // 4-D hypervolume in the statistics: all run to the end in both presets.
    let bounds = Bounds::uniform(4, -1.0, 1.0).unwrap();
    for preset in [Preset::Paper, Preset::Default] {
        let cfg = EngineConfig::paper(bounds.clone(), vec![Direction::Minimize; 2], 1)
            .with_preset(preset.clone())
            .with_generations(5)
            .with_reference_point(vec![2.0, 2.0]);
        let mut e = Engine::new(cfg).unwrap();
        run_serial(&mut e, |_| Outcome::Objectives(vec![1.0, 1.0])).unwrap();
        assert_eq!(e.pareto_front().len(), 64);
        assert_eq!(e.history().last().unwrap().hypervolume, Some(1.0));

        let cfg = EngineConfig::paper(bounds.clone(), vec![Direction::Minimize], 2)
            .with_preset(preset.clone())
            .with_generations(30)
            .with_reference_point(vec![10.0]);
        let mut e = Engine::new(cfg).unwrap();
        run_serial(&mut e, |x| {
            Outcome::Objectives(vec![x.iter().map(|v| v * v).sum()])
        })
        .unwrap();
        let best = e.history().last().unwrap().objectives[0].min;
        assert!(best < 0.05, "{preset:?}: {best}");

        let p = problem("dtlz2", Some(4)).unwrap();
        let cfg = EngineConfig::paper(p.bounds().clone(), p.directions(), 3)
            .with_preset(preset.clone())
            .with_generations(10)
            .with_reference_point(p.reference_point());
        let mut e = Engine::new(cfg).unwrap();
        run_serial(&mut e, |x| Outcome::Objectives(p.evaluate(x))).unwrap();
        let hv: Vec<f64> = e.history().iter().map(|h| h.hypervolume.unwrap()).collect();
        assert!(hv[10] > hv[0], "{preset:?}: {hv:?}");
    }
}
