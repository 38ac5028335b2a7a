//! # gpsdr-daemon: `gpsdrd`, the fusion daemon
//!
//! `gpsdrd` subscribes to the sensor services, merges them in receive order
//! ([`merge`]), turns each message into the core's input ([`convert`]), feeds
//! `gpsdr_fusion::Navigator` ([`feeder`]) and publishes a pose for every gyro sample and
//! a status about once a second. Calibration is kept between runs ([`calibration`]).
//! Everything here but the binary, the calibration file and the recorder ([`record`],
//! `gpsdrd --record`) is pure: no IO, no clock, so the tests drive it directly.
//!
//! The daemon depends on no sensor process: what they publish is made by
//! `gpsdr-messages`, which its equivalence tests feed a drive through.

pub mod calibration;
pub mod config;
pub mod convert;
pub mod feeder;
pub mod merge;
pub mod record;

pub use config::Config;
