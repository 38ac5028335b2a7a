//! Sensor models: truth in, typed samples out, every parameter from the sensor table.

pub mod gps;
pub mod rate;
pub mod wheels;

pub use gps::{GpsModel, GpsZone, SimFix, ZoneKind};
pub use rate::{GyroVoltageSample, RateDraw, RateErrors, YawRateSample};
pub use wheels::{Direction, WheelPulseSample, WheelSpeedSample, Wheels};
