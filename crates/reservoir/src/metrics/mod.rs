//! Analysis metrics of the paper (Sec. III C, Appendix C) on recorded time series: the
//! time-shifted NRMSE against a target, the autocorrelation function, the locomotion distance
//! and path length, and the behaviour difference `F2`; plus their shared error type and the
//! reusable scratch space that keeps them allocation-free after the first call.

pub mod autocorrelation;
pub mod behavior_difference;
mod error;
pub mod locomotion;
mod numeric;
mod scratch;
pub mod shifted_nrmse;

pub use autocorrelation::{AcfPeak, acf_peak, mean_acf};
pub use behavior_difference::{
    BehaviorDifference, BehaviorDifferenceConfig, BehaviorNormalisation, ShiftedError,
    behavior_difference, behavior_difference_columns,
};
pub use error::MetricError;
pub use locomotion::{locomotion_distance, path_length};
pub use numeric::final_window;
pub(crate) use numeric::{
    fast_fft_len, first_non_finite, min_max, squared_distance, sum_of_squares,
};
pub use scratch::MetricScratch;
pub use shifted_nrmse::{ChannelError, FLAT_CHANNEL_FRACTION, ShiftedNrmse, shifted_nrmse};
