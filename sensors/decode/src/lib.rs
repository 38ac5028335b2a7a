//! # gpsdr-decode: sensor bytes to samples, shared by replay and the live sensors
//!
//! - NMEA 0183 lines to one [`gps_fix::ReceiverFix`] per receiver cycle ([`gps_epoch`]); and
//!   the other way, the sentences the simulator and `gpsdr nmea-out` write ([`nmea_write`]).
//! - CAN frames to wheel, yaw-rate and direction samples through a DBC file and a
//!   per-car mapping ([`can_signal`], [`can_mapping`]).
//! - The log formats: candump `-l` text ([`candump`]) and timestamped NMEA ([`tnmea`]);
//!   a GPS log as timed fixes ([`gps_log`]), as a drive folder replays it.
//! - Which way the car moves now, from the last direction signal ([`travel`]).
//!
//! Units are in the names (`speed_mps`, `yaw_rate_ccw_dps`); yaw rate is
//! counter-clockwise positive and course is clockwise from true north, as in
//! `gpsdr_units::units`. Times are `gpsdr_units::time::MonoTime`. Nothing here opens a
//! socket, and only [`drive_folder::DriveFolder`] opens files (its folder's own):
//! every reader and writer takes `Read`/`Write`.
#![forbid(unsafe_code)]

pub mod can_mapping;
pub mod can_monitor;
pub mod can_signal;
pub mod can_stream;
pub mod candump;
pub mod drive_folder;
pub mod gps_epoch;
pub mod gps_fix;
pub mod gps_log;
pub mod gps_time;
pub mod nmea_line;
pub mod nmea_write;
pub mod tnmea;
pub mod travel;
pub mod trusted_file;
pub mod truth;
