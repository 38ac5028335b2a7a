//! One assembled GPS fix: everything a receiver said about one cycle.

use chrono::{NaiveDate, NaiveDateTime, NaiveTime, Timelike};
use gpsdr_units::time::MonoTime;

/// GGA's fix quality field. `DeadReckoning` (6) is the receiver's own estimate and is
/// never a GPS fix.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GgaQuality {
    Invalid,
    Gps,
    DGps,
    Pps,
    Rtk,
    FloatRtk,
    DeadReckoning,
    Manual,
    Simulation,
}

impl GgaQuality {
    pub(crate) fn from_nmea(t: nmea::sentences::FixType) -> Self {
        use nmea::sentences::FixType as F;
        match t {
            F::Invalid => GgaQuality::Invalid,
            F::Gps => GgaQuality::Gps,
            F::DGps => GgaQuality::DGps,
            F::Pps => GgaQuality::Pps,
            F::Rtk => GgaQuality::Rtk,
            F::FloatRtk => GgaQuality::FloatRtk,
            F::Estimated => GgaQuality::DeadReckoning,
            F::Manual => GgaQuality::Manual,
            F::Simulation => GgaQuality::Simulation,
        }
    }

    /// The NMEA digit (0 to 8).
    pub fn as_digit(self) -> u8 {
        match self {
            GgaQuality::Invalid => 0,
            GgaQuality::Gps => 1,
            GgaQuality::DGps => 2,
            GgaQuality::Pps => 3,
            GgaQuality::Rtk => 4,
            GgaQuality::FloatRtk => 5,
            GgaQuality::DeadReckoning => 6,
            GgaQuality::Manual => 7,
            GgaQuality::Simulation => 8,
        }
    }

    /// Whether this quality is a satellite fix (1 to 5).
    pub fn is_satellite_fix(self) -> bool {
        matches!(
            self,
            GgaQuality::Gps
                | GgaQuality::DGps
                | GgaQuality::Pps
                | GgaQuality::Rtk
                | GgaQuality::FloatRtk
        )
    }
}

/// Fix dimension, numbered as gpsd's TPV `mode` (1 no fix, 2 2D, 3 3D).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum FixMode {
    NoFix = 1,
    TwoD = 2,
    ThreeD = 3,
}

/// A receiver's fix: one receiver cycle, assembled from its GGA, RMC, GSA, VTG, GST, GLL and ZDA.
///
/// Fields a cycle did not carry are `None`; there is no NaN. Whether the cycle is a
/// usable GPS fix is [`ReceiverFix::is_gps_fix`], not the presence of a position.
#[derive(Clone, Debug, PartialEq)]
pub struct ReceiverFix {
    /// UTC date (RMC, else ZDA).
    pub utc_date: Option<NaiveDate>,
    /// UTC time of day of validity (GGA, else RMC, GLL, GST).
    pub utc_time: Option<NaiveTime>,
    /// Receive time of the epoch's first byte (the first line's receive time).
    pub t_receive: MonoTime,
    pub lat_deg: Option<f64>,
    pub lon_deg: Option<f64>,
    /// Altitude above mean sea level (GGA), metres.
    pub alt_msl_m: Option<f64>,
    /// Speed over ground (RMC, else VTG), m/s, never negative.
    pub speed_mps: Option<f64>,
    /// Course over ground, degrees clockwise from true north (RMC, else VTG).
    pub course_deg: Option<f64>,
    /// HDOP from GGA, else the first GSA; `None` when empty or 99.x (invalid).
    pub hdop: Option<f64>,
    /// GGA quality, `None` when the cycle had no GGA.
    pub quality: Option<GgaQuality>,
    /// Fix dimension; `NoFix` unless the cycle is a satellite fix (GGA quality 1 to 5,
    /// or without GGA a valid RMC or GLL) and not dead reckoning.
    pub mode: FixMode,
    /// Satellites used (GGA, else the sum over the cycle's GSAs).
    pub satellites_used: Option<u32>,
    /// GST 1-sigma latitude and longitude errors, metres.
    pub lat_err_1sigma_m: Option<f64>,
    pub lon_err_1sigma_m: Option<f64>,
    /// The receiver marked the cycle as its own dead reckoning (GGA 6, RMC/GLL mode E).
    pub dead_reckoning: bool,
}

impl ReceiverFix {
    /// A usable satellite fix: a position and mode 2D or 3D. The mode is "no fix"
    /// whenever the receiver marks the cycle as dead reckoning, manual or simulated.
    pub fn is_gps_fix(&self) -> bool {
        self.lat_deg.is_some() && self.lon_deg.is_some() && self.mode >= FixMode::TwoD
    }

    /// UTC time of validity as date and time, when both are known.
    pub fn utc(&self) -> Option<NaiveDateTime> {
        Some(self.utc_date?.and_time(self.utc_time?))
    }

    /// UTC time of validity in nanoseconds since the Unix epoch, when date and time are known.
    pub fn utc_unix_ns(&self) -> Option<i64> {
        self.utc()?.and_utc().timestamp_nanos_opt()
    }

    /// Time of day in milliseconds since midnight UTC.
    pub fn time_of_day_ms(&self) -> Option<u32> {
        let t = self.utc_time?;
        Some(t.num_seconds_from_midnight() * 1000 + t.nanosecond() / 1_000_000)
    }
}
