//! The rules both input paths share.

use gpsdr_fusion::wheels::{Wheels, pulses_reading, speed_reading};
use gpsdr_fusion::{MonoTime, OdometerSample};

fn wheels(v: [Option<f64>; 4]) -> Wheels<f64> {
    Wheels {
        front_left: v[0],
        front_right: v[1],
        rear_left: v[2],
        rear_right: v[3],
    }
}

/// The speed sign of the travel: negative in reverse, else positive (unknown travel is
/// taken as forward).
pub fn travel_sign(reversing: bool) -> f64 {
    if reversing { -1.0 } else { 1.0 }
}

/// Wheel speeds as the car sends them (unsigned; fl, fr, rl, rr) -> the odometer sample,
/// signed by the travel, rear axle preferred.
pub fn speed_odometer(
    t_valid: MonoTime,
    speed_mps: [Option<f64>; 4],
    reversing: bool,
) -> Option<OdometerSample> {
    let sign = travel_sign(reversing);
    speed_reading(&wheels(speed_mps.map(|v| v.map(|s| sign * s.abs()))))
        .map(|reading| OdometerSample { t_valid, reading })
}

/// Signed pulse deltas (fl, fr, rl, rr) -> the odometer sample, rear axle preferred.
pub fn pulse_odometer(t_valid: MonoTime, delta: [Option<i64>; 4]) -> Option<OdometerSample> {
    pulses_reading(&wheels(delta.map(|d| d.map(|v| v as f64))))
        .map(|reading| OdometerSample { t_valid, reading })
}
