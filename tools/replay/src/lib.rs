//! # gpsdr-replay: a drive folder through the core, and its evaluation
//!
//! [`replay()`] reads a drive folder (docs/FORMATS.md) through `gpsdr-decode`, exactly
//! as the live sensors decode their bytes, turns the decoded samples into the core's
//! inputs (`gpsdr_core_input::decoded`, re-exported as [`adapter`]), feeds them to `gpsdr_fusion::Navigator` in receive order, and
//! hands every pose to the caller. [`eval`] compares poses with the drive's truth;
//! [`evaluate`] runs both aiding modes on drives with truth and writes the text, JSON
//! and HTML report of `gpsdr eval`;
//! [`calibrate`] estimates a car's sensor model from its drives (`gpsdr calibrate`);
//! [`smooth`] runs the fixed-interval smoother on a recorded drive (`--smooth`);
//! [`wheel_yaw_check`] measures a car's rear-wheel yaw rate against its gyro.
//! Deterministic: the same folder gives the same poses, bit for bit.
#![forbid(unsafe_code)]

/// The decoded samples to the core's inputs (in gpsdr-core-input, shared with gpsdrd).
pub use gpsdr_core_input::decoded as adapter;
pub use gpsdr_core_input::preset::{self, Preset};
pub mod calibrate;
pub mod eval;
pub mod evaluate;
pub mod pose_out;
pub mod replay;
pub mod report;
pub mod smooth;
pub mod wheel_yaw_check;

pub use replay::{Outage, ReplayError, ReplayOptions, ReplaySummary, replay};
