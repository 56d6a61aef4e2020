//! The mfprc cluster's wire: the gRPC code generated from `proto/mfprc/v1` (package
//! `mfprc.v1`), every conversion between the generated types and the run model of
//! `mfprc-runs` (jobs, results, run summaries and events), and the client side of a
//! connection (token, TLS). No other crate builds a generated message from a domain type:
//! the coordinator and the worker convert through this crate only.

pub mod client;
pub mod convert;

/// Generated messages, clients and servers of `mfprc.v1`.
#[allow(missing_docs, missing_debug_implementations, clippy::all)]
pub mod pb {
    tonic::include_proto!("mfprc.v1");
}

/// The encoded file descriptor set of `mfprc.v1`, for server reflection.
pub const FILE_DESCRIPTOR_SET: &[u8] =
    include_bytes!(concat!(env!("OUT_DIR"), "/mfprc_v1_descriptor.bin"));

pub use client::{ClientAuth, ClientTls, ConnectError, CoordinatorClient, WorkerHubClient};
pub use convert::ConvertError;
