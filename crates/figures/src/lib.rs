//! Every figure mfprc draws, as PNG and SVG with plotters, in the paper's colours (A blue,
//! B orange, fixed point green, periodic red, other purple): those of `mfprc reproduce`
//! ([`reproduce_figures`], after the paper's Fig. 3), of an evolution
//! ([`evolution_figures`]: the objective curves of the paper's Fig. 2(d), the hypervolume,
//! the front by rank, the genes; [`evolution_figure_svg`] for the dashboard), and of the
//! attractor studies (the paper's Figs. 3, 5-12: persistence, faces, basins, switching,
//! post-learning stiffness and bifurcation, the pre-learning region, spectra, touch windows)
//! and those beyond the paper (stability, continuation, the minimal critical shock, Lyapunov exponents).
//!
//! Sans-io apart from the files it is asked to write: it takes the data (results, levels,
//! maps) and a folder, and text for PNG uses the font compiled in (`assets/DejaVuSans.ttf`).

mod basin;
mod chart;
mod continuation;
mod error;
mod evolution;
mod faces;
mod lyapunov;
mod panels;
mod plan;
mod reproduce;
mod shock;
mod spectra;
mod stability;
mod stiffness;
mod structure;
mod style;
mod sweep;
mod switch;
#[cfg(test)]
mod tests;
mod touch;

pub use basin::basin_figures;
pub use continuation::{
    ContinuationBranch, ContinuationChain, ContinuationChart, continuation_figures,
};
pub use error::{FigureError, Result};
pub use evolution::{
    EvolutionData, evolution_figure_svg, evolution_figures, gene_names, run_evolution_figure_svg,
    run_evolution_figures,
};
pub use faces::{faces_figures, persistence_figures};
pub use lyapunov::{LyapunovChart, LyapunovCurve, lyapunov_figures};
pub use plan::{PlanTrace, plan_figures};
pub use reproduce::{EvaluationTrace, reproduce_figures};
pub use shock::{ShockChart, ShockDestination, ShockRayResult, shock_figures};
pub use spectra::{
    AttractorSpectra, BifurcationExample, bifurcation_example_figures, spectra_figures,
};
pub use stability::{StabilityAttractor, StabilityChart, stability_figures};
pub use stiffness::{BifurcationSlice, StiffnessMap, bifurcation_figures, stiffness_figures};
pub use structure::structure_figures;
pub use style::{BasinLevel, ClassIds, with_ids};
pub use sweep::{SweepMap, sweep_figures};
pub use switch::switch_figures;
pub use touch::{TouchGrid, touch_figures};
