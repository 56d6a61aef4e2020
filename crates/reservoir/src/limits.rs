//! Limits shared by evaluation configs and training plans.

/// Most control steps an evaluation may ask for per stage (10^7 = 28 hours of robot time).
pub const MAX_STEPS: usize = 10_000_000;
