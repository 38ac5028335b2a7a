//! # gpsdr-messages: decoded samples to bus messages
//!
//! The one place where what `gpsdr-decode` decoded becomes what the sensor processes
//! publish:
//!
//! - [`can::Decoder`]: one received CAN frame -> its gyro message and its wheel message
//!   (at most one of each per frame), through the car mapping and the frame checks;
//!   the wheel message carries the direction held by [`gpsdr_decode::travel`]'s rule;
//! - [`gps::fix_message`]: one assembled receiver fix -> its GPS fix message.
//!
//! gpsdr-can and gpsdr-gps publish what these return; the daemon's equivalence tests
//! feed a drive through the same two, so they check the conversion the live car runs.
#![forbid(unsafe_code)]

pub mod can;
pub mod drive;
pub mod gps;

pub use can::{CanFrame, Decoder, FrameCounts, Out};
pub use gps::{fix_message, timed_fix_message};
