//! A closed loop's final window (distance, path and bottom face, accumulated step by step
//! whether simulated or continued from an identified attractor) and the result it makes
//! with what the loop says besides.

use crate::closed_loop_result::{ClosedLoopDivergence, ClosedLoopResult, TracePoint};
use crate::closed_loop_spec::ClosedLoopSpec;
use crate::early_stop::EarlyStopRecord;
use crate::subject::Subject;
use mfprc_tensegrity::FaceTally;

/// Distance, path and bottom face over a loop's final window, accumulated step by step
/// (simulated, or continued from an identified attractor).
pub(crate) struct FinalWindow {
    touch: FaceTally,
    first: Option<[f64; 3]>,
    last: [f64; 3],
    path: f64,
}

/// What a loop's result says besides its final window.
pub(crate) struct Summary {
    pub(crate) clip: Option<[f64; 2]>,
    pub(crate) clipped_steps: usize,
    /// Closed-loop steps simulated.
    pub(crate) simulated: usize,
    pub(crate) diverged: Option<ClosedLoopDivergence>,
    pub(crate) trace: Vec<TracePoint>,
    pub(crate) physics_steps: u64,
    pub(crate) early_stop: Option<EarlyStopRecord>,
}

impl FinalWindow {
    /// An empty window counting touch with `touch`.
    pub(crate) fn new(touch: FaceTally) -> FinalWindow {
        FinalWindow {
            touch,
            first: None,
            last: [0.0; 3],
            path: 0.0,
        }
    }

    /// One step of the window: the centre of mass and touch flags before it.
    pub(crate) fn add(&mut self, com: [f64; 3], touch: &[bool]) {
        self.touch.add(touch);
        match self.first {
            None => self.first = Some(com),
            Some(_) => self.path += (com[0] - self.last[0]).hypot(com[1] - self.last[1]),
        }
        self.last = com;
    }

    /// The bottom face so far.
    pub(crate) fn bottom_face(&self) -> Option<u8> {
        self.touch.bottom_face()
    }

    /// The distance on the floor from the window's first centre of mass to its last, m.
    fn distance(&self) -> f64 {
        self.first
            .map_or(0.0, |f| (self.last[0] - f[0]).hypot(self.last[1] - f[1]))
    }

    /// The speed over a window `window_len` control steps long, m/s.
    pub(crate) fn speed(&self, window_len: usize, control_period: f64) -> f64 {
        self.distance() / (window_len as f64 * control_period)
    }

    /// The result of a loop that stands for `steps` closed-loop steps (before its
    /// classification, extrema and tail, which `run` adds from the output ring).
    pub(crate) fn result(
        self,
        subject: &Subject,
        spec: &ClosedLoopSpec,
        steps: usize,
        s: Summary,
    ) -> ClosedLoopResult {
        let window_start = spec.steps.saturating_sub(spec.final_window);
        let window_len = steps.saturating_sub(window_start).max(1);
        self.result_over(subject, spec, steps, window_len, s)
    }

    /// [`FinalWindow::result`] of a window `window_len` steps long.
    pub(crate) fn result_over(
        self,
        subject: &Subject,
        spec: &ClosedLoopSpec,
        steps: usize,
        window_len: usize,
        s: Summary,
    ) -> ClosedLoopResult {
        ClosedLoopResult {
            initial: spec.initial,
            stiffness: spec.stiffness,
            retrain: spec.retrain,
            overrides: spec.overrides,
            steps,
            clipping: spec.clipping,
            clipped: s.clip.is_some(),
            clip_triggered: false,
            clipped_fraction: s.clipped_steps as f64 / s.simulated.max(1) as f64,
            diverged: s.diverged,
            initial_bottom_face: None,
            final_bottom_face: self.touch.bottom_face(),
            distance: self.distance(),
            speed: self.speed(window_len, subject.config.robot.control_period()),
            path_length: self.path,
            classification: None,
            among: None,
            y1_maxima: Vec::new(),
            y1_minima: Vec::new(),
            tail: Vec::new(),
            trace: s.trace,
            physics_steps: s.physics_steps,
            drive_touch: Vec::new(),
            early_stop: s.early_stop,
            parameter: None,
            continued: Vec::new(),
            lyapunov: None,
        }
    }
}
