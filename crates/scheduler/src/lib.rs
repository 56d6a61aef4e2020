//! The coordinator's sans-io core: every run's NSGA-II engine, the work queue, workers,
//! leases and the result cache, as one deterministic state machine.
//!
//! Nothing here does I/O, reads a clock or spawns anything. Each method takes the current
//! time (`now`) where it matters and mutates the state; what must happen outside (rows to
//! persist, events to publish) is queued as [`Action`]s that the shell drains with
//! [`Core::drain_actions`] and must carry out (persisting before it acknowledges the call
//! that caused them). The shell also calls [`Core::tick`] by [`Core::next_deadline`].
//!
//! Scheduling rules:
//! * A generation's candidates become work entries keyed by their cache key (a hash of
//!   the evaluation config and the genes): identical phenotypes under the same config, in
//!   one run or several, are evaluated once. A key already in the result cache (or, after a
//!   restart, a candidate already stored) is answered at once without any dispatch.
//! * Entries are leased oldest first, one lease per entry at a time. A lease has a
//!   deadline; heartbeats extend it. Expired leases, leases of workers that stopped
//!   heartbeating and released leases put their entry back in the queue at its old place.
//! * A result is accepted at most once per lease: reports for unknown, expired or already
//!   reported leases are answered "not accepted" and change nothing. A malformed result
//!   (wrong objective count, a non-finite value) is refused, its lease revoked and its entry
//!   re-queued for another worker; the sender is never given that entry again.
//! * Outcomes are told to the engine as they come; the engine selects in candidate-id
//!   order, so the final population does not depend on arrival order, on which worker
//!   evaluated what, or on restarts.

mod cache;
mod core;
mod interface;
mod plan;

pub use crate::core::Core;
pub use interface::{
    Action, Assignment, CoreConfig, CoreError, CoreStats, LeaseId, ReportAck, StoredRun, WorkerId,
    WorkerView,
};
pub use plan::{decode_engine, encode_engine};
