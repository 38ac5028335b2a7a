//! The core's inputs: one type per sensor, each with its time of validity.

use crate::geodesy::Geodetic;
use crate::motion_window::GpsQuality;
use crate::time::MonoTime;

/// One gyro sample. `raw` is in the input's own unit: millivolts for an analogue gyro
/// through an ADC, deg/s (counter-clockwise positive, already sign-converted with
/// [`crate::YawSign`]) for a CAN yaw rate. [`crate::gyro_model::GyroModel`] turns it
/// into a rate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GyroSample {
    pub t_valid: MonoTime,
    pub raw: f64,
}

/// What an odometer sample measured since the previous one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum OdometerReading {
    /// Wheel pulses counted since the previous sample, signed by the direction of
    /// travel (negative while reversing). Integrated as distance, never differentiated.
    /// Fractional when it is the mean of several wheels ([`crate::wheels`]).
    Pulses { delta: f64 },
    /// A wheel speed, m/s, signed by the direction of travel.
    Speed { speed_mps: f64 },
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OdometerSample {
    pub t_valid: MonoTime,
    pub reading: OdometerReading,
}

/// One GPS receiver epoch, as decoded from GGA, RMC, GSA and VTG.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GpsFix {
    /// The fix's time of validity on the monotonic clock.
    pub t_valid: MonoTime,
    /// When the fix was received (its reader's stamp, on the same clock), after
    /// `t_valid` by the receiver's latency. A fix that reaches the core before the gyro
    /// has passed its time waits until the gyro passes this (`navigator/early_fix.rs`).
    pub t_receive: MonoTime,
    /// The fix's UTC time, ns since the Unix epoch, if the receiver gave date and time.
    pub utc_ns: Option<i64>,
    /// Latitude, longitude and altitude (`h_m` is the altitude above the ellipsoid if
    /// known, else above mean sea level; it is only held and passed on).
    pub position: Option<Geodetic>,
    /// Speed over ground, m/s.
    pub speed_mps: Option<f64>,
    /// Course over ground, degrees clockwise from true north.
    pub course_deg: Option<f64>,
    pub quality: GpsQuality,
}
