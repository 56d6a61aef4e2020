//! What the robot reports each control step, and the bottom face derived from touch history.

use crate::topology::{BAR_COUNT, Face, MEASUREMENT_DIM, NODE_COUNT};
use serde::{Deserialize, Serialize};

/// The 48-dimensional reservoir measurement r(t): the 24 cable lengths (m) in cable order,
/// then their 24 rates of change (m/s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ReservoirMeasurement(#[serde(with = "measurement_serde")] pub [f64; MEASUREMENT_DIM]);

impl Default for ReservoirMeasurement {
    fn default() -> Self {
        ReservoirMeasurement([0.0; MEASUREMENT_DIM])
    }
}

impl ReservoirMeasurement {
    /// The values as a slice.
    pub fn as_slice(&self) -> &[f64] {
        &self.0
    }

    /// Whether every value is finite.
    pub fn is_finite(&self) -> bool {
        self.0.iter().all(|v| v.is_finite())
    }
}

mod measurement_serde {
    use super::MEASUREMENT_DIM;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(v: &[f64; MEASUREMENT_DIM], s: S) -> Result<S::Ok, S::Error> {
        v.as_slice().serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(
        d: D,
    ) -> Result<[f64; MEASUREMENT_DIM], D::Error> {
        let v = Vec::<f64>::deserialize(d)?;
        v.try_into().map_err(|v: Vec<f64>| {
            serde::de::Error::custom(format!(
                "expected {MEASUREMENT_DIM} values, got {}",
                v.len()
            ))
        })
    }
}

/// Everything sensed at one control step, measured at the state s(t) before u(t) acts.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Observation {
    /// r(t).
    pub measurement: ReservoirMeasurement,
    /// Per node: touches the floor.
    pub touch: [bool; NODE_COUNT],
    /// Centre of mass, m.
    pub com: [f64; 3],
    /// Node positions, m.
    pub nodes: [[f64; 3]; NODE_COUNT],
    /// Angular velocity of each bar about its own axis, rad/s (a fidelity diagnostic: nothing
    /// but contact friction restrains it).
    pub axial_spin: [f64; BAR_COUNT],
}

/// What a body senses at one control step, measured at the state before the step's command
/// acts: the six-bar's and any structure's sensors in one shape, sized by the body.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BodyObservation {
    /// r(t): every cable's length, m, in cable order, then every cable's rate, m/s.
    pub measurement: Vec<f64>,
    /// Per node: touches the floor.
    pub touch: Vec<bool>,
    /// Centre of mass, m.
    pub com: [f64; 3],
    /// Node positions, m.
    pub nodes: Vec<[f64; 3]>,
    /// Each bar's angular velocity about its own axis, rad/s (a fidelity diagnostic: nothing
    /// but contact friction restrains it).
    pub axial_spin: Vec<f64>,
}

impl BodyObservation {
    /// Zeros for a body of `dim` channels, `nodes` nodes and `bars` bars.
    pub fn sized(dim: usize, nodes: usize, bars: usize) -> BodyObservation {
        BodyObservation {
            measurement: vec![0.0; dim],
            touch: vec![false; nodes],
            com: [0.0; 3],
            nodes: vec![[0.0; 3]; nodes],
            axial_spin: vec![0.0; bars],
        }
    }

    /// The six-bar's fixed-size observation in this shape.
    pub fn of_six_bar(o: &Observation) -> BodyObservation {
        BodyObservation {
            measurement: o.measurement.0.to_vec(),
            touch: o.touch.to_vec(),
            com: o.com,
            nodes: o.nodes.to_vec(),
            axial_spin: o.axial_spin.to_vec(),
        }
    }

    /// Overwrites this (sized for the six-bar) with the six-bar's observation.
    pub(crate) fn copy_six_bar(&mut self, o: &Observation) {
        self.measurement.copy_from_slice(&o.measurement.0);
        self.touch.copy_from_slice(&o.touch);
        self.com = o.com;
        self.nodes.copy_from_slice(&o.nodes);
        self.axial_spin.copy_from_slice(&o.axial_spin);
    }

    /// Reservoir channels.
    pub fn dim(&self) -> usize {
        self.measurement.len()
    }
}

/// Counts touches per node over a window of control steps and names the bottom face.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TouchCounter {
    counts: [u32; NODE_COUNT],
    samples: u32,
}

impl TouchCounter {
    /// Adds one control step's touch flags.
    pub fn add(&mut self, touch: &[bool; NODE_COUNT]) {
        for (c, &t) in self.counts.iter_mut().zip(touch) {
            *c += u32::from(t);
        }
        self.samples += 1;
    }

    /// Fraction of samples in which each node touched.
    pub fn rates(&self) -> [f64; NODE_COUNT] {
        let n = f64::from(self.samples.max(1));
        self.counts.map(|c| f64::from(c) / n)
    }

    /// The three most frequently touching nodes, sorted (ties go to the lower node index).
    pub fn top_three(&self) -> [usize; 3] {
        top_three(&self.counts)
    }

    /// The bottom face: the face whose corners are the three most frequently touching nodes,
    /// or `None` if those three do not form a face (or nothing touched).
    pub fn bottom_face(&self) -> Option<Face> {
        most_touching(&self.counts).and_then(Face::from_nodes)
    }

    /// Number of samples added.
    pub fn samples(&self) -> u32 {
        self.samples
    }
}

/// The three nodes with the highest counts, sorted (ties go to the lower node index);
/// `counts` has at least three.
fn top_three(counts: &[u32]) -> [usize; 3] {
    let mut top = [usize::MAX; 3];
    for rank in 0..3 {
        let mut best = None;
        for (node, &count) in counts.iter().enumerate() {
            if top[..rank].contains(&node) {
                continue;
            }
            if best.is_none_or(|b: usize| count > counts[b]) {
                best = Some(node);
            }
        }
        top[rank] = best.expect("at least three nodes");
    }
    top.sort_unstable();
    top
}

/// The three most frequently touching nodes, sorted, if all three touched at all: the corners
/// of the bottom face when they are a face (Appendix D's rule, for any node count).
pub fn most_touching(counts: &[u32]) -> Option<[usize; 3]> {
    if counts.len() < 3 {
        return None;
    }
    let top = top_three(counts);
    (top.iter().all(|&n| counts[n] > 0)).then_some(top)
}

/// Touch counts per node over the last `window` steps of a touch record (one flag per node,
/// `nodes` per step, one step after the other).
pub(crate) fn touch_counts(touch: &[bool], nodes: usize, window: usize) -> Vec<u32> {
    let steps = touch.len() / nodes;
    let mut counts = vec![0u32; nodes];
    for step in touch[(steps - window.min(steps)) * nodes..].chunks(nodes) {
        for (c, &on) in counts.iter_mut().zip(step) {
            *c += u32::from(on);
        }
    }
    counts
}

/// The bottom face over the last `window` entries of a touch history.
pub fn bottom_face(touch: &[[bool; NODE_COUNT]], window: usize) -> Option<Face> {
    let mut counter = TouchCounter::default();
    for t in &touch[touch.len().saturating_sub(window)..] {
        counter.add(t);
    }
    counter.bottom_face()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bottom_face_is_the_three_most_touching_nodes() {
        let mut c = TouchCounter::default();
        let mut t = [false; NODE_COUNT];
        t[6] = true;
        t[9] = true;
        t[11] = true;
        c.add(&t);
        t[0] = true;
        c.add(&t);
        assert_eq!(c.bottom_face().map(Face::label), Some(19));
        assert_eq!(c.rates()[0], 0.5);
    }

    #[test]
    fn no_face_when_top_three_are_not_a_face_or_nothing_touches() {
        let c = TouchCounter::default();
        assert_eq!(c.bottom_face(), None);
        let mut c = TouchCounter::default();
        let mut t = [false; NODE_COUNT];
        t[0] = true;
        t[1] = true;
        t[2] = true;
        c.add(&t);
        assert_eq!(c.bottom_face(), None);
    }
}
