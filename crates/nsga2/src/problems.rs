//! Standard multi-objective test problems (all minimised), as defined by Zitzler, Deb &
//! Thiele (2000) and Deb, Thiele, Laumanns & Zitzler (2002), with the formulas of pymoo
//! 0.6.2 so figures compare directly.
//!
//! | problem | genes `n` | objectives | bounds |
//! |---|---|---|---|
//! | ZDT1, ZDT2, ZDT3 | 30 | 2 | `[0, 1]` |
//! | ZDT4 | 10 | 2 | `x1 in [0, 1]`, others `[-5, 5]` |
//! | ZDT6 | 10 | 2 | `[0, 1]` |
//! | DTLZ1 | `M + 4` (k = 5) | `M` (default 3) | `[0, 1]` |
//! | DTLZ2-DTLZ6 | `M + 9` (k = 10) | `M` | `[0, 1]` |
//! | DTLZ7 | `M + 19` (k = 20) | `M` | `[0, 1]` |

use std::f64::consts::PI;

use crate::config::{Bounds, Direction};

/// Which function a [`Problem`] evaluates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Zdt1,
    Zdt2,
    Zdt3,
    Zdt4,
    Zdt6,
    Dtlz1,
    Dtlz2,
    Dtlz3,
    Dtlz4,
    Dtlz5,
    Dtlz6,
    Dtlz7,
}

/// A test problem: bounds, directions (all [`Direction::Minimize`]) and its function.
#[derive(Clone, Debug, PartialEq)]
pub struct Problem {
    name: &'static str,
    kind: Kind,
    n_obj: usize,
    bounds: Bounds,
}

/// Names accepted by [`problem`] (lowercase; the lookup ignores case).
pub const PROBLEM_NAMES: &[&str] = &[
    "zdt1", "zdt2", "zdt3", "zdt4", "zdt6", "dtlz1", "dtlz2", "dtlz3", "dtlz4", "dtlz5", "dtlz6",
    "dtlz7",
];

/// The most objectives a DTLZ problem may have here (a run spec allows 10).
pub const MAX_DTLZ_OBJECTIVES: usize = 1000;

/// The problem called `name` (case-insensitive) with its usual number of genes; `n_obj`
/// sets the DTLZ objective count (default 3, at least 2, at most [`MAX_DTLZ_OBJECTIVES`]) and
/// must be `None` or `Some(2)` for ZDT. `None` for an unknown name or an impossible objective
/// count.
pub fn problem(name: &str, n_obj: Option<usize>) -> Option<Problem> {
    let lower = name.to_ascii_lowercase();
    let (name, kind) = match lower.as_str() {
        "zdt1" => ("zdt1", Kind::Zdt1),
        "zdt2" => ("zdt2", Kind::Zdt2),
        "zdt3" => ("zdt3", Kind::Zdt3),
        "zdt4" => ("zdt4", Kind::Zdt4),
        "zdt6" => ("zdt6", Kind::Zdt6),
        "dtlz1" => ("dtlz1", Kind::Dtlz1),
        "dtlz2" => ("dtlz2", Kind::Dtlz2),
        "dtlz3" => ("dtlz3", Kind::Dtlz3),
        "dtlz4" => ("dtlz4", Kind::Dtlz4),
        "dtlz5" => ("dtlz5", Kind::Dtlz5),
        "dtlz6" => ("dtlz6", Kind::Dtlz6),
        "dtlz7" => ("dtlz7", Kind::Dtlz7),
        _ => return None,
    };
    let zdt = matches!(
        kind,
        Kind::Zdt1 | Kind::Zdt2 | Kind::Zdt3 | Kind::Zdt4 | Kind::Zdt6
    );
    let (n_var, n_obj) = if zdt {
        if n_obj.is_some_and(|m| m != 2) {
            return None;
        }
        let n = if matches!(kind, Kind::Zdt4 | Kind::Zdt6) {
            10
        } else {
            30
        };
        (n, 2)
    } else {
        let m = n_obj.unwrap_or(3);
        // Bounded: a worker builds the problem a job names before it checks the genes, and
        // a count of 2^32 objectives would allocate its bounds first (found by fuzzing).
        if !(2..=MAX_DTLZ_OBJECTIVES).contains(&m) {
            return None;
        }
        let k = match kind {
            Kind::Dtlz1 => 5,
            Kind::Dtlz7 => 20,
            _ => 10,
        };
        (m + k - 1, m)
    };
    let mut lower_b = vec![0.0; n_var];
    let mut upper_b = vec![1.0; n_var];
    if kind == Kind::Zdt4 {
        for i in 1..n_var {
            lower_b[i] = -5.0;
            upper_b[i] = 5.0;
        }
    }
    let bounds = Bounds::new(lower_b, upper_b).expect("problem bounds are valid");
    Some(Problem {
        name,
        kind,
        n_obj,
        bounds,
    })
}

impl Problem {
    /// Lowercase name, e.g. `"zdt1"`.
    pub fn name(&self) -> &'static str {
        self.name
    }

    /// Number of genes.
    pub fn n_var(&self) -> usize {
        self.bounds.len()
    }

    /// Number of objectives.
    pub fn n_obj(&self) -> usize {
        self.n_obj
    }

    /// The box bounds.
    pub fn bounds(&self) -> &Bounds {
        &self.bounds
    }

    /// All [`Direction::Minimize`].
    pub fn directions(&self) -> Vec<Direction> {
        vec![Direction::Minimize; self.n_obj]
    }

    /// The reference point used for this crate's figures: 1.1 in every objective, except
    /// DTLZ1 (0.55, its front lies on `sum f = 0.5`) and DTLZ7 (1.1, ..., 1.1, 6.6; the last
    /// objective of its front reaches `2 M`).
    pub fn reference_point(&self) -> Vec<f64> {
        match self.kind {
            Kind::Dtlz1 => vec![0.55; self.n_obj],
            Kind::Dtlz7 => {
                let mut r = vec![1.1; self.n_obj];
                r[self.n_obj - 1] = (22 * self.n_obj) as f64 / 10.0;
                r
            }
            _ => vec![1.1; self.n_obj],
        }
    }

    /// Hypervolume of the true Pareto front against [`Problem::reference_point`], where it
    /// has a closed form (ZDT1, ZDT2, ZDT4, ZDT6, DTLZ1-DTLZ4).
    pub fn true_front_hypervolume(&self) -> Option<f64> {
        let m = self.n_obj as i32;
        match self.kind {
            // 1.1^2 minus the area under f2 = 1 - sqrt(f1) (1/3) or 1 - f1^2 (2/3).
            Kind::Zdt1 | Kind::Zdt4 => Some(1.21 - 1.0 / 3.0),
            Kind::Zdt2 => Some(1.21 - 2.0 / 3.0),
            Kind::Zdt6 => {
                // Front f2 = 1 - f1^2 for f1 in [a, 1], a = min f1 = 1 - exp(-4 x) sin^6(6 pi x).
                let a = 0.280_775_319_1;
                let under = (1.0 - 1.0 / 3.0) - (a - a * a * a / 3.0);
                Some(1.1 * (1.1 - a) - under)
            }
            Kind::Dtlz1 => {
                // Box 0.55^M minus the simplex sum f <= 0.5: 0.5^M / M!.
                let fact: f64 = (1..=self.n_obj).map(|i| i as f64).product();
                Some(0.55f64.powi(m) - 0.5f64.powi(m) / fact)
            }
            Kind::Dtlz2 | Kind::Dtlz3 | Kind::Dtlz4 => {
                // Box 1.1^M minus the positive orthant of the unit ball.
                let ball = unit_ball_volume(self.n_obj) / 2f64.powi(m);
                Some(1.1f64.powi(m) - ball)
            }
            _ => None,
        }
    }

    /// The objective vector of `x`.
    ///
    /// # Panics
    /// If `x.len() != self.n_var()`.
    pub fn evaluate(&self, x: &[f64]) -> Vec<f64> {
        let mut f = vec![0.0; self.n_obj];
        self.evaluate_into(x, &mut f);
        f
    }

    /// [`Problem::evaluate`] into `f` (`f.len() == n_obj`).
    ///
    /// # Panics
    /// If a length is wrong.
    pub fn evaluate_into(&self, x: &[f64], f: &mut [f64]) {
        let n = self.n_var();
        assert_eq!(x.len(), n, "wrong number of genes");
        assert_eq!(f.len(), self.n_obj, "wrong number of objectives");
        let m = self.n_obj;
        match self.kind {
            Kind::Zdt1 | Kind::Zdt2 | Kind::Zdt3 => {
                let f1 = x[0];
                let g = 1.0 + 9.0 * x[1..].iter().sum::<f64>() / (n - 1) as f64;
                let r = f1 / g;
                let h = match self.kind {
                    Kind::Zdt1 => 1.0 - r.sqrt(),
                    Kind::Zdt2 => 1.0 - r * r,
                    _ => 1.0 - r.sqrt() - r * (10.0 * PI * f1).sin(),
                };
                f[0] = f1;
                f[1] = g * h;
            }
            Kind::Zdt4 => {
                let f1 = x[0];
                let mut g = 1.0 + 10.0 * (n - 1) as f64;
                for &xi in &x[1..] {
                    g += xi * xi - 10.0 * (4.0 * PI * xi).cos();
                }
                f[0] = f1;
                f[1] = g * (1.0 - (f1 / g).sqrt());
            }
            Kind::Zdt6 => {
                let f1 = 1.0 - (-4.0 * x[0]).exp() * (6.0 * PI * x[0]).sin().powi(6);
                let g = 1.0 + 9.0 * (x[1..].iter().sum::<f64>() / (n - 1) as f64).powf(0.25);
                f[0] = f1;
                f[1] = g * (1.0 - (f1 / g) * (f1 / g));
            }
            Kind::Dtlz1 => {
                let (xs, xm) = x.split_at(m - 1);
                let g = g1(xm);
                for (i, fi) in f.iter_mut().enumerate() {
                    let mut v = 0.5 * (1.0 + g);
                    v *= xs[..m - 1 - i].iter().product::<f64>();
                    if i > 0 {
                        v *= 1.0 - xs[m - 1 - i];
                    }
                    *fi = v;
                }
            }
            Kind::Dtlz2 | Kind::Dtlz3 | Kind::Dtlz4 => {
                let (xs, xm) = x.split_at(m - 1);
                let g = if self.kind == Kind::Dtlz3 {
                    g1(xm)
                } else {
                    g2(xm)
                };
                let alpha = if self.kind == Kind::Dtlz4 { 100.0 } else { 1.0 };
                let theta: Vec<f64> = xs.iter().map(|&v| v.powf(alpha)).collect();
                sphere(&theta, g, f);
            }
            Kind::Dtlz5 | Kind::Dtlz6 => {
                let (xs, xm) = x.split_at(m - 1);
                let g = if self.kind == Kind::Dtlz5 {
                    g2(xm)
                } else {
                    xm.iter().map(|&v| v.powf(0.1)).sum()
                };
                let theta: Vec<f64> = xs
                    .iter()
                    .enumerate()
                    .map(|(i, &v)| {
                        if i == 0 {
                            v
                        } else {
                            1.0 / (2.0 * (1.0 + g)) * (1.0 + 2.0 * g * v)
                        }
                    })
                    .collect();
                sphere(&theta, g, f);
            }
            Kind::Dtlz7 => {
                let k = n - m + 1;
                let g = 1.0 + 9.0 / k as f64 * x[m - 1..].iter().sum::<f64>();
                let mut h = m as f64;
                for i in 0..m - 1 {
                    f[i] = x[i];
                    h -= x[i] / (1.0 + g) * (1.0 + (3.0 * PI * x[i]).sin());
                }
                f[m - 1] = (1.0 + g) * h;
            }
        }
    }
}

/// DTLZ1/DTLZ3 distance function.
fn g1(xm: &[f64]) -> f64 {
    let s: f64 = xm
        .iter()
        .map(|&v| (v - 0.5) * (v - 0.5) - (20.0 * PI * (v - 0.5)).cos())
        .sum();
    100.0 * (xm.len() as f64 + s)
}

/// DTLZ2 distance function.
fn g2(xm: &[f64]) -> f64 {
    xm.iter().map(|&v| (v - 0.5) * (v - 0.5)).sum()
}

/// DTLZ2-style spherical mapping of angles `theta` (in units of pi/2).
fn sphere(theta: &[f64], g: f64, f: &mut [f64]) {
    let m = f.len();
    for (i, fi) in f.iter_mut().enumerate() {
        let mut v = 1.0 + g;
        for &t in &theta[..m - 1 - i] {
            v *= (t * PI / 2.0).cos();
        }
        if i > 0 {
            v *= (theta[m - 1 - i] * PI / 2.0).sin();
        }
        *fi = v;
    }
}

/// Volume of the unit ball in `d` dimensions.
fn unit_ball_volume(d: usize) -> f64 {
    // V_d = V_{d-2} * 2 pi / d, V_0 = 1, V_1 = 2.
    let mut v = [1.0, 2.0];
    for k in 2..=d {
        v[k % 2] *= 2.0 * PI / k as f64;
    }
    v[d % 2]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_sizes() {
        let sizes = [30, 30, 30, 10, 10, 7, 12, 12, 12, 12, 12, 22];
        for (name, &n) in PROBLEM_NAMES.iter().zip(&sizes) {
            let p = problem(name, None).unwrap();
            assert_eq!(p.n_var(), n, "{name}");
            assert_eq!(p.evaluate(&vec![0.5; n]).len(), p.n_obj());
        }
        assert!(problem("ZDT1", None).is_some());
        assert!(problem("zdt1", Some(3)).is_none());
        assert!(problem("nope", None).is_none());
        assert_eq!(problem("dtlz2", Some(5)).unwrap().n_var(), 14);
        // A forged objective count is refused before anything is allocated for it.
        assert!(problem("dtlz2", Some(MAX_DTLZ_OBJECTIVES)).is_some());
        assert!(problem("dtlz2", Some(MAX_DTLZ_OBJECTIVES + 1)).is_none());
        assert!(problem("dtlz7", Some(u32::MAX as usize)).is_none());
    }

    #[test]
    fn optimal_points_lie_on_the_front() {
        // ZDT1 with g = 1 (distance genes 0): f2 = 1 - sqrt(f1).
        let p = problem("zdt1", None).unwrap();
        let mut x = vec![0.0; 30];
        x[0] = 0.25;
        assert_eq!(p.evaluate(&x), vec![0.25, 0.5]);
        // DTLZ2 with distance genes 0.5: on the unit sphere.
        let p = problem("dtlz2", None).unwrap();
        let mut x = vec![0.5; 12];
        x[0] = 0.3;
        x[1] = 0.8;
        let f = p.evaluate(&x);
        assert!((f.iter().map(|v| v * v).sum::<f64>() - 1.0).abs() < 1e-12);
        // DTLZ1: sum f = 0.5.
        let p = problem("dtlz1", None).unwrap();
        let mut x = vec![0.5; 7];
        x[0] = 0.2;
        x[1] = 0.9;
        let f = p.evaluate(&x);
        assert!((f.iter().sum::<f64>() - 0.5).abs() < 1e-12);
    }

    #[test]
    fn closed_form_hypervolumes() {
        let hv = |n: &str| problem(n, None).unwrap().true_front_hypervolume().unwrap();
        assert!((hv("zdt1") - 0.876_666).abs() < 1e-5);
        assert!((hv("dtlz2") - 0.807_401).abs() < 1e-5);
        assert!((unit_ball_volume(3) - 4.0 / 3.0 * PI).abs() < 1e-12);
    }
}
