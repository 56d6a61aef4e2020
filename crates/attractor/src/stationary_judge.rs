//! The statistical rule of early identification (`crate::stationary`) applied to a running
//! closed loop: the statistics of its final windows at each check, from its output ring and the
//! detector's recorded history, and the rule's verdict over the last checks.

use mfprc_reservoir::{ClassifierConfig, MetricScratch, Target, classify_among};
use mfprc_tensegrity::FaceTally;

use crate::body_detector::BodyDetector;
use crate::closed_loop_spec::ClosedLoopSpec;
use crate::final_window::FinalWindow;
use crate::stationary::{Stationary, WindowStatistics};
use crate::subject::Subject;

/// One check of a running loop.
pub(crate) struct Judged {
    /// `Some(worst)` when the last checks are stationary (`Stationary::holds`).
    pub(crate) stationary: Option<f64>,
    /// The final window ending at the check (a stop's result is made from it).
    pub(crate) window: FinalWindow,
}

/// The statistical rule applied to a running loop: its checks so far and what they need.
pub(crate) struct StationaryJudge {
    rule: Stationary,
    check_every: usize,
    /// The output ring's full length (the classifier's longest window).
    keep: usize,
    final_window: usize,
    control_period: f64,
    targets: Vec<Target>,
    classifier: ClassifierConfig,
    /// The last [`Stationary::checks`] statistics, oldest first.
    pub(crate) recent: Vec<WindowStatistics>,
}

impl StationaryJudge {
    /// The judge of a loop of `subject` under `spec` whose output ring holds `keep` steps;
    /// None when early identification or its statistical rule is off.
    pub(crate) fn new(
        subject: &Subject,
        spec: &ClosedLoopSpec,
        keep: usize,
    ) -> Option<StationaryJudge> {
        let early = spec.early_stop?;
        if !early.stationary.enabled() {
            return None;
        }
        Some(StationaryJudge {
            rule: early.stationary,
            check_every: early.check_every,
            keep,
            final_window: spec.final_window,
            control_period: subject.config.robot.control_period(),
            targets: subject.targets(),
            classifier: spec.classifier(&subject.config.classifier),
            recent: Vec::with_capacity(early.stationary.checks + 1),
        })
    }

    /// Whether a check is due after `done` of `total` steps: on the check grid, with the
    /// output ring and the final window full, and before the end.
    pub(crate) fn due(&self, done: usize, total: usize) -> bool {
        done.is_multiple_of(self.check_every)
            && done >= self.keep.max(self.final_window).max(1)
            && done < total
    }

    /// Computes the statistics at `done` (`ring` the outputs ending there, the loop's first
    /// step at global step `first_step`) and applies the rule; None when they cannot be
    /// computed.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn check(
        &mut self,
        detector: &BodyDetector,
        tally: &FaceTally,
        ring: &[[f64; 2]],
        first_step: u64,
        done: usize,
        metrics: &mut MetricScratch,
    ) -> Option<Judged> {
        let mut window = FinalWindow::new(tally.clone());
        if !detector.replay_last(self.final_window, |com, touch| window.add(com, touch)) {
            return None;
        }
        let (face, speed) = (
            window.bottom_face(),
            window.speed(self.final_window.max(1), self.control_period),
        );
        let ring_start = first_step as i64 + (done - ring.len()) as i64;
        let classification =
            classify_among(ring, ring_start, &self.targets, &self.classifier, metrics).ok()?;
        if self.recent.len() == self.rule.checks {
            self.recent.remove(0);
        }
        self.recent
            .push(WindowStatistics::new(done, &classification, face, speed));
        Some(Judged {
            stationary: self.rule.holds(&self.recent, &self.classifier),
            window,
        })
    }
}
