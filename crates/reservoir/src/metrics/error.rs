//! Why a metric could not be computed.

/// Why a metric could not be computed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MetricError {
    /// The series (or window) has no samples.
    #[error("{series} is empty")]
    Empty {
        /// Which input.
        series: &'static str,
    },
    /// A sample holds NaN or an infinity.
    #[error("{series} sample {index} is not finite")]
    NonFinite {
        /// Which input.
        series: &'static str,
        /// Position of the first offending sample in the slice given.
        index: usize,
    },
    /// The target is NaN/infinite somewhere in the compared window.
    #[error("target channel {channel} is not finite")]
    NonFiniteTarget {
        /// 0-based channel.
        channel: usize,
    },
    /// A target channel is constant over the compared window, so range normalisation divides
    /// by zero.
    #[error("target channel {channel} is constant over the window")]
    ConstantTarget {
        /// 0-based channel.
        channel: usize,
    },
    /// The requested lags do not fit the series.
    #[error("lags {min_lag}..={max_lag} do not fit a series of {len} samples")]
    InvalidLagRange {
        /// First lag asked for.
        min_lag: usize,
        /// Last lag asked for.
        max_lag: usize,
        /// Series length.
        len: usize,
    },
}
