//! What a closed loop shows as it runs, step by step ([`ClosedLoopObserver`]: a replay
//! records it); observing never changes the loop.

use mfprc_tensegrity::BodyObservation;

/// What a closed loop shows as it runs, step by step (a replay); every method defaults to
/// doing nothing, and `()` is the observer that watches nothing. Observing never changes
/// the loop.
pub trait ClosedLoopObserver {
    /// Drive step `step` of a `drive` initial condition: the robot before it, the command.
    fn drive_step(&mut self, _step: usize, _observation: &BodyObservation, _u: [f64; 2]) {}
    /// The closed loop (re)starts: `rerun` for the clipped rerun after a divergence.
    fn closed_loop_start(&mut self, _rerun: bool) {}
    /// Closed-loop step `step`: the robot before it, the readout output, the command.
    fn closed_loop_step(
        &mut self,
        _step: usize,
        _observation: &BodyObservation,
        _y: [f64; 2],
        _u: [f64; 2],
    ) {
    }
}

impl ClosedLoopObserver for () {}
