//! Bus messages to the core's inputs (gpsdrd), by the rules [`crate::decoded`] applies
//! to the decoded drive, so a drive replayed over the bus gives the poses `gpsdr replay`
//! gives:
//!
//! - gyro: `yaw_rate_ccw_dps` (already counter-clockwise) at `t_valid`, if its bit is set;
//! - wheels with pulse counters (the mapping has a modulus): the rolling counters are
//!   unwrapped into signed deltas by `gpsdr_decode`'s [`PulseTracker`] (modulus, gap and
//!   reset rules, reverse gear negative), the rear axle preferred; wheel speeds are then
//!   not used for distance;
//! - wheels without pulses: the four speeds, signed by the gear (reverse negative), rear
//!   axle preferred ([`crate::odometer`]);
//! - GPS: position only with `LAT_LON` (the reader sets it only for a satellite fix),
//!   altitude MSL or 0, speed, course, and the quality the core gates on.

use gpsdr_decode::can_mapping::Travel;
use gpsdr_decode::can_monitor::PulseTracker;
use gpsdr_decode::drive_folder::DEFAULT_MAX_PULSES_PER_S;
use gpsdr_fusion::{Geodetic, GpsFix, GpsQuality, GyroSample, OdometerSample};
use gpsdr_ipc_types::gps_fix::gps_fix_valid as gv;
use gpsdr_ipc_types::gyro::gyro_valid;
use gpsdr_ipc_types::wheel::{gear, wheel_valid};
use gpsdr_ipc_types::{GpsFixV1, GyroSampleV1, WheelSampleV1};

use crate::odometer::{pulse_odometer, speed_odometer};

/// The core's gyro sample, or `None` without a valid yaw rate.
pub fn gyro_input(m: &GyroSampleV1) -> Option<GyroSample> {
    (m.valid_mask & gyro_valid::YAW_RATE != 0 && m.yaw_rate_ccw_dps.is_finite()).then(|| {
        GyroSample {
            t_valid: m.header.t_valid(),
            raw: m.yaw_rate_ccw_dps,
        }
    })
}

/// The core's GPS fix.
pub fn gps_input(m: &GpsFixV1) -> GpsFix {
    let has = |bit: u32| m.valid_mask & bit != 0;
    let position = has(gv::LAT_LON).then(|| Geodetic {
        lat_deg: m.lat_deg,
        lon_deg: m.lon_deg,
        h_m: if has(gv::ALT_MSL) { m.alt_msl_m } else { 0.0 },
    });
    let speed_mps = has(gv::SPEED).then_some(m.speed_mps);
    GpsFix {
        t_valid: m.header.t_valid(),
        t_receive: m.header.t_receive(),
        utc_ns: has(gv::UTC).then_some(m.utc_ns),
        position,
        speed_mps,
        course_deg: has(gv::COURSE).then_some(m.course_deg),
        quality: GpsQuality {
            gga_quality: m.fix_quality,
            // The reader sets LAT_LON exactly for a 2-D or 3-D satellite fix.
            rmc_active: Some(has(gv::LAT_LON)),
            satellites: has(gv::NUM_SATS).then_some(m.num_sats_used),
            hdop: has(gv::HDOP).then_some(f64::from(m.hdop)),
            speed_mps,
        },
    }
}

/// Wheel samples to odometer samples; keeps the pulse counters' state.
#[derive(Clone, Debug)]
pub struct WheelConverter {
    /// `Some` when the car gives pulse counters (the mapping's modulus).
    pulses: Option<PulseTracker>,
    /// Wheel-speed samples not used because the car gives pulses.
    pub speeds_unused: u64,
}

impl WheelConverter {
    /// `pulse_modulus`: the mapping's pulse counter modulus, `None` for a car without counters.
    pub fn new(pulse_modulus: Option<u64>) -> Self {
        WheelConverter {
            pulses: pulse_modulus.map(|m| PulseTracker::new(m, DEFAULT_MAX_PULSES_PER_S)),
            speeds_unused: 0,
        }
    }

    fn travel(m: &WheelSampleV1) -> Travel {
        match (m.valid_mask & wheel_valid::GEAR != 0, m.gear) {
            (true, gear::REVERSE) => Travel::Reverse,
            (true, gear::UNKNOWN) | (false, _) => Travel::Unknown,
            (true, _) => Travel::Forward,
        }
    }

    /// The odometer sample this wheel message gives, if any.
    pub fn push(&mut self, m: &WheelSampleV1) -> Option<OdometerSample> {
        let t_valid = m.header.t_valid();
        let travel = Self::travel(m);
        match &mut self.pulses {
            Some(tracker) => {
                if m.valid_mask & wheel_valid::WHEEL_PULSES == 0 {
                    if m.valid_mask & wheel_valid::WHEEL_SPEED != 0 {
                        self.speeds_unused += 1;
                    }
                    return None;
                }
                let count = m.wheel_pulses.map(|c| Some(u64::from(c)));
                let d = tracker.update(t_valid, count, travel)?;
                pulse_odometer(t_valid, d.delta)
            }
            None => {
                if m.valid_mask & wheel_valid::WHEEL_SPEED == 0 {
                    return None;
                }
                speed_odometer(
                    t_valid,
                    m.wheel_speed_mps.map(Some),
                    travel == Travel::Reverse,
                )
            }
        }
    }
}
