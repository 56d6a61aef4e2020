//! How a client's errors end a program: an error that carries its own exit code ([`Exit`])
//! and a gRPC status in words ([`status_error`]). The codes, which `mfprc` and the Python
//! package's exceptions both use:
//!
//! | code | meaning |
//! |---|---|
//! | 0 | success; for `submit --watch` / `watch`: the run finished |
//! | 1 | an error: bad input, a refused request, an unreachable coordinator |
//! | 2 | bad command line (clap) |
//! | 3 | the watched run failed |
//! | 4 | the watched run was cancelled |
//! | 5 | the watch was cut off before the run ended (coordinator stopped or unreachable) |

/// An error that carries its own exit code.
#[derive(Debug)]
pub struct Exit {
    pub code: u8,
    pub message: String,
}

impl std::fmt::Display for Exit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Exit {}

pub const EXIT_ERROR: u8 = 1;
pub const EXIT_RUN_FAILED: u8 = 3;
pub const EXIT_RUN_CANCELLED: u8 = 4;
pub const EXIT_DISCONNECTED: u8 = 5;

/// An error with `code`.
pub fn exit(code: u8, message: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(Exit {
        code,
        message: message.into(),
    })
}

/// A gRPC status for people: what the coordinator said, and the kind of refusal in words.
pub fn status_error(s: tonic::Status) -> anyhow::Error {
    use tonic::Code;
    let kind = match s.code() {
        Code::InvalidArgument => "refused",
        Code::NotFound => "not found",
        Code::AlreadyExists => "already exists",
        Code::FailedPrecondition => "not possible now",
        Code::PermissionDenied => "permission denied",
        Code::Unauthenticated => "not authenticated (missing or wrong token or certificate)",
        Code::Unavailable => "the coordinator is unavailable",
        Code::DeadlineExceeded => "timed out",
        Code::Internal => "coordinator error",
        _ => "failed",
    };
    let message = s.message().trim();
    if message.is_empty() {
        anyhow::anyhow!("{kind}")
    } else {
        anyhow::anyhow!("{message} ({kind})")
    }
}
