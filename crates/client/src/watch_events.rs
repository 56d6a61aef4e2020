//! A run's events as a stream that survives the coordinator going away: [`RunEvents`]
//! reconnects with backoff for up to a window since it was last connected, and says when it
//! lost and regained the coordinator. `mfprc watch` draws it (`watch.rs`); the Python
//! client's `Client.watch` yields it.

use std::time::{Duration, Instant};

use mfprc_proto::{CoordinatorClient, pb};
use mfprc_runs::RunSummary;

use crate::exit::{EXIT_DISCONNECTED, exit, status_error};
use mfprc_reports::report::human_seconds;

/// What a watch sees next.
#[derive(Debug)]
pub enum WatchItem {
    /// An event of the run (a snapshot, progress, a completed generation, the end).
    Event(pb::run_event::Event),
    /// The stream was cut off (why); the watch reconnects for up to its window.
    Lost {
        why: String,
        reconnect_for: Duration,
    },
    /// The watch is connected again after `after`; a snapshot follows.
    Reconnected { after: Duration },
}

/// Whether a failed watch call may succeed when tried again (the network or the coordinator
/// went away), rather than being an answer (no such run, not allowed).
fn retryable(s: &tonic::Status) -> bool {
    use tonic::Code;
    !matches!(
        s.code(),
        Code::NotFound
            | Code::Unauthenticated
            | Code::PermissionDenied
            | Code::InvalidArgument
            | Code::FailedPrecondition
            | Code::Unimplemented
    )
}

/// A run's events, reconnecting (module docs). [`RunEvents::next`] answers `None` once the
/// run's end has been yielded.
pub struct RunEvents {
    client: CoordinatorClient,
    run_id: u64,
    reconnect_for: Duration,
    stream: Option<tonic::Streaming<pb::RunEvent>>,
    /// Since when and why the stream is lost (None while connected).
    lost: Option<(Instant, String)>,
    /// The last snapshot, to end with when the stream closes after a terminal one.
    last_snapshot: Option<pb::Run>,
    ended: bool,
}

impl std::fmt::Debug for RunEvents {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunEvents")
            .field("run_id", &self.run_id)
            .field("lost", &self.lost)
            .field("ended", &self.ended)
            .finish()
    }
}

impl RunEvents {
    /// Starts watching `run_id`: an error at once if the coordinator answers for good (no
    /// such run, not allowed); a coordinator that cannot be reached is a `Lost` first.
    pub fn new(client: CoordinatorClient, run_id: u64, reconnect_for: Duration) -> Self {
        RunEvents {
            client,
            run_id,
            reconnect_for,
            stream: None,
            lost: None,
            last_snapshot: None,
            ended: false,
        }
    }

    /// The next item, or `None` after the run's end. An error when the coordinator refuses
    /// the watch, or could not be reached again within the window (exit status 5).
    pub async fn next(&mut self) -> anyhow::Result<Option<WatchItem>> {
        loop {
            if self.ended {
                return Ok(None);
            }
            if self.lost.is_some() {
                return self.reconnect().await.map(Some);
            }
            let stream = match &mut self.stream {
                Some(stream) => stream,
                None => match self
                    .client
                    .watch_run(pb::WatchRunRequest {
                        run_id: self.run_id,
                    })
                    .await
                {
                    Ok(s) => self.stream.insert(s.into_inner()),
                    Err(s) if retryable(&s) => return Ok(Some(self.lose(s.message()))),
                    Err(s) => return Err(status_error(s)),
                },
            };
            match stream.message().await {
                Ok(Some(pb::RunEvent {
                    event: Some(event), ..
                })) => {
                    match &event {
                        pb::run_event::Event::Snapshot(run) => {
                            self.last_snapshot = Some(run.clone());
                        }
                        pb::run_event::Event::Ended(_) => self.ended = true,
                        _ => {}
                    }
                    return Ok(Some(WatchItem::Event(event)));
                }
                Ok(Some(pb::RunEvent { event: None, .. })) => {}
                // Cut off, or ended before the run did: reconnect, unless the answer is final.
                Ok(None) => {
                    if let Some(run) = self.last_snapshot.take() {
                        if RunSummary::try_from(&run)?.state.is_terminal() {
                            self.ended = true;
                            return Ok(Some(WatchItem::Event(pb::run_event::Event::Ended(run))));
                        }
                        self.last_snapshot = Some(run);
                    }
                    return Ok(Some(self.lose("the stream ended")));
                }
                Err(s) if retryable(&s) => return Ok(Some(self.lose(s.message()))),
                Err(s) => {
                    return Err(exit(
                        EXIT_DISCONNECTED,
                        format!(
                            "the watch of run {} was cut off: {}",
                            self.run_id,
                            status_error(s)
                        ),
                    ));
                }
            }
        }
    }

    fn lose(&mut self, why: &str) -> WatchItem {
        self.stream = None;
        self.lost = Some((Instant::now(), why.to_string()));
        WatchItem::Lost {
            why: why.to_string(),
            reconnect_for: self.reconnect_for,
        }
    }

    /// Watches the run again, retrying with backoff until the window has passed since the
    /// watch was last connected.
    async fn reconnect(&mut self) -> anyhow::Result<WatchItem> {
        let mut backoff = Duration::from_millis(100);
        let (since, first) = self.lost.clone().expect("called while lost");
        loop {
            if since.elapsed() > self.reconnect_for {
                return Err(exit(
                    EXIT_DISCONNECTED,
                    format!(
                        "the watch of run {} was cut off ({first}) and could not reconnect within {}",
                        self.run_id,
                        human_seconds(self.reconnect_for.as_secs_f64())
                    ),
                ));
            }
            tokio::time::sleep(backoff).await;
            backoff = (backoff * 2).min(Duration::from_secs(5));
            match self
                .client
                .watch_run(pb::WatchRunRequest {
                    run_id: self.run_id,
                })
                .await
            {
                Ok(s) => {
                    self.stream = Some(s.into_inner());
                    self.lost = None;
                    return Ok(WatchItem::Reconnected {
                        after: since.elapsed(),
                    });
                }
                Err(s) if retryable(&s) => {}
                Err(s) => return Err(status_error(s)),
            }
        }
    }
}
