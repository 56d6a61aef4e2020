//! Crossover and mutation operators, each a transcription of its DEAP 1.4.4 counterpart
//! (same random draws in the same order, with this crate's [`Rng`]).

use crate::config::{Bounds, Crossover, Mutation};
use crate::math::pow;
use crate::rng::Rng;

/// Applies `op` to two children in place (they start as copies of the two parents).
pub fn crossover(op: &Crossover, c1: &mut [f64], c2: &mut [f64], bounds: &Bounds, rng: &mut Rng) {
    match *op {
        Crossover::Sbx { eta, gene_prob } => sbx(c1, c2, bounds, eta, gene_prob, rng),
        Crossover::Uniform { swap_prob } => {
            for (a, b) in c1.iter_mut().zip(c2.iter_mut()) {
                if rng.next_f64() < swap_prob {
                    std::mem::swap(a, b);
                }
            }
        }
        Crossover::Blend { alpha } => {
            for (i, (a, b)) in c1.iter_mut().zip(c2.iter_mut()).enumerate() {
                let (x1, x2) = (*a, *b);
                let gamma = (1.0 + 2.0 * alpha) * rng.next_f64() - alpha;
                let (lo, hi) = (bounds.lower[i], bounds.upper[i]);
                *a = ((1.0 - gamma) * x1 + gamma * x2).clamp(lo, hi);
                *b = (gamma * x1 + (1.0 - gamma) * x2).clamp(lo, hi);
            }
        }
    }
}

/// DEAP's `cxSimulatedBinaryBounded` with a configurable per-gene probability (DEAP: 0.5).
pub fn sbx(
    c1: &mut [f64],
    c2: &mut [f64],
    bounds: &Bounds,
    eta: f64,
    gene_prob: f64,
    rng: &mut Rng,
) {
    let exp = 1.0 / (eta + 1.0);
    for i in 0..c1.len() {
        if rng.next_f64() > gene_prob {
            continue;
        }
        if (c1[i] - c2[i]).abs() <= 1e-14 {
            continue;
        }
        let (xl, xu) = (bounds.lower[i], bounds.upper[i]);
        let x1 = c1[i].min(c2[i]);
        let x2 = c1[i].max(c2[i]);
        let rand = rng.next_f64();
        let spread = |beta: f64| {
            let alpha = 2.0 - pow(beta, -(eta + 1.0));
            if rand <= 1.0 / alpha {
                pow(rand * alpha, exp)
            } else {
                pow(1.0 / (2.0 - rand * alpha), exp)
            }
        };
        let beta_q = spread(1.0 + 2.0 * (x1 - xl) / (x2 - x1));
        let y1 = 0.5 * (x1 + x2 - beta_q * (x2 - x1));
        let beta_q = spread(1.0 + 2.0 * (xu - x2) / (x2 - x1));
        let y2 = 0.5 * (x1 + x2 + beta_q * (x2 - x1));
        let y1 = y1.max(xl).min(xu);
        let y2 = y2.max(xl).min(xu);
        if rng.next_f64() <= 0.5 {
            c1[i] = y2;
            c2[i] = y1;
        } else {
            c1[i] = y1;
            c2[i] = y2;
        }
    }
}

/// Applies `op` to `genes` in place.
pub fn mutate(op: &Mutation, genes: &mut [f64], bounds: &Bounds, rng: &mut Rng) {
    let n = genes.len();
    let default_prob = 1.0 / n as f64;
    match *op {
        Mutation::Resample { gene_prob } => {
            let p = gene_prob.unwrap_or(default_prob);
            for (i, g) in genes.iter_mut().enumerate() {
                if rng.next_f64() < p {
                    *g = rng.uniform(bounds.lower[i], bounds.upper[i]);
                }
            }
        }
        Mutation::Polynomial { eta, gene_prob } => {
            let p = gene_prob.unwrap_or(default_prob);
            polynomial(genes, bounds, eta, p, rng)
        }
    }
}

/// DEAP's `mutPolynomialBounded` (genes with `lower == upper` are left alone).
pub fn polynomial(genes: &mut [f64], bounds: &Bounds, eta: f64, gene_prob: f64, rng: &mut Rng) {
    let mut_pow = 1.0 / (eta + 1.0);
    for (i, g) in genes.iter_mut().enumerate() {
        if rng.next_f64() > gene_prob {
            continue;
        }
        let (xl, xu) = (bounds.lower[i], bounds.upper[i]);
        if xu <= xl {
            continue;
        }
        let x = *g;
        let delta_1 = (x - xl) / (xu - xl);
        let delta_2 = (xu - x) / (xu - xl);
        let rand = rng.next_f64();
        let delta_q = if rand < 0.5 {
            let xy = 1.0 - delta_1;
            let val = 2.0 * rand + (1.0 - 2.0 * rand) * pow(xy, eta + 1.0);
            pow(val, mut_pow) - 1.0
        } else {
            let xy = 1.0 - delta_2;
            let val = 2.0 * (1.0 - rand) + 2.0 * (rand - 0.5) * pow(xy, eta + 1.0);
            1.0 - pow(val, mut_pow)
        };
        *g = (x + delta_q * (xu - xl)).max(xl).min(xu);
    }
}

/// `n` genes uniformly within `bounds`, gene by gene (`random.uniform(lower, upper)`).
pub fn sample(bounds: &Bounds, rng: &mut Rng) -> Vec<f64> {
    bounds
        .lower
        .iter()
        .zip(&bounds.upper)
        .map(|(&lo, &hi)| rng.uniform(lo, hi))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn operators_stay_in_bounds() {
        let bounds = Bounds::new(vec![-1.0, 0.0, 2.0, 5.0], vec![1.0, 1.0, 3.0, 5.0]).unwrap();
        let mut rng = Rng::seed_from_u64(3);
        let ops = [
            Crossover::Sbx {
                eta: 20.0,
                gene_prob: 0.5,
            },
            Crossover::Sbx {
                eta: 0.5,
                gene_prob: 1.0,
            },
            Crossover::Uniform { swap_prob: 0.5 },
            Crossover::Blend { alpha: 0.5 },
        ];
        for _ in 0..2000 {
            let mut a = sample(&bounds, &mut rng);
            let mut b = sample(&bounds, &mut rng);
            for op in &ops {
                crossover(op, &mut a, &mut b, &bounds, &mut rng);
                assert!(
                    bounds.contains(&a) && bounds.contains(&b),
                    "{op:?} {a:?} {b:?}"
                );
            }
            mutate(
                &Mutation::Polynomial {
                    eta: 20.0,
                    gene_prob: Some(1.0),
                },
                &mut a,
                &bounds,
                &mut rng,
            );
            mutate(
                &Mutation::Resample {
                    gene_prob: Some(1.0),
                },
                &mut b,
                &bounds,
                &mut rng,
            );
            assert!(bounds.contains(&a) && bounds.contains(&b));
            assert_eq!(a[3], 5.0);
        }
    }
}
