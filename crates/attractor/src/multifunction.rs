//! The region of multifunctionality of a stiffness or region study (the paper's Fig. 8(c) and
//! Fig. 9(c)): the stiffness points where A is reconstructed from s_A^I, B from s_B^I, and both,
//! and how far the points where both hold reach from the trained body.

use mfprc_reservoir::TargetId;

use crate::closed_loop_result::ClosedLoopResult;
use crate::closed_loop_spec::{InitialCondition, Stiffness};

/// Where each trained attractor holds on a stiffness grid, and where both do.
#[derive(Debug, Default, PartialEq)]
pub struct Multifunction {
    /// Stiffness points with a result from both initial conditions.
    pub points: usize,
    /// Points where the loop from s_A^I ends on A.
    pub a: Vec<Stiffness>,
    /// Points where the loop from s_B^I ends on B.
    pub b: Vec<Stiffness>,
    /// Points where both do: the region of multifunctionality.
    pub both: Vec<Stiffness>,
}

impl Multifunction {
    /// From `(initial condition, stiffness, attractor label)` of each closed loop.
    pub fn of<'a>(loops: impl IntoIterator<Item = (TargetId, Stiffness, &'a str)>) -> Self {
        let mut seen: Vec<(Stiffness, [Option<bool>; 2])> = Vec::new();
        for (target, k, label) in loops {
            let i = target.index();
            let holds = label == ["A", "B"][i];
            match seen.iter_mut().find(|(s, _)| *s == k) {
                Some((_, h)) => h[i] = Some(holds),
                None => {
                    let mut h = [None, None];
                    h[i] = Some(holds);
                    seen.push((k, h));
                }
            }
        }
        let mut m = Multifunction::default();
        for (k, h) in seen {
            if h[0] == Some(true) {
                m.a.push(k);
            }
            if h[1] == Some(true) {
                m.b.push(k);
            }
            if let [Some(a), Some(b)] = h {
                m.points += 1;
                if a && b {
                    m.both.push(k);
                }
            }
        }
        m
    }

    /// The closed loops of a stiffness or region study, each with its attractor label
    /// (None when none is such a loop: a loop from a trained state at a stiffness point).
    pub fn of_results<'a>(
        loops: impl IntoIterator<Item = (&'a ClosedLoopResult, &'a str)>,
    ) -> Option<Self> {
        let loops: Vec<(TargetId, Stiffness, &str)> = loops
            .into_iter()
            .filter_map(|(r, label)| {
                let InitialCondition::Trained { target } = r.initial else {
                    return None;
                };
                Some((target, r.stiffness.or(r.retrain)?, label))
            })
            .collect();
        (!loops.is_empty()).then(|| Multifunction::of(loops))
    }

    /// One line for people: how many points hold A, B and both, and the extent of both
    /// around `trained` (the largest difference in either stiffness).
    pub fn line(&self, trained: Stiffness) -> String {
        let counts = format!("A holds at {}, B at {}", self.a.len(), self.b.len());
        if self.both.is_empty() {
            return format!(
                "multifunctional at none of the {} stiffness points ({counts})",
                self.points
            );
        }
        let range = |f: fn(&Stiffness) -> f64| {
            let lo = self.both.iter().map(f).fold(f64::INFINITY, f64::min);
            let hi = self.both.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
            if lo == hi {
                format!("{lo}")
            } else {
                format!("{lo}..{hi}")
            }
        };
        let reach = self
            .both
            .iter()
            .map(|k| {
                (k.passive - trained.passive)
                    .abs()
                    .max((k.actuator - trained.actuator).abs())
            })
            .fold(0.0, f64::max);
        let body = format!(
            "the trained body ({} / {})",
            trained.passive, trained.actuator
        );
        let extent = if reach == 0.0 {
            format!("{body} only")
        } else {
            format!(
                "k_pas {}, k_act {} N/m, up to {reach} N/m from {body}",
                range(|k| k.passive),
                range(|k| k.actuator)
            )
        };
        format!(
            "multifunctional (A from s_A^I and B from s_B^I) at {} of {} stiffness points: \
             {extent}; {counts}",
            self.both.len(),
            self.points
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn k(passive: f64, actuator: f64) -> Stiffness {
        Stiffness { passive, actuator }
    }

    #[test]
    fn both_is_where_each_initial_condition_keeps_its_own_attractor() {
        let m = Multifunction::of([
            (TargetId::A, k(375.0, 375.0), "A"),
            (TargetId::B, k(375.0, 375.0), "B"),
            (TargetId::A, k(370.0, 377.5), "A"),
            (TargetId::B, k(370.0, 377.5), "B"),
            // B from s_A^I is not A holding, nor is a periodic crawl.
            (TargetId::A, k(350.0, 350.0), "B"),
            (TargetId::B, k(350.0, 350.0), "periodic@3"),
            // A point with one loop only counts for that attractor, not as a point.
            (TargetId::B, k(400.0, 400.0), "B"),
        ]);
        assert_eq!(m.points, 3);
        assert_eq!(m.a, vec![k(375.0, 375.0), k(370.0, 377.5)]);
        assert_eq!(m.b, vec![k(375.0, 375.0), k(370.0, 377.5), k(400.0, 400.0)]);
        assert_eq!(m.both, vec![k(375.0, 375.0), k(370.0, 377.5)]);
        assert_eq!(
            m.line(k(375.0, 375.0)),
            "multifunctional (A from s_A^I and B from s_B^I) at 2 of 3 stiffness points: \
             k_pas 370..375, k_act 375..377.5 N/m, up to 5 N/m from the trained body \
             (375 / 375); A holds at 2, B at 3"
        );
        let trained_only = Multifunction::of([
            (TargetId::A, k(375.0, 375.0), "A"),
            (TargetId::B, k(375.0, 375.0), "B"),
        ]);
        assert_eq!(
            trained_only.line(k(375.0, 375.0)),
            "multifunctional (A from s_A^I and B from s_B^I) at 1 of 1 stiffness points: \
             the trained body (375 / 375) only; A holds at 1, B at 1"
        );
        let none = Multifunction::of([
            (TargetId::A, k(350.0, 350.0), "other@3"),
            (TargetId::B, k(350.0, 350.0), "B"),
        ]);
        assert_eq!(
            none.line(k(375.0, 375.0)),
            "multifunctional at none of the 1 stiffness points (A holds at 0, B at 1)"
        );
    }
}
