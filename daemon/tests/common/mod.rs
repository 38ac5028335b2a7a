//! Shared by the daemon's tests: the poses `gpsdr replay` makes, as bus messages.
#![allow(dead_code)]

pub mod live_gps;
pub mod procs;

use std::path::{Path, PathBuf};

use gpsdr_daemon::convert::{InputAges, core_flags, mode_byte};
use gpsdr_daemon::merge::Input;
use gpsdr_decode::drive_folder::{DriveConfig, DriveFolder};
use gpsdr_fusion::Pose;
use gpsdr_ipc_types::GyroSampleV1;
use gpsdr_messages::drive::DriveMessages;
use gpsdr_replay::ReplayOptions;

pub fn rav4() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/rav4/drive")
}

/// `gpsdr replay` on `dir` with no software outage: its poses and the yaw LSB it found.
pub fn replay_poses(dir: &Path) -> (Vec<Pose>, f64) {
    let opts = ReplayOptions {
        outages: Some(Vec::new()),
        ..ReplayOptions::default()
    };
    let mut poses = Vec::new();
    let s = gpsdr_replay::replay(dir, &opts, |p| poses.push(p.clone())).unwrap();
    (poses, s.yaw_lsb_dps)
}

/// The drive's bus messages in publishing order, made by the conversion gpsdr-can and
/// gpsdr-gps publish with (gpsdr-messages).
pub fn drive_messages(dir: &Path) -> (Vec<Input>, Option<u64>) {
    let folder = DriveFolder::open(dir).unwrap();
    let out = DriveMessages::open(&folder, DriveConfig::default())
        .unwrap()
        .map(|m| Input::from(m.unwrap()))
        .collect();
    (out, folder.mapping.pulse_modulus)
}

/// The fields of a pose that come from the core (the daemon adds ages, silent-sensor
/// flags and the gyro reference), bit for bit, as (name, bits).
pub fn core_fields(p: &gpsdr_ipc_types::PoseV1) -> Vec<(&'static str, u64)> {
    let f = |x: f64| x.to_bits();
    let silent = gpsdr_ipc_types::pose::pose_flags::GPS_SILENT
        | gpsdr_ipc_types::pose::pose_flags::WHEEL_SILENT
        | gpsdr_ipc_types::pose::pose_flags::GYRO_SILENT;
    vec![
        ("t_valid_ns", p.header.t_valid_ns as u64),
        ("utc_ns", p.utc_ns as u64),
        ("lat_deg", f(p.lat_deg)),
        ("lon_deg", f(p.lon_deg)),
        ("alt_m", f(p.alt_m)),
        ("vel_east_mps", f(p.vel_east_mps)),
        ("vel_north_mps", f(p.vel_north_mps)),
        ("heading_deg", f(p.heading_deg)),
        ("speed_mps", f(p.speed_mps)),
        ("yaw_rate_ccw_dps", f(p.yaw_rate_ccw_dps)),
        ("distance_m", f(p.distance_m)),
        ("gyro_bias_dps", f(p.gyro_bias_dps)),
        ("gyro_scale", f(p.gyro_scale)),
        ("odo_scale", f(p.odo_scale)),
        ("cov_ee_m2", f(p.cov_ee_m2)),
        ("cov_en_m2", f(p.cov_en_m2)),
        ("cov_nn_m2", f(p.cov_nn_m2)),
        ("drms_m", f(p.drms_m)),
        ("ellipse_major", f(p.ellipse_major_1sigma_m)),
        ("ellipse_minor", f(p.ellipse_minor_1sigma_m)),
        ("ellipse_azimuth", f(p.ellipse_major_azimuth_deg)),
        ("heading_1sigma_deg", f(p.heading_1sigma_deg)),
        ("flags", u64::from(p.flags & !silent)),
        ("motion_class", u64::from(p.motion_class)),
        ("fusion_mode", u64::from(p.fusion_mode)),
        ("init_state", u64::from(p.init_state)),
        ("valid_mask", u64::from(p.valid_mask & 0x1fff)),
    ]
}

/// A replay pose as the daemon would publish it (core fields only are meaningful).
pub fn as_message(p: &Pose) -> gpsdr_ipc_types::PoseV1 {
    let m = gpsdr_daemon::convert::pose_message(p, &GyroSampleV1::default(), &InputAges::default());
    assert_eq!(m.flags, core_flags(p));
    assert_eq!(m.fusion_mode, mode_byte(p.mode));
    m
}

/// The first pose where the core fields differ, and how many differ.
pub fn compare(
    expected: &[gpsdr_ipc_types::PoseV1],
    got: &[gpsdr_ipc_types::PoseV1],
) -> (usize, Option<String>) {
    let mut n = 0;
    let mut first = None;
    for (i, (e, g)) in expected.iter().zip(got).enumerate() {
        let (a, b) = (core_fields(e), core_fields(g));
        if a != b {
            n += 1;
            if first.is_none() {
                let which: Vec<_> = a
                    .iter()
                    .zip(&b)
                    .filter(|(x, y)| x != y)
                    .map(|(x, _)| x.0)
                    .collect();
                first = Some(format!("pose {i}: {which:?}"));
            }
        }
    }
    (n, first)
}
