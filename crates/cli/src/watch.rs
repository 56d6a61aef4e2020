//! Following a run live: a progress bar per generation (or for the whole study), a line per
//! completed generation with best/mean of each objective and the hypervolume.

use std::io::IsTerminal;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};
use mfprc_nsga2::{Direction, GenerationStats};
use mfprc_proto::{CoordinatorClient, pb};
use mfprc_runs::RunSummary;

use mfprc_client::watch_events::{RunEvents, WatchItem};
use mfprc_reports::report::human_seconds;

/// One line per completed generation: best and mean of each objective, front size, HV.
pub fn generation_line(stats: &GenerationStats, names: &[String], dirs: &[Direction]) -> String {
    let mut line = format!("gen {:>4}", stats.generation);
    for (i, o) in stats.objectives.iter().enumerate() {
        let name = names.get(i).map_or("f", String::as_str);
        let best = match dirs.get(i) {
            Some(Direction::Minimize) => o.min,
            _ => o.max,
        };
        line.push_str(&format!("  {name} best {best:.4} mean {:.4}", o.mean));
    }
    line.push_str(&format!("  front {}", stats.front_size));
    if let Some(hv) = stats.hypervolume {
        line.push_str(&format!("  hv {hv:.5}"));
    }
    if stats.failed > 0 {
        line.push_str(&format!("  failed {}", stats.failed));
    }
    line
}

/// How long a watch keeps reconnecting by default when the coordinator is lost.
pub const DEFAULT_RECONNECT: Duration = Duration::from_secs(300);

/// Follows a run until it ends, with a progress bar per generation; returns its end state.
/// A watch cut off (the network, a coordinator restart) reconnects by itself, with backoff,
/// for up to `reconnect_for` since it was last connected, then gives up (exit status 5;
/// `watch_events`).
pub async fn watch(
    client: &mut CoordinatorClient,
    run_id: u64,
    reconnect_for: Duration,
) -> anyhow::Result<RunSummary> {
    let mut events = RunEvents::new(client.clone(), run_id, reconnect_for);
    let tty = std::io::stderr().is_terminal();
    let style = |unit: &str| {
        ProgressStyle::with_template(&format!(
            "{{prefix}} [{{bar:30}}] {{pos}}/{{len}} {unit}  {{elapsed_precise}} (eta {{eta}})"
        ))
        .expect("valid template")
        .progress_chars("=> ")
    };
    let mut study = false;
    let mut jobs = "closed loops";
    let new_bar = |generation: u32, len: u64, study: bool, jobs: &str| {
        let bar = if tty {
            ProgressBar::new(len)
        } else {
            ProgressBar::hidden()
        };
        if study {
            bar.set_style(style(jobs));
            bar.set_prefix("study");
        } else {
            bar.set_style(style("evaluations"));
            bar.set_prefix(format!("gen {generation:>4}"));
        }
        bar
    };
    let mut names = Vec::new();
    let mut dirs = Vec::new();
    let mut bar: Option<ProgressBar> = None;
    let mut shown_generation: Option<u32> = None;
    let mut plain = PlainProgress::default();
    let say = |bar: &Option<ProgressBar>, line: String| match bar {
        Some(b) if tty => b.println(line),
        _ => eprintln!("{line}"),
    };
    loop {
        let event = match events.next().await? {
            Some(WatchItem::Event(event)) => event,
            Some(WatchItem::Lost { why, reconnect_for }) => {
                eprintln!(
                    "lost the coordinator ({why}); reconnecting for up to {}",
                    human_seconds(reconnect_for.as_secs_f64())
                );
                continue;
            }
            Some(WatchItem::Reconnected { after }) => {
                eprintln!(
                    "reconnected after {}; following run {run_id} again",
                    human_seconds(after.as_secs_f64())
                );
                continue;
            }
            None => anyhow::bail!("the watch of run {run_id} ended without the run's end"),
        };
        match event {
            pb::run_event::Event::Snapshot(run) => {
                // A reconnected watch starts again from a snapshot: its bar replaces the old.
                if let Some(b) = bar.take() {
                    b.finish_and_clear();
                }
                let summary = RunSummary::try_from(&run)?;
                names = summary.objective_names.clone();
                dirs = summary.directions();
                study = summary.is_study();
                jobs = summary.job_noun();
                if study {
                    eprintln!(
                        "{}: {}/{} {jobs}",
                        run_label(summary.run_id, &summary.name),
                        summary.evaluations,
                        summary.evaluations_total
                    );
                } else {
                    eprintln!(
                        "{}: generation {}/{}, {}/{} evaluations",
                        run_label(summary.run_id, &summary.name),
                        summary.generation,
                        summary.generations,
                        summary.evaluations,
                        summary.evaluations_total
                    );
                }
                for h in &summary.history {
                    eprintln!("{}", generation_line(h, &names, &dirs));
                }
                if !summary.state.is_terminal() {
                    let b = new_bar(
                        summary.generation,
                        summary.population_size as u64,
                        study,
                        jobs,
                    );
                    let told = summary
                        .evaluations
                        .saturating_sub(summary.population_size as u64 * summary.generation as u64);
                    b.set_position(told);
                    bar = Some(b);
                    shown_generation = Some(summary.generation);
                }
            }
            pb::run_event::Event::Progress(p) => {
                if shown_generation != Some(p.generation) {
                    if let Some(b) = bar.take() {
                        b.finish_and_clear();
                    }
                    bar = Some(new_bar(p.generation, p.total as u64, study, jobs));
                    shown_generation = Some(p.generation);
                }
                if let Some(b) = &bar {
                    b.set_position(p.done as u64);
                }
                if !tty {
                    let what = if study {
                        format!("study: {}/{} {jobs}", p.done, p.total)
                    } else {
                        format!("gen {}: {}/{} evaluations", p.generation, p.done, p.total)
                    };
                    plain.update(Instant::now(), p.done as u64, p.total as u64, &what);
                }
            }
            pb::run_event::Event::GenerationCompleted(stats) => {
                let stats = GenerationStats::from(&stats);
                say(&bar, generation_line(&stats, &names, &dirs));
                if let Some(b) = bar.take() {
                    b.finish_and_clear();
                }
                shown_generation = None;
            }
            pb::run_event::Event::Ended(run) => {
                if let Some(b) = bar.take() {
                    b.finish_and_clear();
                }
                return Ok(RunSummary::try_from(&run)?);
            }
        }
    }
}

/// Progress as plain lines where stderr is no terminal (a log file, journald), which shows no
/// bar: at most one line a minute, and one when a generation or the study completes, with the
/// time left at the rate seen since the clock started (at this watch's first progress, and
/// again at each new generation).
#[derive(Default)]
struct PlainProgress {
    clock: Option<Clock>,
}

/// When the clock started and how much was done then; the last line said and the last count.
struct Clock {
    t0: Instant,
    done0: u64,
    last_line: Instant,
    last_done: u64,
}

impl PlainProgress {
    const EVERY: Duration = Duration::from_secs(60);

    fn update(&mut self, now: Instant, done: u64, total: u64, what: &str) {
        let complete = done >= total;
        let c = match &mut self.clock {
            Some(c) if done >= c.last_done => c,
            // The first progress, or a new generation counting from 0 again.
            slot => slot.insert(Clock {
                t0: now,
                done0: done,
                last_line: now,
                last_done: done,
            }),
        };
        c.last_done = done;
        if !complete && now - c.last_line < Self::EVERY {
            return;
        }
        c.last_line = now;
        let (t0, done0) = (c.t0, c.done0);
        let elapsed = (now - t0).as_secs_f64();
        let rate = done.saturating_sub(done0) as f64 / elapsed.max(1e-9);
        let left = if !complete && rate > 0.0 {
            format!(
                ", about {} left",
                human_seconds((total - done) as f64 / rate)
            )
        } else {
            String::new()
        };
        eprintln!("{what} ({} so far{left})", human_seconds(elapsed));
    }
}

/// `run 3 `name`` for people, or `run 3` when the run has no name.
pub fn run_label(run_id: u64, name: &str) -> String {
    if name.is_empty() {
        format!("run {run_id}")
    } else {
        format!("run {run_id} `{name}`")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plain_progress_says_a_line_a_minute_and_the_end() {
        let mut p = PlainProgress::default();
        let t0 = Instant::now();
        let at = |s| t0 + Duration::from_secs(s);
        let said = |p: &PlainProgress| p.clock.as_ref().map(|c| c.last_line);
        p.update(at(0), 0, 10, "study");
        assert_eq!(said(&p), Some(at(0)));
        p.update(at(30), 3, 10, "study");
        assert_eq!(said(&p), Some(at(0)), "not a minute yet");
        p.update(at(61), 5, 10, "study");
        assert_eq!(said(&p), Some(at(61)));
        p.update(at(70), 10, 10, "study");
        assert_eq!(said(&p), Some(at(70)), "the end is always said");
        // A new generation starts from 0 again and restarts the clock.
        p.update(at(80), 1, 10, "gen 2");
        let c = p.clock.as_ref().unwrap();
        assert_eq!((c.t0, c.done0), (at(80), 1));
    }
}
