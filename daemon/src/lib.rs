//! # gpsdr-daemon: `gpsdrd`, the fusion daemon
//!
//! `gpsdrd` subscribes to the sensor services, merges them in receive order
//! ([`merge`]), turns each message into the core's input ([`convert`]), feeds
//! `gpsdr_fusion::Navigator` ([`feeder`]) and publishes a pose for every gyro sample and
//! a status about once a second. Calibration is kept between runs ([`calibration`]).
//! Everything here but the binary, the calibration file and the recorder ([`record`],
//! `gpsdrd --record`) is pure: no IO, no clock, so the tests drive it directly.
//!
//! [`drive_messages`] turns a decoded drive folder into the bus messages the sensor
//! processes would have published, for the in-process equivalence tests.

pub mod calibration;
pub mod config;
pub mod convert;
pub mod drive_messages;
pub mod feeder;
pub mod merge;
pub mod record;

pub use config::Config;
