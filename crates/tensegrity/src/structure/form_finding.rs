//! Form-finding: a structure's prestressed equilibrium when its robot file gives no node
//! coordinates (no gravity, no contact, actuators slack), and the check that it is stable.
//!
//! The method is the six-bar's (`crate::equilibrium`) made general, the same relaxation
//! (`crate::relaxation`): projected gradient descent on the cables' elastic energy `sum k (l - l0)^2 / 2`, the bars rigid node-to-node
//! constraints restored about their midpoints after each step. It is dynamic relaxation with
//! the inertia taken out: bar lengths are given, which the force-density method cannot take
//! (it fixes force-to-length ratios and finds lengths), and a descent ends at a minimum of
//! the energy, so a stable equilibrium is what it finds when one exists. Several fixed starts
//! (nodes on a sphere wider than the bars, from a keyed SplitMix64) are tried in turn; the
//! first that converges to a stable, fully tensioned form is the answer, so the result is a
//! function of the spec alone.
//!
//! Refusals, each with the reason: no start converged; a cable is slack at every equilibrium
//! found (the cable set cannot hold a prestress); or the equilibrium has a zero-stiffness
//! motion beyond the six rigid ones (a mechanism). Stability is read off the Hessian of the
//! energy on the bars' constraint tangent space, with the geometric stiffness of the cables'
//! tensions and the bars' compressions: its eigenvalues (Jacobi's method) must be positive
//! but for the rigid motions.

use super::hull::hull_faces;
use super::{MemberDefaults, StructureSpec};
use crate::relaxation::{Members, dot, norm, sub};

/// Form-finding's settings; `Default` is what robot files get.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FormFinding {
    /// Gradient steps per start (default 400 000).
    pub max_iterations: u32,
    /// Largest net force or torque on a bar at convergence, N or N m (default 1e-10).
    pub tolerance: f64,
    /// Starts tried before giving up (default 8).
    pub starts: u32,
}

impl Default for FormFinding {
    fn default() -> Self {
        FormFinding {
            max_iterations: 400_000,
            tolerance: 1e-10,
            starts: 8,
        }
    }
}

/// A structure's stable prestressed equilibrium.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Form {
    /// Node positions, centred on the origin, m.
    pub nodes: Vec<[f64; 3]>,
    /// Cable lengths in cable order, m.
    pub cable_lengths: Vec<f64>,
    /// Cable tensions, N (all positive).
    pub cable_tensions: Vec<f64>,
    /// Each bar's compression, N.
    pub bar_compressions: Vec<f64>,
    /// Each actuator's node-to-node length `L`, m.
    pub actuator_lengths: Vec<f64>,
    /// The hull's triangles (`hull::hull_faces`): the faces it can rest on.
    pub faces: Vec<[usize; 3]>,
    /// Smallest stiffness eigenvalue beyond the rigid motions, N/m.
    pub min_stiffness: f64,
    /// Largest remaining net force or torque on a bar.
    pub residual: f64,
    /// The start that gave it (0-based; with node coordinates, start 0 is theirs).
    pub start: u32,
    /// Gradient steps it took from that start.
    pub iterations: u32,
}

/// Why no stable prestressed form was found.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FormError {
    /// No start converged.
    #[error(
        "form-finding did not converge: residual {residual:e} after {iterations} steps from each of {starts} starts"
    )]
    NoEquilibrium {
        /// The residual of the first start.
        residual: f64,
        /// Steps each start ran.
        iterations: u32,
        /// Starts tried.
        starts: u32,
    },
    /// A cable was slack at every equilibrium found.
    #[error(
        "the cables cannot hold a prestress: structure.cables[{cable}] is slack at equilibrium ({length:.4} m, rest length {rest_length} m)"
    )]
    Slack {
        /// The cable's index.
        cable: usize,
        /// Its length at the equilibrium, m.
        length: f64,
        /// Its rest length, m.
        rest_length: f64,
    },
    /// The equilibrium moves without stiffness beyond the rigid motions.
    #[error(
        "the structure is a mechanism: its equilibrium has {modes} motion(s) without stiffness beyond the 6 rigid ones"
    )]
    Mechanism {
        /// Motions without stiffness beyond the rigid ones.
        modes: usize,
    },
}

/// SplitMix64, for the starts (the same generator `mfprc-attractor` keys its samples with).
fn splitmix(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
}

/// The structure's bars and cables with their values (defaults filled in).
fn members_of(spec: &StructureSpec, defaults: &MemberDefaults) -> Members {
    let lengths = spec.bar_lengths(defaults);
    Members {
        bars: spec
            .bars
            .iter()
            .zip(lengths)
            .map(|(b, l)| (b.nodes, l))
            .collect(),
        cables: spec
            .cables
            .iter()
            .map(|c| {
                (
                    c.nodes,
                    c.stiffness.unwrap_or(defaults.cable_stiffness).max(1e-9),
                    c.rest_length.unwrap_or(defaults.cable_rest_length),
                )
            })
            .collect(),
    }
}

/// Finds `spec`'s stable prestressed form (module docs). `spec` must be valid
/// ([`StructureSpec::validate`]).
pub fn find_form(
    spec: &StructureSpec,
    defaults: &MemberDefaults,
    settings: &FormFinding,
) -> Result<Form, FormError> {
    let members = members_of(spec, defaults);
    let n = spec.node_count();
    let longest = members.bars.iter().map(|b| b.1).fold(0.0, f64::max);
    let mut stiffest = vec![0.0; n];
    for &([i, j], k, _) in &members.cables {
        stiffest[i] += k;
        stiffest[j] += k;
    }
    let step = 1.0 / (2.0 * stiffest.iter().copied().fold(0.0, f64::max));
    let mut last_error = None;
    for start in 0..settings.starts {
        let mut x = match &spec.nodes {
            Some(nodes) if start == 0 => nodes.clone(),
            _ => {
                let mut state = 0x6d66_7072_635f_666fu64 ^ u64::from(start);
                (0..n)
                    .map(|_| {
                        let z = 2.0 * splitmix(&mut state) - 1.0;
                        let phi = std::f64::consts::TAU * splitmix(&mut state);
                        let r = (1.0 - z * z).sqrt();
                        [r * phi.cos(), r * phi.sin(), z].map(|v| 0.75 * longest * v)
                    })
                    .collect::<Vec<_>>()
            }
        };
        let mut forces = vec![[0.0; 3]; n];
        let (residual, iterations) = members.descend(
            &mut x,
            &mut forces,
            step,
            settings.max_iterations,
            settings.tolerance,
        );
        // A residual that overflowed to NaN has not converged either.
        if residual.is_nan() || residual >= settings.tolerance {
            last_error.get_or_insert(FormError::NoEquilibrium {
                residual,
                iterations,
                starts: settings.starts,
            });
            continue;
        }
        match judge(spec, &members, x, &forces, residual, start, iterations) {
            Ok(form) => return Ok(form),
            Err(e) => last_error = Some(e),
        }
    }
    Err(last_error.expect("at least one start"))
}

/// The form at an equilibrium `x`, or why it is not a stable prestressed one.
fn judge(
    spec: &StructureSpec,
    members: &Members,
    mut x: Vec<[f64; 3]>,
    forces: &[[f64; 3]],
    residual: f64,
    start: u32,
    iterations: u32,
) -> Result<Form, FormError> {
    let n = x.len();
    let mut centre = [0.0; 3];
    for p in &x {
        for a in 0..3 {
            centre[a] += p[a] / n as f64;
        }
    }
    for p in &mut x {
        *p = sub(*p, centre);
    }
    let cable_lengths: Vec<f64> = members
        .cables
        .iter()
        .map(|&([i, j], _, _)| norm(sub(x[i], x[j])))
        .collect();
    let cable_tensions: Vec<f64> = members
        .cables
        .iter()
        .zip(&cable_lengths)
        .map(|(&(_, k, rest), &l)| k * (l - rest))
        .collect();
    if let Some(c) = (0..cable_tensions.len()).find(|&c| cable_tensions[c] <= 0.0) {
        return Err(FormError::Slack {
            cable: c,
            length: cable_lengths[c],
            rest_length: members.cables[c].2,
        });
    }
    // A bar's compression: what its ends push against the cables' pull along its axis.
    let bar_compressions: Vec<f64> = members
        .bars
        .iter()
        .map(|&([p, q], l)| {
            let axis = sub(x[p], x[q]).map(|v| v / l);
            0.5 * (dot(forces[q], axis) - dot(forces[p], axis))
        })
        .collect();
    let min_stiffness = stiffness_beyond_rigid(members, &x, &cable_tensions, &bar_compressions)?;
    Ok(Form {
        faces: hull_faces(&x),
        actuator_lengths: spec
            .actuators
            .iter()
            .map(|a| norm(sub(x[a.nodes[0]], x[a.nodes[1]])))
            .collect(),
        nodes: x,
        cable_lengths,
        cable_tensions,
        bar_compressions,
        min_stiffness,
        residual,
        start,
        iterations,
    })
}

/// The smallest eigenvalue of the energy's Hessian on the bars' tangent space beyond the six
/// rigid motions, or `Mechanism` when more motions than those have none.
fn stiffness_beyond_rigid(
    members: &Members,
    x: &[[f64; 3]],
    tensions: &[f64],
    compressions: &[f64],
) -> Result<f64, FormError> {
    let dim = 3 * x.len();
    let mut h = vec![vec![0.0; dim]; dim];
    let mut add = |[i, j]: [usize; 2], axial: f64, force: f64| {
        let d = sub(x[j], x[i]);
        let l = norm(d);
        let u = d.map(|v| v / l);
        for a in 0..3 {
            for b in 0..3 {
                let identity = if a == b { 1.0 } else { 0.0 };
                let k = axial * u[a] * u[b] + force / l * (identity - u[a] * u[b]);
                h[3 * i + a][3 * i + b] += k;
                h[3 * j + a][3 * j + b] += k;
                h[3 * i + a][3 * j + b] -= k;
                h[3 * j + a][3 * i + b] -= k;
            }
        }
    };
    for (&(nodes, k, _), &t) in members.cables.iter().zip(tensions) {
        add(nodes, k, t);
    }
    for (&(nodes, _), &c) in members.bars.iter().zip(compressions) {
        // A strut: no axial term (its length is a constraint), the geometric term of a
        // negative tension.
        add(nodes, 0.0, -c);
    }
    // Project onto the motions that keep every bar's length: P = I - G^T G / 2, with G's rows
    // the bars' unit axes at their two ends (bars share no node, so G G^T = 2 I).
    let mut p: Vec<Vec<f64>> = (0..dim)
        .map(|r| (0..dim).map(|c| if r == c { 1.0 } else { 0.0 }).collect())
        .collect();
    for &([i, j], _) in &members.bars {
        let d = sub(x[i], x[j]);
        let u = d.map(|v| v / norm(d));
        let mut g = vec![0.0; dim];
        for a in 0..3 {
            g[3 * i + a] = u[a];
            g[3 * j + a] = -u[a];
        }
        for r in 0..dim {
            for c in 0..dim {
                p[r][c] -= 0.5 * g[r] * g[c];
            }
        }
    }
    let ph = multiply(&p, &h);
    let reduced = multiply(&ph, &p);
    let mut eigenvalues = jacobi_eigenvalues(reduced);
    eigenvalues.sort_by(f64::total_cmp);
    let largest = eigenvalues.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let zero = 1e-7 * largest.max(1e-12);
    // The bars' constrained directions and the 6 rigid motions are zero by construction.
    let expected = members.bars.len() + 6;
    let without = eigenvalues.iter().filter(|&&v| v <= zero).count();
    if without > expected {
        return Err(FormError::Mechanism {
            modes: without - expected,
        });
    }
    Ok(eigenvalues[expected.min(eigenvalues.len() - 1)])
}

fn multiply(a: &[Vec<f64>], b: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let n = a.len();
    let mut out = vec![vec![0.0; n]; n];
    for r in 0..n {
        for k in 0..n {
            let v = a[r][k];
            if v != 0.0 {
                for c in 0..n {
                    out[r][c] += v * b[k][c];
                }
            }
        }
    }
    out
}

/// Eigenvalues of a symmetric matrix by cyclic Jacobi rotations.
fn jacobi_eigenvalues(mut a: Vec<Vec<f64>>) -> Vec<f64> {
    let n = a.len();
    for _sweep in 0..100 {
        let off: f64 = (0..n)
            .flat_map(|r| (0..n).filter(move |&c| c != r).map(move |c| (r, c)))
            .map(|(r, c)| a[r][c] * a[r][c])
            .sum();
        let scale: f64 = (0..n).map(|r| a[r][r] * a[r][r]).sum::<f64>().max(1e-300);
        if off <= 1e-24 * scale {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                if a[p][q].abs() < 1e-300 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    let (akp, akq) = (a[k][p], a[k][q]);
                    a[k][p] = c * akp - s * akq;
                    a[k][q] = s * akp + c * akq;
                }
                for k in 0..n {
                    let (apk, aqk) = (a[p][k], a[q][k]);
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
            }
        }
    }
    (0..n).map(|r| a[r][r]).collect()
}
