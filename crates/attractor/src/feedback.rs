//! The closed loop's rule from one reservoir sample to the next motor command, shared by the
//! closed loop itself (`crate::closed_loop`) and a Lyapunov measurement's copies
//! (`crate::lyapunov`).

use mfprc_reservoir::clipped_command;
use mfprc_reservoir::plan::offset_command;

use crate::subject::Subject;

/// One step's readout output and the command it makes.
pub(crate) struct Feedback {
    /// `W r`.
    pub y: [f64; 2],
    /// `y` clipped.
    pub clipped: [f64; 2],
    /// The motor command: `clipped` plus a plan's label offset.
    pub u: [f64; 2],
}

/// The closed loop's command from the last reservoir sample: `y = W r`, refused beyond the
/// subject's `max_output`, then clipped and offset.
#[inline]
pub(crate) fn feedback(
    subject: &Subject,
    previous: &[f64],
    clip: Option<[f64; 2]>,
    offset: Option<[f64; 2]>,
) -> Result<Feedback, String> {
    let y = subject.readout.apply(previous);
    let bound = subject.config.max_output;
    if !(y[0].is_finite() && y[1].is_finite()) || y[0].abs() > bound || y[1].abs() > bound {
        return Err(format!(
            "readout output ({}, {}) beyond {bound}",
            y[0], y[1]
        ));
    }
    let clipped = clipped_command(y, clip);
    Ok(Feedback {
        y,
        clipped,
        u: offset_command(clipped, offset),
    })
}
