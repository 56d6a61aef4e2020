//! Generic, seeded, checkpointable NSGA-II for bounded real vectors, driven by ask/tell.
//!
//! The engine is sans-io: it hands out [`Candidate`]s with stable [`CandidateId`]s and takes
//! their [`Outcome`]s in any order; it never calls a fitness function, reads a clock, the
//! environment or a file. One `u64` seed determines a run through the crate's own portable
//! [`Rng`] (xoshiro256\*\* seeded by SplitMix64), and the whole [`Engine`] serialises, so a run
//! restored from any checkpoint continues bit-identically.
//!
//! ```
//! use mfprc_nsga2::{problems, run_serial, Engine, EngineConfig, Outcome};
//!
//! let zdt1 = problems::problem("zdt1", None).unwrap();
//! let config = EngineConfig::paper(zdt1.bounds().clone(), zdt1.directions(), 1)
//!     .with_generations(5)
//!     .with_reference_point(zdt1.reference_point());
//! let mut engine = Engine::new(config).unwrap();
//! while !engine.is_finished() {
//!     for c in engine.ask() {
//!         let f = zdt1.evaluate(&c.genes);
//!         engine.tell(c.id, Outcome::Objectives(f)).unwrap();
//!     }
//! }
//! assert_eq!(engine.history().len(), 6);
//! # let mut again = Engine::new(engine.config().clone()).unwrap();
//! # run_serial(&mut again, |x| Outcome::Objectives(zdt1.evaluate(x))).unwrap();
//! # assert_eq!(again.population(), engine.population());
//! ```
//!
//! Presets ([`Preset`]): `Paper` is the paper's DEAP loop (as DEAP 1.4.4 runs it) ([`Algorithm::paper`]),
//! `Default` this crate's stronger setting ([`Algorithm::recommended`]); see the crate's
//! README for what each does and the measurements behind the choice.

mod config;
mod engine;
pub mod hypervolume;
pub mod math;
pub mod problems;
mod prune;
pub mod rng;
mod serde_float;
pub mod sort;
mod stats;
pub mod variation;

pub use config::{
    Algorithm, Bounds, ConfigError, Crossover, Direction, EngineConfig, FrontOrder, Mating,
    Mutation, Preset, Truncation, Variation,
};
pub use engine::{
    Candidate, CandidateId, Engine, Individual, Outcome, StateError, TellError, TellProgress,
    run_serial,
};
pub use hypervolume::{hypervolume, hypervolume_with_directions};
pub use rng::Rng;
pub use stats::{GenerationStats, ObjectiveStats};
