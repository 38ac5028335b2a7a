//! NMEA 0183 output for `gpsdr nmea-out`: the pose-to-epoch policy (the sentences are
//! gpsdr-decode's writer's, `gpsdr_decode::nmea_write`), and the serial device or
//! pseudo-terminal the sentences go to.

pub mod epoch;
pub mod gpsd_control;
pub mod port;
