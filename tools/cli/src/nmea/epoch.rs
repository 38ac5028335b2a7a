//! From a pose to one epoch of sentences (GGA, RMC, VTG and GSA), and which poses start
//! an epoch. This is the policy of `gpsdr nmea-out`: how gpsdr's fusion modes read to
//! navigation software that only knows GPS receivers.

use gpsdr_decode::nmea_write::{Dialect, Gga, Gsa, GsaFixMode, ModeIndicator, Rmc, RmcStatus, Vtg};
use gpsdr_ipc_types::gps_fix::{fix_quality, gps_fix_valid};
use gpsdr_ipc_types::pose::{fusion_mode, pose_flags, pose_valid};
use gpsdr_ipc_types::{GpsFixV1, PoseV1};

/// Talker GPS (older software reads nothing else); minutes of latitude and longitude
/// with 5 decimals (1.9 cm of latitude); km/h with 2.
const DIALECT: Dialect = Dialect {
    talker: "GP",
    minute_decimals: 5,
    kmh_decimals: 2,
};
/// A fix older than this (pose time minus fix time) says nothing about the satellites now.
const RECEIVER_INFO_MAX_AGE_NS: i64 = 2_000_000_000;
/// Below this speed over ground the course is the car's heading, not the velocity's direction.
const COURSE_FROM_VELOCITY_MIN_MPS: f64 = 0.1;

/// RMC's status field during dead reckoning.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum RmcStatusInDr {
    /// `V`, as NMEA 0183 2.3 and later require for every mode but A and D.
    #[value(name = "V", alias = "v")]
    V,
    /// `A`, for software that drops a fix with status V.
    #[value(name = "A", alias = "a")]
    A,
}

/// What goes out, besides the pose.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EpochOptions {
    pub rmc_status_in_dr: RmcStatusInDr,
    /// Send GSA (mode 2 with no satellites during dead reckoning); false: never send it.
    pub gsa: bool,
}

/// How the pose was made, as a receiver would say it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FixKind {
    /// No position yet (or no valid one): quality 0, status V, mode N.
    None,
    /// Fused with GPS: quality 1 (2 when the receiver's fix is differential), status A.
    Gps,
    /// Dead reckoning only: quality 6, mode E.
    DeadReckoning,
}

pub fn fix_kind(pose: &PoseV1) -> FixKind {
    if pose.valid_mask & pose_valid::POSITION == 0 {
        return FixKind::None;
    }
    match pose.fusion_mode {
        fusion_mode::GPS_DR | fusion_mode::GPS_ONLY => FixKind::Gps,
        fusion_mode::DR_ONLY => FixKind::DeadReckoning,
        _ => FixKind::None,
    }
}

/// What the GPS receiver last said about its satellites (gpsdr's pose does not carry it).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ReceiverInfo {
    /// Monotonic time of the fix.
    pub t_valid_ns: i64,
    pub differential: bool,
    pub sats_used: Option<u8>,
    pub hdop: Option<f32>,
    pub vdop: Option<f32>,
    pub pdop: Option<f32>,
    pub geoid_sep_m: Option<f64>,
}

impl ReceiverInfo {
    /// From a fix with a position; `None` for a fix without one (it says nothing).
    pub fn from_fix(fix: &GpsFixV1) -> Option<ReceiverInfo> {
        let has = |bit| fix.valid_mask & bit != 0;
        if !has(gps_fix_valid::LAT_LON) || fix.fix_quality == fix_quality::NONE {
            return None;
        }
        let dop = |bit, v: f32| (has(bit) && v.is_finite() && v >= 0.0).then_some(v);
        Some(ReceiverInfo {
            t_valid_ns: fix.header.t_valid_ns,
            differential: fix.fix_quality == fix_quality::DGPS,
            sats_used: has(gps_fix_valid::NUM_SATS).then_some(fix.num_sats_used),
            hdop: dop(gps_fix_valid::HDOP, fix.hdop),
            vdop: dop(gps_fix_valid::VDOP, fix.vdop),
            pdop: dop(gps_fix_valid::PDOP, fix.pdop),
            geoid_sep_m: (has(gps_fix_valid::GEOID_SEP) && fix.geoid_sep_m.is_finite())
                .then_some(fix.geoid_sep_m),
        })
    }
}

/// Speed over ground (never negative) and course over ground, from the pose.
fn ground_track(pose: &PoseV1) -> (Option<f64>, Option<f64>) {
    let has = |bit| pose.valid_mask & bit != 0;
    let heading = has(pose_valid::HEADING).then_some(pose.heading_deg);
    if !has(pose_valid::VELOCITY) {
        let speed = has(pose_valid::SPEED).then_some(pose.speed_mps.abs());
        return (speed, heading);
    }
    let speed = pose.vel_east_mps.hypot(pose.vel_north_mps);
    let course = if speed >= COURSE_FROM_VELOCITY_MIN_MPS {
        Some(
            pose.vel_east_mps
                .atan2(pose.vel_north_mps)
                .to_degrees()
                .rem_euclid(360.0),
        )
    } else {
        heading
    };
    (Some(speed), course)
}

/// How a receiver would say a fix of this kind was made (GGA quality and satellites,
/// the mode indicator, RMC status, GSA mode).
struct Said {
    quality: u8,
    sats_used: Option<u8>,
    mode: ModeIndicator,
    status: RmcStatus,
    gsa_mode: GsaFixMode,
}

fn said(
    kind: FixKind,
    receiver: Option<&ReceiverInfo>,
    three_d: bool,
    opts: &EpochOptions,
) -> Said {
    match kind {
        FixKind::None => Said {
            quality: 0,
            sats_used: Some(0),
            mode: ModeIndicator::NotValid,
            status: RmcStatus::Warning,
            gsa_mode: GsaFixMode::NoFix,
        },
        FixKind::Gps => {
            let differential = receiver.is_some_and(|r| r.differential);
            Said {
                quality: if differential { 2 } else { 1 },
                sats_used: receiver.and_then(|r| r.sats_used),
                mode: if differential {
                    ModeIndicator::Differential
                } else {
                    ModeIndicator::Autonomous
                },
                status: RmcStatus::Valid,
                gsa_mode: if three_d {
                    GsaFixMode::ThreeD
                } else {
                    GsaFixMode::TwoD
                },
            }
        }
        FixKind::DeadReckoning => Said {
            quality: 6,
            sats_used: Some(0),
            mode: ModeIndicator::Estimated,
            status: match opts.rmc_status_in_dr {
                RmcStatusInDr::V => RmcStatus::Warning,
                RmcStatusInDr::A => RmcStatus::Valid,
            },
            gsa_mode: GsaFixMode::TwoD,
        },
    }
}

/// The epoch's sentences for `pose`, each with its `\r\n`, in the order GGA, RMC, VTG, GSA
/// (gpsd 3.22 needs GGA before RMC: it reads an RMC with no satellites counted yet as no
/// fix).
pub fn sentences(
    pose: &PoseV1,
    receiver: Option<&ReceiverInfo>,
    opts: &EpochOptions,
) -> Vec<String> {
    let has = |bit| pose.valid_mask & bit != 0;
    let kind = fix_kind(pose);
    let utc_ns = has(pose_valid::UTC).then_some(pose.utc_ns);
    let receiver = receiver.filter(|r| {
        (0..=RECEIVER_INFO_MAX_AGE_NS).contains(&(pose.header.t_valid_ns - r.t_valid_ns))
    });
    let position = (kind != FixKind::None).then_some((pose.lat_deg, pose.lon_deg));
    let (speed, course) = match kind {
        FixKind::None => (None, None),
        _ => ground_track(pose),
    };
    let altitude = (kind != FixKind::None && has(pose_valid::ALTITUDE)).then_some(pose.alt_m);
    let geoid_sep_m = receiver
        .and_then(|r| r.geoid_sep_m)
        .filter(|_| altitude.is_some());
    let three_d = altitude.is_some() && pose.flags & pose_flags::ALTITUDE_HELD == 0;
    let Said {
        quality,
        sats_used,
        mode,
        status,
        gsa_mode,
    } = said(kind, receiver, three_d, opts);
    // Dilutions of precision describe satellites in use: none during dead reckoning.
    let dops = receiver.filter(|_| kind == FixKind::Gps);
    let mut out = vec![
        Gga {
            utc_ns,
            lat_lon_deg: position,
            quality,
            sats_used,
            hdop: dops.and_then(|r| r.hdop).map(f64::from),
            alt_msl_m: altitude,
            geoid_sep_m,
            dgps_station: None,
        }
        .sentence(&DIALECT),
        Rmc {
            utc_ns,
            status,
            lat_lon_deg: position,
            speed_over_ground_mps: speed,
            course_deg: course,
            mode,
        }
        .sentence(&DIALECT),
        Vtg {
            course_deg: course,
            speed_over_ground_mps: speed,
            mode,
        }
        .sentence(&DIALECT),
    ];
    if opts.gsa {
        out.push(
            Gsa {
                mode: gsa_mode,
                prns: Vec::new(),
                pdop: dops.and_then(|r| r.pdop).map(f64::from),
                hdop: dops.and_then(|r| r.hdop).map(f64::from),
                vdop: dops.and_then(|r| r.vdop).map(f64::from),
            }
            .sentence(&DIALECT),
        );
    }
    out.into_iter().map(|s| s + "\r\n").collect()
}

/// Picks the poses that start an epoch: the first pose in each period of the epoch clock
/// (UTC where the pose has it, else its monotonic time). The poses come at the gyro's
/// rate (about 100 Hz), so an epoch is stamped within one gyro period after the period's
/// start, with that pose's own time and position.
#[derive(Clone, Debug)]
pub struct Cadence {
    period_ns: i64,
    last_slot: Option<(bool, i64)>,
}

impl Cadence {
    pub fn new(rate_hz: f64) -> Cadence {
        Cadence {
            period_ns: (1e9 / rate_hz).round() as i64,
            last_slot: None,
        }
    }

    /// True when `pose` opens a new period (a clock that jumps back opens one too).
    pub fn admits(&mut self, pose: &PoseV1) -> bool {
        let utc = pose.valid_mask & pose_valid::UTC != 0;
        let clock_ns = if utc {
            pose.utc_ns
        } else {
            pose.header.t_valid_ns
        };
        let slot = (utc, clock_ns.div_euclid(self.period_ns));
        if self.last_slot == Some(slot) {
            return false;
        }
        self.last_slot = Some(slot);
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const T0_UTC_NS: i64 = 1_714_608_000_000_000_000;

    fn pose(mode: u8) -> PoseV1 {
        PoseV1 {
            valid_mask: pose_valid::UTC
                | pose_valid::POSITION
                | pose_valid::ALTITUDE
                | pose_valid::VELOCITY
                | pose_valid::HEADING
                | pose_valid::SPEED,
            utc_ns: T0_UTC_NS + 150_000_000,
            lat_deg: 37.5,
            lon_deg: 127.0,
            alt_m: 40.0,
            vel_east_mps: 10.0,
            vel_north_mps: 0.0,
            heading_deg: 90.0,
            speed_mps: 10.0,
            fusion_mode: mode,
            ..PoseV1::default()
        }
    }

    fn opts(status: RmcStatusInDr, gsa: bool) -> EpochOptions {
        EpochOptions {
            rmc_status_in_dr: status,
            gsa,
        }
    }

    fn field(sentence: &str, i: usize) -> String {
        let body = sentence.trim_end().split('*').next().unwrap();
        body.split(',').nth(i).unwrap().to_owned()
    }

    #[test]
    fn dead_reckoning_is_quality_6_mode_e_and_the_chosen_rmc_status() {
        let p = pose(fusion_mode::DR_ONLY);
        let v = sentences(&p, None, &opts(RmcStatusInDr::V, true));
        assert_eq!(v.len(), 4);
        assert_eq!(field(&v[0], 6), "6", "GGA quality: {}", v[0]);
        assert_eq!(field(&v[0], 7), "00", "GGA satellites");
        assert_eq!(field(&v[1], 2), "V", "RMC status: {}", v[1]);
        assert_eq!(field(&v[1], 12), "E", "RMC mode");
        assert_eq!(field(&v[2], 9), "E", "VTG mode");
        assert_eq!(field(&v[3], 2), "2", "GSA mode: {}", v[3]);
        assert!((3..15).all(|i| field(&v[3], i).is_empty()), "no satellites");
        let a = sentences(&p, None, &opts(RmcStatusInDr::A, false));
        assert_eq!(a.len(), 3, "no GSA");
        assert_eq!(field(&a[1], 2), "A");
        assert_eq!(field(&a[1], 12), "E");
    }

    #[test]
    fn with_gps_the_receivers_satellites_and_dops_are_passed_on_while_recent() {
        let mut p = pose(fusion_mode::GPS_DR);
        p.header.t_valid_ns = 10_000_000_000;
        let r = ReceiverInfo {
            t_valid_ns: 9_500_000_000,
            sats_used: Some(9),
            hdop: Some(0.9),
            pdop: Some(1.7),
            vdop: Some(1.4),
            geoid_sep_m: Some(18.25),
            ..ReceiverInfo::default()
        };
        let s = sentences(&p, Some(&r), &opts(RmcStatusInDr::V, true));
        assert_eq!(field(&s[0], 6), "1");
        assert_eq!(field(&s[0], 7), "09");
        assert_eq!(field(&s[0], 8), "0.9");
        assert_eq!(field(&s[0], 11), "18.2");
        assert_eq!(field(&s[1], 2), "A");
        assert_eq!(field(&s[1], 12), "A");
        assert_eq!(field(&s[3], 2), "3");
        assert_eq!(field(&s[3], 15), "1.7");
        // Three seconds later the fix says nothing about the satellites.
        p.header.t_valid_ns = 12_500_000_000;
        let s = sentences(&p, Some(&r), &opts(RmcStatusInDr::V, true));
        assert_eq!(field(&s[0], 7), "");
        assert_eq!(field(&s[0], 8), "");
        // During dead reckoning: no satellites and no DOPs, however recent the fix.
        let mut dr = pose(fusion_mode::DR_ONLY);
        dr.header.t_valid_ns = 10_000_000_000;
        let s = sentences(&dr, Some(&r), &opts(RmcStatusInDr::V, true));
        assert_eq!(field(&s[0], 7), "00");
        assert_eq!(field(&s[0], 8), "");
        assert_eq!(field(&s[3], 15), "");
    }

    #[test]
    fn no_position_is_no_fix() {
        let mut p = pose(fusion_mode::GPS_DR);
        p.valid_mask &= !pose_valid::POSITION;
        let s = sentences(&p, None, &opts(RmcStatusInDr::A, true));
        assert_eq!(field(&s[0], 2), "");
        assert_eq!(field(&s[0], 6), "0");
        assert_eq!(field(&s[1], 2), "V");
        assert_eq!(field(&s[1], 12), "N");
        assert_eq!(field(&s[3], 2), "1");
        // Initialising is no fix either, whatever the position.
        let s = sentences(
            &pose(fusion_mode::INITIALISING),
            None,
            &opts(RmcStatusInDr::A, true),
        );
        assert_eq!(field(&s[0], 6), "0");
    }

    #[test]
    fn course_is_the_velocitys_direction_and_reversing_speed_is_positive() {
        let mut p = pose(fusion_mode::GPS_DR);
        // Reversing northwards: nose south (180), moving north.
        p.heading_deg = 180.0;
        p.speed_mps = -2.0;
        p.vel_east_mps = 0.0;
        p.vel_north_mps = 2.0;
        let s = sentences(&p, None, &opts(RmcStatusInDr::V, false));
        assert_eq!(field(&s[1], 8), "0.00");
        assert_eq!(field(&s[1], 7), "3.89"); // 2 m/s in knots
        // Standing: the heading.
        p.vel_north_mps = 0.0;
        let s = sentences(&p, None, &opts(RmcStatusInDr::V, false));
        assert_eq!(field(&s[1], 8), "180.00");
        assert_eq!(field(&s[2], 7), "0.00");
    }

    #[test]
    fn the_cadence_takes_the_first_pose_of_each_period() {
        let mut c = Cadence::new(10.0);
        let mut p = pose(fusion_mode::GPS_DR);
        let mut admitted = Vec::new();
        for k in 0..100 {
            p.utc_ns = T0_UTC_NS + 5_000_000 + k * 12_000_000; // 83 Hz
            if c.admits(&p) {
                admitted.push(p.utc_ns - T0_UTC_NS);
            }
        }
        assert_eq!(admitted.len(), 12, "{admitted:?}");
        for w in admitted.windows(2) {
            assert_eq!(w[1] / 100_000_000, w[0] / 100_000_000 + 1, "{admitted:?}");
        }
        // A clock that jumps back (a new drive) starts again at once.
        p.utc_ns = T0_UTC_NS;
        assert!(c.admits(&p));
    }
}
