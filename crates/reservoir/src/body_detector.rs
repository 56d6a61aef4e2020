//! Early attractor identification (`crate::early_stop`) on any body, its detector sized at
//! compile time for speed: one of 12 nodes for a body of at most 12 (the six-bar's detector,
//! exactly as before bodies were generic), else one of up to [`MAX_NODES`] (the body's nodes
//! first, the rest zero, which add nothing to any mismatch). The choice is by node count
//! only, never by which robot it is.

use crate::early_stop::{Detector, EarlyStop, EarlyStopRecord, Identified, MAX_NODES};
use mfprc_tensegrity::{BodyObservation, NODE_COUNT};

/// A detector sized for the body it watches.
#[derive(Debug)]
pub enum BodyDetector {
    Narrow(Box<Detector>),
    Wide(Box<Detector<MAX_NODES>>),
}

/// What a [`BodyDetector`] identified.
#[derive(Debug)]
pub enum BodyIdentified {
    Narrow(Identified),
    Wide(Identified<MAX_NODES>),
}

/// One continued step: output, centre of mass, touch flags (the body's nodes first).
#[derive(Debug)]
pub struct ContinuedStep {
    pub y: [f64; 2],
    pub com: [f64; 3],
    pub touch: [bool; MAX_NODES],
}

impl BodyDetector {
    /// A detector for the body `observation` comes from.
    pub fn new(params: EarlyStop, observation: &BodyObservation) -> BodyDetector {
        if observation.nodes.len() <= NODE_COUNT {
            BodyDetector::Narrow(Box::new(Detector::new(params)))
        } else {
            BodyDetector::Wide(Box::new(Detector::new(params)))
        }
    }

    /// Records the next closed-loop step.
    pub fn record(&mut self, o: &BodyObservation, y: [f64; 2]) {
        match self {
            BodyDetector::Narrow(d) => d.record_nodes(&o.nodes, o.com, &o.touch, y),
            BodyDetector::Wide(d) => d.record_nodes(&o.nodes, o.com, &o.touch, y),
        }
    }

    /// `Detector::due`.
    pub fn due(&self, done: usize, total: usize, windows: usize) -> bool {
        match self {
            BodyDetector::Narrow(d) => d.due(done, total, windows),
            BodyDetector::Wide(d) => d.due(done, total, windows),
        }
    }

    /// `Detector::replay_last`.
    pub fn replay_last(&self, len: usize, f: impl FnMut([f64; 3], &[bool])) -> bool {
        match self {
            BodyDetector::Narrow(d) => d.replay_last(len, f),
            BodyDetector::Wide(d) => d.replay_last(len, f),
        }
    }

    /// `Detector::identify`.
    pub fn identify(&self) -> Option<BodyIdentified> {
        match self {
            BodyDetector::Narrow(d) => d.identify().map(BodyIdentified::Narrow),
            BodyDetector::Wide(d) => d.identify().map(BodyIdentified::Wide),
        }
    }
}

impl BodyIdentified {
    /// The record a result carries.
    pub fn record(&self) -> EarlyStopRecord {
        match self {
            BodyIdentified::Narrow(i) => i.record,
            BodyIdentified::Wide(i) => i.record,
        }
    }

    /// The loop at closed-loop step `s`.
    pub fn at(&self, s: usize) -> ContinuedStep {
        match self {
            BodyIdentified::Narrow(i) => {
                let c = i.at(s);
                let mut touch = [false; MAX_NODES];
                touch[..c.touch.len()].copy_from_slice(&c.touch);
                ContinuedStep {
                    y: c.y,
                    com: c.com,
                    touch,
                }
            }
            BodyIdentified::Wide(i) => {
                let c = i.at(s);
                ContinuedStep {
                    y: c.y,
                    com: c.com,
                    touch: c.touch,
                }
            }
        }
    }
}
