//! What the coordinator's and the worker's configuration loading share: the error type, reading
//! a TOML file over the defaults, and resolving `token_file` into a token.

use serde::de::DeserializeOwned;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// A daemon configuration that cannot be used.
#[derive(Debug, Error)]
pub enum ConfigError {
    /// The file cannot be read.
    #[error("cannot read {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The TOML is malformed or names an unknown key.
    #[error("{path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message (names the key).
        message: String,
    },
    /// An environment variable has an unusable value.
    #[error("environment variable {name}: {message}")]
    Env {
        /// The variable.
        name: String,
        /// Why.
        message: String,
    },
    /// A value is out of range.
    #[error("`{field}` {reason}")]
    Invalid {
        /// The field.
        field: &'static str,
        /// Why.
        reason: String,
    },
}

/// The config type's defaults overlaid with the TOML file at `path` (unknown keys are refused
/// by the type's `deny_unknown_fields`).
pub fn read_toml<T: DeserializeOwned>(path: &Path) -> Result<T, ConfigError> {
    let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    toml::from_str(&text).map_err(|e| ConfigError::Parse {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

/// Replaces `token` by the first line of `token_file` if one is set, and refuses an empty token.
pub fn resolve_token(
    token: &mut Option<String>,
    token_file: &mut Option<PathBuf>,
) -> Result<(), ConfigError> {
    if let Some(path) = token_file.take() {
        let text =
            std::fs::read_to_string(&path).map_err(|source| ConfigError::Read { path, source })?;
        *token = text.lines().next().map(|l| l.trim().to_string());
    }
    if token.as_deref() == Some("") {
        return Err(ConfigError::Invalid {
            field: "token",
            reason: "is empty".into(),
        });
    }
    Ok(())
}
