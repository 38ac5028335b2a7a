//! The header every message begins with.

use iceoryx2::prelude::*;

use crate::{c_consts, c_struct};

c_struct! {
    /// The first member of every gpsdr message.
    ///
    /// All times are `CLOCK_MONOTONIC` nanoseconds (gpsdr's `MonoTime`) of the publishing host.
    #[c_name("gpsdr_header_v1")]
    pub struct HeaderV1 {
        /// Time of validity: when the measured quantity was true (receive time minus the input's latency).
        pub t_valid_ns: i64,
        /// When the sensor process got the bytes (kernel stamp, or first byte of the NMEA epoch). Replay and the daemon order inputs by it. For derived messages (pose, status): the receive time of the newest input used.
        pub t_receive_ns: i64,
        /// When the message was handed to the bus, on the same clock as `t_receive_ns`.
        pub t_publish_ns: i64,
        /// Per-publisher sequence number, counting from 0; a jump is a gap.
        pub seq: u64,
        /// The producing program, one of `source`.
        pub source: u16,
        /// Which instance of that source (e.g. a second GPS receiver), from 0.
        pub source_instance: u16,
        pub _pad0: [u8; 4],
    }
}

c_consts! {
    /// Values of [`HeaderV1::source`].
    pub mod source: u16 {
        UNKNOWN = 0,
        /// The GPS reader (NMEA over serial).
        GPS_READER = 1,
        /// The CAN reader (wheel and gyro signals).
        CAN_READER = 2,
        /// The fusion daemon.
        FUSION = 3,
        /// `gpsdr replay`.
        REPLAY = 4,
        /// `gpsdr sim`.
        SIM = 5,
        /// Test publishers (`gpsdr pub-test`).
        TEST = 6,
    }
}

impl HeaderV1 {
    pub fn t_valid(&self) -> gpsdr_units::MonoTime {
        gpsdr_units::MonoTime::from_ns(self.t_valid_ns)
    }

    pub fn t_receive(&self) -> gpsdr_units::MonoTime {
        gpsdr_units::MonoTime::from_ns(self.t_receive_ns)
    }

    pub fn t_publish(&self) -> gpsdr_units::MonoTime {
        gpsdr_units::MonoTime::from_ns(self.t_publish_ns)
    }
}
