//! # gpsdr-units: time and units, the ground every gpsdr crate stands on
//!
//! - [`time`]: the one time base, signed nanoseconds on the monotonic clock
//!   ([`MonoTime`], [`Span`], [`Latency`], [`Stamped`]);
//! - [`units`]: frames, units and sign conventions ([`Enu`], [`EnuVelocity`],
//!   [`YawSign`], degree wrapping, km/h and knots to m/s).
//!
//! It has no dependencies, so the bus contract, the decoders and the sensor processes
//! build and version apart from the estimator (`gpsdr-fusion`, which re-exports both
//! modules under its own name).
#![forbid(unsafe_code)]

pub mod time;
pub mod units;

pub use time::{Latency, MonoTime, Span, Stamped};
pub use units::{Enu, EnuVelocity, YawSign};
