//! End-to-end tests of the coordinator/worker system (being written).
