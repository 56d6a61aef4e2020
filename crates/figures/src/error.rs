//! Why a figure could not be drawn: plotters' error, inputs that do not fit the figure, or
//! either of them with what was being drawn.

use thiserror::Error;

/// A figure that could not be drawn or written.
#[derive(Debug, Error)]
pub enum FigureError {
    /// The drawing backend failed (plotters' error, e.g. a file that cannot be written).
    #[error("{0}")]
    Draw(String),
    /// The data does not fit the figure (e.g. a basin level whose rows differ in length).
    #[error("{0}")]
    Data(String),
    /// One of the above while drawing `context` (a file name).
    #[error("{context}: {source}")]
    While {
        /// What was being drawn.
        context: String,
        /// Why it failed.
        source: Box<FigureError>,
    },
}

/// The result of drawing a figure.
pub type Result<T> = std::result::Result<T, FigureError>;

/// Says what was being drawn when an error happened (as `anyhow::Context` does).
pub(crate) trait Context<T> {
    fn with_context(self, context: impl FnOnce() -> String) -> Result<T>;
}

impl<T> Context<T> for Result<T> {
    fn with_context(self, context: impl FnOnce() -> String) -> Result<T> {
        self.map_err(|source| FigureError::While {
            context: context(),
            source: Box::new(source),
        })
    }
}

/// Returns a [`FigureError::Data`] unless `cond` holds.
macro_rules! ensure {
    ($cond:expr, $($fmt:tt)+) => {
        if !$cond {
            return Err($crate::error::FigureError::Data(format!($($fmt)+)));
        }
    };
}
pub(crate) use ensure;
