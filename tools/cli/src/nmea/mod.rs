//! NMEA 0183 output for `gpsdr nmea-out`: sentence text, the pose-to-epoch policy, and
//! the serial device or pseudo-terminal the sentences go to.

pub mod epoch;
pub mod port;
pub mod sentence;
