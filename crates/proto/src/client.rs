//! Client side of the contract: the bearer-token interceptor, the server-side token check,
//! and connecting a channel (plain or TLS) to a coordinator.

use std::path::{Path, PathBuf};
use std::time::Duration;

use thiserror::Error;
use tonic::metadata::MetadataValue;
use tonic::service::interceptor::InterceptedService;
use tonic::transport::{Certificate, Channel, ClientTlsConfig, Endpoint};
use tonic::{Request, Status};

/// The metadata key that carries the shared token (`authorization: Bearer <token>`).
pub const AUTH_METADATA_KEY: &str = "authorization";

/// A channel whose every request carries the token (if any).
pub type AuthChannel = InterceptedService<Channel, ClientAuth>;

/// Client of the client-facing service.
pub type CoordinatorClient = crate::pb::coordinator_client::CoordinatorClient<AuthChannel>;

/// Client of the worker-facing service.
pub type WorkerHubClient = crate::pb::worker_hub_client::WorkerHubClient<AuthChannel>;

/// Adds `authorization: Bearer <token>` to every request when a token is set.
#[derive(Clone)]
pub struct ClientAuth {
    header: Option<MetadataValue<tonic::metadata::Ascii>>,
}

impl std::fmt::Debug for ClientAuth {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ClientAuth")
            .field("token", &self.header.as_ref().map(|_| "<redacted>"))
            .finish()
    }
}

impl ClientAuth {
    /// An interceptor sending `token` (none: requests go out unauthenticated).
    pub fn new(token: Option<&str>) -> Result<ClientAuth, ConnectError> {
        let header = match token {
            None => None,
            Some(t) => Some(
                format!("Bearer {t}")
                    .parse()
                    .map_err(|_| ConnectError::Token)?,
            ),
        };
        Ok(ClientAuth { header })
    }
}

impl tonic::service::Interceptor for ClientAuth {
    fn call(&mut self, mut request: Request<()>) -> Result<Request<()>, Status> {
        if let Some(h) = &self.header {
            request.metadata_mut().insert(AUTH_METADATA_KEY, h.clone());
        }
        Ok(request)
    }
}

/// Whether `request` carries `token` (compared in constant time).
pub fn has_token<T>(request: &Request<T>, token: &str) -> bool {
    let Some(value) = request.metadata().get(AUTH_METADATA_KEY) else {
        return false;
    };
    let Ok(value) = value.to_str() else {
        return false;
    };
    let Some(given) = value.strip_prefix("Bearer ") else {
        return false;
    };
    token_matches(given, token)
}

/// Whether `given` is `token`, in time that does not depend on where they differ.
pub fn token_matches(given: &str, token: &str) -> bool {
    let (a, b) = (given.as_bytes(), token.as_bytes());
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

/// TLS settings of a client: the CA that signed the coordinator's certificate, when the
/// address is not the certificate's name the name to check, and for a coordinator that
/// requires client certificates (mutual TLS) this client's certificate and key.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ClientTls {
    pub ca_cert: PathBuf,
    pub domain: Option<String>,
    /// PEM certificate chain presented to the coordinator.
    pub cert: Option<PathBuf>,
    /// PEM private key of `cert`.
    pub key: Option<PathBuf>,
}

/// Why a channel could not be set up.
#[derive(Debug, Error)]
pub enum ConnectError {
    #[error("invalid coordinator address {address:?}: {reason}")]
    Address { address: String, reason: String },
    #[error("cannot read {path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("tls configuration: {0}")]
    Tls(String),
    #[error("cannot connect to {address}: {reason}")]
    Connect { address: String, reason: String },
    #[error("the token is not a valid header value")]
    Token,
}

/// Reads a file for a TLS setting.
pub fn read_pem(path: &Path) -> Result<Vec<u8>, ConnectError> {
    std::fs::read(path).map_err(|source| ConnectError::Read {
        path: path.to_path_buf(),
        source,
    })
}

/// The endpoint for `address` (`http://host:port`, `https://...`, or `host:port`, which
/// means `http://` without TLS and `https://` with it).
pub fn endpoint(address: &str, tls: Option<&ClientTls>) -> Result<Endpoint, ConnectError> {
    let url = if address.contains("://") {
        address.to_string()
    } else if tls.is_some() {
        format!("https://{address}")
    } else {
        format!("http://{address}")
    };
    let bad = |reason: String| ConnectError::Address {
        address: address.to_string(),
        reason,
    };
    let mut ep = Endpoint::from_shared(url)
        .map_err(|e| bad(e.to_string()))?
        .tcp_nodelay(true)
        .connect_timeout(Duration::from_secs(5))
        .http2_keep_alive_interval(Duration::from_secs(20))
        .keep_alive_while_idle(true);
    if let Some(tls) = tls {
        let mut config =
            ClientTlsConfig::new().ca_certificate(Certificate::from_pem(read_pem(&tls.ca_cert)?));
        if let Some(d) = &tls.domain {
            config = config.domain_name(d.clone());
        }
        match (&tls.cert, &tls.key) {
            (Some(cert), Some(key)) => {
                config = config.identity(tonic::transport::Identity::from_pem(
                    read_pem(cert)?,
                    read_pem(key)?,
                ));
            }
            (None, None) => {}
            _ => {
                return Err(ConnectError::Tls(
                    "a client certificate needs both the certificate and its key".into(),
                ));
            }
        }
        ep = ep
            .tls_config(config)
            .map_err(|e| ConnectError::Tls(e.to_string()))?;
    }
    Ok(ep)
}

/// Largest message a client accepts (a run's every evaluation with diagnostics can exceed
/// tonic's default of 4 MiB).
pub const MAX_MESSAGE_BYTES: usize = 1 << 30;

/// A client of the client-facing service on `channel`, accepting large results.
pub fn coordinator_client(channel: AuthChannel) -> CoordinatorClient {
    CoordinatorClient::new(channel).max_decoding_message_size(MAX_MESSAGE_BYTES)
}

/// Connects to the coordinator at `address` and wraps the channel with the token.
pub async fn connect(
    address: &str,
    token: Option<&str>,
    tls: Option<&ClientTls>,
) -> Result<AuthChannel, ConnectError> {
    let auth = ClientAuth::new(token)?;
    let channel = endpoint(address, tls)?
        .connect()
        .await
        .map_err(|e| ConnectError::Connect {
            address: address.to_string(),
            reason: error_chain(&e),
        })?;
    Ok(InterceptedService::new(channel, auth))
}

/// An error and its sources on one line.
pub fn error_chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut cur = e.source();
    while let Some(c) = cur {
        s.push_str(": ");
        s.push_str(&c.to_string());
        cur = c.source();
    }
    s
}
