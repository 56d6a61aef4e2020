//! Early attractor identification (`crate::early_stop`) on either body: the six-bar's
//! detector of its 12 nodes, exactly as before bodies were generic, or a structure's of up to
//! [`MAX_NODES`] (its nodes first, the rest zero).

use crate::body::LiveObservation;
use crate::early_stop::{Detector, EarlyStop, EarlyStopRecord, Identified, MAX_NODES};

/// A detector sized for the body it watches.
pub(crate) enum BodyDetector {
    SixBar(Box<Detector>),
    Structure(Box<Detector<MAX_NODES>>),
}

/// What a [`BodyDetector`] identified.
pub(crate) enum BodyIdentified {
    SixBar(Identified),
    Structure(Identified<MAX_NODES>),
}

/// One continued step: output, centre of mass, touch flags (the body's nodes first).
pub(crate) struct ContinuedStep {
    pub y: [f64; 2],
    pub com: [f64; 3],
    pub touch: [bool; MAX_NODES],
}

impl BodyDetector {
    /// A detector for the body `observation` comes from.
    pub(crate) fn new(params: EarlyStop, observation: &LiveObservation) -> BodyDetector {
        match observation.six_bar() {
            Some(_) => BodyDetector::SixBar(Box::new(Detector::new(params))),
            None => BodyDetector::Structure(Box::new(Detector::new(params))),
        }
    }

    /// Records the next closed-loop step.
    pub(crate) fn record(&mut self, observation: &LiveObservation, y: [f64; 2]) {
        match (self, observation.six_bar()) {
            (BodyDetector::SixBar(d), Some(o)) => d.record(o, y),
            (BodyDetector::Structure(d), _) => {
                let view = observation.view();
                d.record_nodes(view.nodes(), view.com(), view.touch(), y);
            }
            (BodyDetector::SixBar(_), None) => unreachable!("a detector watches its own body"),
        }
    }

    /// `Detector::due`.
    pub(crate) fn due(&self, done: usize, total: usize, windows: usize) -> bool {
        match self {
            BodyDetector::SixBar(d) => d.due(done, total, windows),
            BodyDetector::Structure(d) => d.due(done, total, windows),
        }
    }

    /// `Detector::identify`.
    pub(crate) fn identify(&self) -> Option<BodyIdentified> {
        match self {
            BodyDetector::SixBar(d) => d.identify().map(BodyIdentified::SixBar),
            BodyDetector::Structure(d) => d.identify().map(BodyIdentified::Structure),
        }
    }
}

impl BodyIdentified {
    /// The record a result carries.
    pub(crate) fn record(&self) -> EarlyStopRecord {
        match self {
            BodyIdentified::SixBar(i) => i.record,
            BodyIdentified::Structure(i) => i.record,
        }
    }

    /// The loop at closed-loop step `s`.
    pub(crate) fn at(&self, s: usize) -> ContinuedStep {
        match self {
            BodyIdentified::SixBar(i) => {
                let c = i.at(s);
                let mut touch = [false; MAX_NODES];
                touch[..c.touch.len()].copy_from_slice(&c.touch);
                ContinuedStep {
                    y: c.y,
                    com: c.com,
                    touch,
                }
            }
            BodyIdentified::Structure(i) => {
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
