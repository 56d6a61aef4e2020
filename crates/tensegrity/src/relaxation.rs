//! Projected gradient descent on tendons' elastic energy with bars as rigid node-to-node
//! constraints: the one relaxation both form-findings run, the six-bar's passive equilibrium
//! (`equilibrium.rs`, which computes L) and any structure's (`structure/form_finding.rs`).
//! Also the small vector helpers they and the hull share.

/// `a - b`.
pub(crate) fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// `a . b`.
pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `a x b`.
pub(crate) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `|a|`.
pub(crate) fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// What is relaxed: bars (end nodes, length) and cables (end nodes, stiffness, rest length),
/// the cables in the order their forces are summed.
#[derive(Debug)]
pub(crate) struct Members {
    pub(crate) bars: Vec<([usize; 2], f64)>,
    pub(crate) cables: Vec<([usize; 2], f64, f64)>,
}

impl Members {
    /// Each node's net cable force at `x`.
    pub(crate) fn forces(&self, x: &[[f64; 3]], forces: &mut [[f64; 3]]) {
        forces.iter_mut().for_each(|f| *f = [0.0; 3]);
        for &([i, j], k, rest) in &self.cables {
            let d = sub(x[j], x[i]);
            let length = norm(d);
            let tension = k * (length - rest);
            for a in 0..3 {
                let f = tension * d[a] / length;
                forces[i][a] += f;
                forces[j][a] -= f;
            }
        }
    }

    /// Largest net force or torque (about the bar's centre) over the bars.
    pub(crate) fn residual(&self, x: &[[f64; 3]], forces: &[[f64; 3]]) -> f64 {
        let mut worst: f64 = 0.0;
        for &([p, q], _) in &self.bars {
            let net = [0, 1, 2].map(|a| forces[p][a] + forces[q][a]);
            let half = sub(x[p], x[q]).map(|v| 0.5 * v);
            let torque = cross(half, sub(forces[p], forces[q]));
            worst = worst.max(norm(net)).max(norm(torque));
        }
        worst
    }

    /// Restores each bar's node-to-node length about its midpoint.
    pub(crate) fn project(&self, x: &mut [[f64; 3]]) {
        for &([p, q], l) in &self.bars {
            let mid = [0, 1, 2].map(|a| 0.5 * (x[p][a] + x[q][a]));
            let d = sub(x[p], x[q]);
            let s = 0.5 * l / norm(d).max(1e-12);
            for a in 0..3 {
                x[p][a] = mid[a] + s * d[a];
                x[q][a] = mid[a] - s * d[a];
            }
        }
    }

    /// Descends from `x` (bars projected first) with gradient step `step` until the residual
    /// is below `tolerance` or `max_iterations` steps were taken; `forces` holds the last
    /// forces. Answers the last residual (NaN if the descent overflowed: not converged) and
    /// the steps taken.
    pub(crate) fn descend(
        &self,
        x: &mut [[f64; 3]],
        forces: &mut [[f64; 3]],
        step: f64,
        max_iterations: u32,
        tolerance: f64,
    ) -> (f64, u32) {
        self.project(x);
        let mut residual = f64::INFINITY;
        let mut iterations = 0;
        while iterations < max_iterations {
            self.forces(x, forces);
            residual = self.residual(x, forces);
            if residual < tolerance {
                break;
            }
            for (p, f) in x.iter_mut().zip(forces.iter()) {
                for a in 0..3 {
                    p[a] += step * f[a];
                }
            }
            self.project(x);
            iterations += 1;
        }
        (residual, iterations)
    }
}
