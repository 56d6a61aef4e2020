//! The size of the body a spec is checked against ([`BodyBounds`]): its hull faces and nodes.
//! The body itself is `mfprc_tensegrity::Body`, made from the subject's
//! `mfprc_tensegrity::BodyModel` (`Subject::body_model`); nothing here asks which robot it is.

use mfprc_tensegrity::{BodyModel, NODE_COUNT};

/// The six-bar's hull: 20 faces (`mfprc_tensegrity::Face`).
pub const SIX_BAR_FACES: usize = 20;

/// The size of the body a spec is checked against: its hull faces and nodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BodyBounds {
    /// Face labels are `1..=faces`.
    pub faces: usize,
    /// Nodes (touch sensors, push targets) are `0..nodes`.
    pub nodes: usize,
}

impl BodyBounds {
    /// The largest body a robot file may hold (32 bars: 64 nodes; face labels are bytes),
    /// for checks made before the subject's body is known.
    pub const WIDEST: BodyBounds = BodyBounds {
        faces: u8::MAX as usize,
        nodes: 2 * mfprc_tensegrity::structure::MAX_BARS,
    };

    /// The six-bar: 20 faces, 12 nodes.
    pub const SIX_BAR: BodyBounds = BodyBounds {
        faces: SIX_BAR_FACES,
        nodes: NODE_COUNT,
    };

    /// The bounds of `model`'s bodies.
    pub fn of(model: &BodyModel) -> BodyBounds {
        BodyBounds {
            faces: model.face_count(),
            nodes: model.node_count(),
        }
    }
}
