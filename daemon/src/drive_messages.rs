//! A decoded drive folder as the bus messages the sensor processes publish.
//!
//! The in-process equivalence tests (daemon/tests/equivalence.rs) read a drive through
//! `gpsdr_decode::drive_folder` (the code `gpsdr replay` reads it with) and feed the
//! daemon's merger and feeder what comes out of here, the inputs `gpsdr replay` sees as
//! bus messages:
//!
//! - a yaw-rate sample: a gyro message at the frame's stamp (receive time and validity);
//! - wheel speeds or pulse counters: a wheel message with the direction last decoded as
//!   its gear (reverse, else drive); the daemon signs and unwraps them;
//! - a GPS fix: `gpsdr_gps::fix_message`, with the drive's time of validity (its UTC
//!   mapping) and the time the epoch closed as its receive time; fixes before the
//!   mapping is known have no time of validity and are not published (as replay skips
//!   them).
//!
//! What a message cannot carry is counted in [`DriveMessageCounts`]: a wheel sample with
//! some wheels missing (the message has one validity bit for all four).

use gpsdr_decode::can_mapping::{CanSample, Travel};
use gpsdr_decode::drive_folder::DriveInput;
use gpsdr_fusion::Span;
use gpsdr_ipc_types::gyro::gyro_valid;
use gpsdr_ipc_types::header::source;
use gpsdr_ipc_types::wheel::{gear, wheel_valid};
use gpsdr_ipc_types::{GpsFixV1, GyroSampleV1, HeaderV1, WheelSampleV1};

use crate::merge::Input;

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DriveMessageCounts {
    pub gyro: u64,
    pub wheel: u64,
    pub gps: u64,
    pub gps_without_time: u64,
    pub partial_wheels: u64,
}

#[derive(Clone, Debug, Default)]
pub struct DriveMessages {
    travel: Option<Travel>,
    pub counts: DriveMessageCounts,
}

fn can_header(t: gpsdr_fusion::MonoTime) -> HeaderV1 {
    HeaderV1 {
        t_valid_ns: t.as_ns(),
        t_receive_ns: t.as_ns(),
        source: source::CAN_READER,
        ..HeaderV1::default()
    }
}

impl DriveMessages {
    fn wheel(&self, t: gpsdr_fusion::MonoTime) -> WheelSampleV1 {
        let mut w = WheelSampleV1 {
            header: can_header(t),
            ..WheelSampleV1::default()
        };
        let g = match self.travel {
            Some(Travel::Reverse) => gear::REVERSE,
            Some(Travel::Forward) => gear::DRIVE,
            Some(Travel::Unknown) | None => gear::UNKNOWN,
        };
        if g != gear::UNKNOWN {
            w.gear = g;
            w.valid_mask |= wheel_valid::GEAR;
        }
        w
    }

    /// The messages for one decoded input (none, or one).
    pub fn push(&mut self, input: &DriveInput) -> Option<Input> {
        match input {
            DriveInput::Pulses(_) => None,
            DriveInput::Gps(t) => {
                let Some(t_valid) = t.t_valid else {
                    self.counts.gps_without_time += 1;
                    return None;
                };
                let mut m: GpsFixV1 = gpsdr_gps::fix_message(&t.fix, Span::ZERO, 0);
                m.header.t_valid_ns = t_valid.as_ns();
                m.header.t_receive_ns = t.t_available.as_ns();
                self.counts.gps += 1;
                Some(Input::Gps(m))
            }
            DriveInput::Can { sample, .. } => match *sample {
                CanSample::YawRate {
                    t,
                    yaw_rate_ccw_dps,
                } => {
                    self.counts.gyro += 1;
                    Some(Input::Gyro(GyroSampleV1 {
                        header: can_header(t),
                        valid_mask: gyro_valid::YAW_RATE,
                        yaw_rate_ccw_dps,
                        ..GyroSampleV1::default()
                    }))
                }
                CanSample::Direction { travel, .. } => {
                    self.travel = Some(travel);
                    None
                }
                CanSample::WheelSpeeds { t, speed_mps } => {
                    let [Some(a), Some(b), Some(c), Some(d)] = speed_mps else {
                        self.counts.partial_wheels += 1;
                        return None;
                    };
                    let mut w = self.wheel(t);
                    w.wheel_speed_mps = [a, b, c, d];
                    w.valid_mask |= wheel_valid::WHEEL_SPEED;
                    self.counts.wheel += 1;
                    Some(Input::Wheel(w))
                }
                CanSample::WheelPulses { t, count } => {
                    let [Some(a), Some(b), Some(c), Some(d)] = count else {
                        self.counts.partial_wheels += 1;
                        return None;
                    };
                    let mut w = self.wheel(t);
                    // Rolling counters: the low 32 bits keep their differences.
                    w.wheel_pulses = [a as u32, b as u32, c as u32, d as u32];
                    w.valid_mask |= wheel_valid::WHEEL_PULSES;
                    self.counts.wheel += 1;
                    Some(Input::Wheel(w))
                }
            },
        }
    }
}
