//! What a study varies ([`StudyKind`]): its names on the command line and in specs, its
//! one-line help with the paper's figure, and what its jobs are called.

use serde::{Deserialize, Serialize};

/// What a study varies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StudyKind {
    /// Both trained initial conditions for a long closed loop.
    Persistence,
    /// Rest on each bottom face.
    Faces,
    /// Drives interpolating the targets over a `(p, q)` grid.
    Basin,
    /// A trained attractor, with and without a scripted perturbation.
    Switch,
    /// Both trained attractors over a post-learning `(k_pas, k_act)` map.
    Stiffness,
    /// Both trained attractors along a post-learning `k_act` slice.
    Bifurcation,
    /// Both trained attractors after training anew over a `(k_pas, k_act)` map.
    Region,
    /// Open-loop drives over a `(p, q)` grid, touch sensors over time windows.
    Touch,
    /// Given closed loops (representatives of an earlier study's attractors).
    Spectra,
    /// Rest on each face over a range of one body or environment parameter.
    Sweep,
    /// Random drives from random faces: basin fractions with confidence intervals.
    Stability,
    /// Attractors followed across a parameter, with sweeps up and down from neighbours.
    Continuation,
    /// One level of the minimal critical shock's bisection: one push per job.
    Shock,
    /// Finite-time Lyapunov exponents of attractors and the drives' conditional ones.
    Lyapunov,
}

impl StudyKind {
    /// Every kind, in the order the command line lists them.
    pub const ALL: [StudyKind; 14] = [
        StudyKind::Persistence,
        StudyKind::Faces,
        StudyKind::Basin,
        StudyKind::Switch,
        StudyKind::Stiffness,
        StudyKind::Bifurcation,
        StudyKind::Region,
        StudyKind::Touch,
        StudyKind::Spectra,
        StudyKind::Sweep,
        StudyKind::Stability,
        StudyKind::Continuation,
        StudyKind::Shock,
        StudyKind::Lyapunov,
    ];

    /// What the kind does, in one line, with the paper's figure (`mfprc study --help`).
    pub fn about(self) -> &'static str {
        match self {
            StudyKind::Persistence => {
                "Both trained attractors from s_A^I and s_B^I in closed loop, 80 000 steps by default (Fig. 3, which gives no length)"
            }
            StudyKind::Faces => "From rest on each of the 20 bottom faces (Fig. 5)",
            StudyKind::Basin => {
                "From the end of drives u_{p,q} over a (p, q) grid, with zoom levels (Figs. 7, 11)"
            }
            StudyKind::Switch => "A trained attractor, then a scripted push (Fig. 6)",
            StudyKind::Stiffness => {
                "Post-learning: both trained attractors over a (k_pas, k_act) map, readout kept (Fig. 8a, c)"
            }
            StudyKind::Bifurcation => {
                "Post-learning: both trained attractors along k_act at one k_pas, as a bifurcation diagram of y1's extrema (Fig. 8b)"
            }
            StudyKind::Region => {
                "Pre-learning: the whole training again for each (k_pas, k_act), then both closed loops: the region of multifunctionality (Fig. 9)"
            }
            StudyKind::Touch => {
                "Open-loop drives u_{p,q} over a (p, q) grid alone: touch sensors and bottom face over time windows (Fig. 12)"
            }
            StudyKind::Spectra => {
                "ACF and power spectrum of each distinct attractor of an earlier study (`--of DIR`, Fig. 10)"
            }
            StudyKind::Sweep => {
                "Beyond the paper: from rest on each face over a range of gravity, friction or a stiffness, the body built at each value (parameter-selected behaviours)"
            }
            StudyKind::Stability => {
                "Beyond the paper: basin stability, each attractor's fraction of random drives u_{p,q} from random faces with a 95 % interval"
            }
            StudyKind::Continuation => {
                "Beyond the paper: attractors as branches across k_act, k_pas, gravity or friction, with sweeps up and down from each neighbour's end state (hysteresis)"
            }
            StudyKind::Lyapunov => {
                "Beyond the paper: the largest finite-time Lyapunov exponent of each attractor (the trained ones, or `--of DIR`'s) and the conditional exponent of the training drives"
            }
            StudyKind::Shock => {
                "Beyond the paper: the minimal critical shock, the smallest push on a node that moves a trained attractor into another (bisection on a grid of nodes and directions; Fig. 6 as a threshold)"
            }
        }
    }

    /// What the kind's jobs are, for people: "open-loop drives" for `touch`, "jobs" for
    /// `continuation` (whose chains are jobs of many loops), else "closed loops".
    pub fn job_noun(self) -> &'static str {
        match self {
            StudyKind::Touch => "open-loop drives",
            StudyKind::Continuation => "jobs",
            _ => "closed loops",
        }
    }

    /// The name used in specs and on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            StudyKind::Persistence => "persistence",
            StudyKind::Faces => "faces",
            StudyKind::Basin => "basin",
            StudyKind::Switch => "switch",
            StudyKind::Stiffness => "stiffness",
            StudyKind::Bifurcation => "bifurcation",
            StudyKind::Region => "region",
            StudyKind::Touch => "touch",
            StudyKind::Spectra => "spectra",
            StudyKind::Sweep => "sweep",
            StudyKind::Stability => "stability",
            StudyKind::Continuation => "continuation",
            StudyKind::Shock => "shock",
            StudyKind::Lyapunov => "lyapunov",
        }
    }
}
