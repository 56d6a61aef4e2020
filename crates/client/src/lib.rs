//! A program's side of the cluster: how the `mfprc` client commands and the Python package
//! reach a coordinator ([`connect`]: address, token, TLS; [`submit`]: submits retried under
//! their idempotency key, health, what a watched run's end means), a run's events as a
//! stream that reconnects ([`watch_events`]), a candidate of an evolution by its name
//! ([`candidate`]), an embedded cluster for commands that run without daemons
//! ([`embedded`]) and the exit codes every front end uses ([`exit`]). Printing and files
//! are the callers'.

pub mod candidate;
pub mod connect;
pub mod embedded;
pub mod exit;
pub mod submit;
pub mod watch_events;
