//! # gpsdr-daemon: `gpsdrd`, the fusion daemon
//!
//! `gpsdrd` subscribes to the sensor services, merges them in receive order
//! ([`merge`]), turns each message into the core's input ([`convert`]), feeds
//! `gpsdr_fusion::Navigator` ([`feeder`]) and publishes a pose for every gyro sample and
//! a status about once a second. Calibration is kept between runs ([`calibration`]).
//! Everything here but the calibration file, the recorder ([`record`], `gpsdrd --record`)
//! and the bus ports is pure: no clock, so the tests drive it directly. [`service`] is
//! the daemon between start and exit as a state machine (start, wake, tick, shutdown);
//! the binary adds only the IO loop (WaitSet, signals, systemd's notify protocol).
//!
//! The daemon depends on no sensor process: what they publish is made by
//! `gpsdr-messages`, which its equivalence tests feed a drive through.

pub mod calibration;
pub mod config;
pub mod convert;
pub mod feeder;
pub mod merge;
pub mod record;
pub mod service;

pub use config::Config;
