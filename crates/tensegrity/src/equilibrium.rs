//! The passive equilibrium (no gravity, no contact, no actuators), found numerically.
//!
//! The paper defines L, the actuator length at this equilibrium, so L is computed here rather
//! than typed in. Form finding is projected gradient descent on the cables' elastic energy with
//! the bars as rigid node-to-node constraints, started from a perturbed, too-wide configuration.
//! Plain Rust in f64: it takes about a millisecond, and a physics-engine relaxation would need
//! artificial damping for the barely damped "breathing" mode (each cable's length is stationary
//! at Jessen's form, so tendon dampers do not act on it to first order).

use crate::relaxation::{Members, cross, dot, norm, sub};
use crate::spec::RobotSpec;
use crate::topology::{BAR_COUNT, CABLE_COUNT, CABLES, Face, NODE_COUNT, symmetric_nodes};

/// The equilibrium shape and its measured geometry.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Equilibrium {
    /// Node positions, centred on the origin, m.
    pub nodes: [[f64; 3]; NODE_COUNT],
    /// Distance between the axes of each parallel bar pair (bars 0-1, 2-3, 4-5), m.
    pub strut_spacing: [f64; 3],
    /// Cable lengths in cable order, m.
    pub cable_lengths: [f64; CABLE_COUNT],
    /// Mean cable tension, N.
    pub cable_tension: f64,
    /// Length of each actuator's node pair, m.
    pub actuator_lengths: [f64; 2],
    /// L: the mean of `actuator_lengths` (they are equal by symmetry), m.
    pub actuator_length: f64,
    /// Largest remaining net force or torque on a bar, N or N m.
    pub residual: f64,
    /// Gradient iterations used.
    pub iterations: u32,
}

/// The form finding did not converge (e.g. slack cables in an unusual spec).
#[derive(Debug, Clone, thiserror::Error)]
#[error(
    "passive equilibrium did not converge: residual {residual:e} after {iterations} iterations"
)]
pub struct EquilibriumError {
    /// The residual reached.
    pub residual: f64,
    /// Iterations run.
    pub iterations: u32,
}

const MAX_ITERATIONS: u32 = 500_000;
const TOLERANCE: f64 = 1e-11;

/// Finds the passive equilibrium of `spec`'s structure.
pub fn passive_equilibrium(spec: &RobotSpec) -> Result<Equilibrium, EquilibriumError> {
    let l = spec.bars.length;
    let k = spec.passive.stiffness.max(1e-9);
    let rest = spec.passive.rest_length;
    // Start 20 % too wide, with a fixed asymmetric perturbation, so the result is found, not
    // assumed.
    let mut x = symmetric_nodes(l, 0.6 * l);
    for (n, p) in x.iter_mut().enumerate() {
        let s = n as f64;
        p[0] += 0.02 * l * (1.3 * s).sin();
        p[1] += 0.02 * l * (2.1 * s + 0.4).sin();
        p[2] += 0.02 * l * (0.7 * s + 1.1).cos();
    }
    let members = Members {
        bars: (0..BAR_COUNT).map(|b| ([2 * b, 2 * b + 1], l)).collect(),
        cables: CABLES.iter().map(|&nodes| (nodes, k, rest)).collect(),
    };
    // Each node feels 4 cables: the energy Hessian is at most about 8 k, so this step is stable.
    let step = 1.0 / (8.0 * k);
    let mut forces = [[0.0; 3]; NODE_COUNT];
    let (residual, iterations) =
        members.descend(&mut x, &mut forces, step, MAX_ITERATIONS, TOLERANCE);
    // A residual that overflowed to NaN has not converged either.
    if residual.is_nan() || residual >= TOLERANCE {
        return Err(EquilibriumError {
            residual,
            iterations,
        });
    }
    let mut centre = [0.0; 3];
    for p in &x {
        for a in 0..3 {
            centre[a] += p[a] / NODE_COUNT as f64;
        }
    }
    for p in &mut x {
        *p = sub(*p, centre);
    }
    let cable_lengths = CABLES.map(|[i, j]| norm(sub(x[i], x[j])));
    let cable_tension =
        cable_lengths.iter().map(|&c| k * (c - rest)).sum::<f64>() / CABLE_COUNT as f64;
    let actuator_lengths = spec.actuators.nodes.map(|[i, j]| norm(sub(x[i], x[j])));
    let strut_spacing = [(0, 1), (2, 3), (4, 5)].map(|(a, b)| axis_distance(&x, a, b));
    Ok(Equilibrium {
        nodes: x,
        strut_spacing,
        cable_lengths,
        cable_tension,
        actuator_lengths,
        actuator_length: 0.5 * (actuator_lengths[0] + actuator_lengths[1]),
        residual,
        iterations,
    })
}

/// Distance between the (infinite) axes of bars `a` and `b`.
fn axis_distance(x: &[[f64; 3]; NODE_COUNT], a: usize, b: usize) -> f64 {
    let (p0, d0) = (x[2 * a + 1], sub(x[2 * a], x[2 * a + 1]));
    let (p1, d1) = (x[2 * b + 1], sub(x[2 * b], x[2 * b + 1]));
    let n = cross(d0, d1);
    let w = sub(p1, p0);
    if norm(n) < 1e-9 * dot(d0, d0) {
        let u = d0.map(|v| v / norm(d0));
        let along = dot(w, u);
        norm(sub(w, u.map(|v| v * along)))
    } else {
        dot(w, n).abs() / norm(n)
    }
}

/// The equilibrium nodes rotated so that `face`'s outward normal points down (-z).
pub(crate) fn face_down(eq: &Equilibrium, face: Face) -> [[f64; 3]; NODE_COUNT] {
    let [a, b, c] = face.nodes();
    let x = &eq.nodes;
    // Nodes are centred on the origin, so the face centroid points along the outward normal.
    let n = [0, 1, 2].map(|k| (x[a][k] + x[b][k] + x[c][k]) / 3.0);
    let rot = rotation_between(n, [0.0, 0.0, -1.0]);
    x.map(|p| [0, 1, 2].map(|r| rot[r][0] * p[0] + rot[r][1] * p[1] + rot[r][2] * p[2]))
}

/// Rotation matrix taking direction `from` onto direction `to` (Rodrigues).
pub(crate) fn rotation_between(from: [f64; 3], to: [f64; 3]) -> [[f64; 3]; 3] {
    let unit = |v: [f64; 3]| {
        let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        v.map(|c| c / n)
    };
    let (a, b) = (unit(from), unit(to));
    let v = [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ];
    let c = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let identity = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    if c < -1.0 + 1e-12 {
        // Opposite directions: half a turn about any axis perpendicular to `a`.
        let p = if a[0].abs() < 0.9 {
            [1.0, 0.0, 0.0]
        } else {
            [0.0, 1.0, 0.0]
        };
        let axis = unit([
            a[1] * p[2] - a[2] * p[1],
            a[2] * p[0] - a[0] * p[2],
            a[0] * p[1] - a[1] * p[0],
        ]);
        return [0, 1, 2].map(|r| [0, 1, 2].map(|s| 2.0 * axis[r] * axis[s] - identity[r][s]));
    }
    let vx = [[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]];
    let mut vx2 = [[0.0; 3]; 3];
    for r in 0..3 {
        for s in 0..3 {
            vx2[r][s] = (0..3).map(|k| vx[r][k] * vx[k][s]).sum();
        }
    }
    [0, 1, 2].map(|r| [0, 1, 2].map(|s| identity[r][s] + vx[r][s] + vx2[r][s] / (1.0 + c)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, rel: f64) -> bool {
        ((a - b) / b).abs() < rel
    }

    #[test]
    fn default_equilibrium_is_jessens_icosahedron() {
        let eq = passive_equilibrium(&RobotSpec::default()).unwrap();
        for s in eq.strut_spacing {
            assert!(close(s / 0.9, 0.5, 0.005), "spacing/length {}", s / 0.9);
        }
        for c in eq.cable_lengths {
            assert!(close(c, 0.551, 0.005), "cable {c}");
        }
        assert!(
            close(eq.actuator_length, 0.842, 0.005),
            "L {}",
            eq.actuator_length
        );
        assert!(
            close(eq.actuator_length, 0.84, 0.005),
            "paper's L {}",
            eq.actuator_length
        );
        // Exact analytic values of Jessen's form: sqrt(3/8) l and sqrt(14)/4 l.
        assert!(close(
            eq.cable_lengths[0],
            (3.0f64 / 8.0).sqrt() * 0.9,
            1e-9
        ));
        assert!(close(eq.actuator_length, 14f64.sqrt() / 4.0 * 0.9, 1e-9));
        assert!((eq.actuator_lengths[0] - eq.actuator_lengths[1]).abs() < 1e-9);
    }

    #[test]
    fn equilibrium_scales_with_bar_length_and_ignores_stiffness() {
        let mut spec = RobotSpec::default();
        spec.bars.length = 1.2;
        spec.passive.stiffness = 200.0;
        let eq = passive_equilibrium(&spec).unwrap();
        assert!(close(eq.actuator_length, 14f64.sqrt() / 4.0 * 1.2, 1e-8));
    }
}
