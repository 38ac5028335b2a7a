//! The page's messages: a bus pose or status as one JSON object (docs/VIEW.md lists
//! every field with its unit). Unknown values are `null`, never zero.

use gpsdr_fusion::geodesy::{Geodetic, enu_offset};
use gpsdr_ipc_types::pose::{fusion_mode, init_state, motion_class, pose_flags, pose_valid};
use gpsdr_ipc_types::status::{SensorCountersV1, calib, noise_flags, utc_state};
use gpsdr_ipc_types::{LearntNoiseV1, PoseV1, StatusV1, StatusV2};
use serde_json::{Value, json};

/// The mode's name, as `gpsdr demo` prints it.
pub fn mode_name(m: u8) -> &'static str {
    match m {
        fusion_mode::GPS_DR => "gps+dr",
        fusion_mode::DR_ONLY => "dead reckoning",
        fusion_mode::GPS_ONLY => "gps only",
        fusion_mode::INITIALISING => "initialising",
        _ => "unknown",
    }
}

pub fn class_name(c: u8) -> &'static str {
    match c {
        motion_class::STOP => "stop",
        motion_class::STRAIGHT => "straight",
        motion_class::TURN => "turn",
        motion_class::TRANSITION => "transition",
        motion_class::GPS_BLOCKED => "gps blocked",
        motion_class::GPS_LOW_SPEED => "gps low speed",
        _ => "unknown",
    }
}

fn init_name(s: u8) -> &'static str {
    match s {
        init_state::WAITING_FOR_GPS => "waiting for gps",
        init_state::WAITING_FOR_HEADING => "waiting for heading",
        init_state::CALIBRATING => "calibrating",
        init_state::READY => "ready",
        _ => "unknown",
    }
}

/// The names of the bits set in `v`, lower case (`GPS_SILENT` is `gps_silent`).
fn bit_names(v: u32, all: &[(&str, u32)]) -> Vec<String> {
    all.iter()
        .filter(|(_, b)| v & b != 0)
        .map(|(n, _)| n.to_ascii_lowercase())
        .collect()
}

/// The local frame: east and north metres from the first pose that had a position, and
/// seconds from the first pose; set by the source's poses, every one of them (not only
/// those a frame shows, which depend on timing).
#[derive(Clone, Copy, Debug, Default)]
pub struct Origin {
    t_ns: Option<i64>,
    pos: Option<Geodetic>,
}

impl Origin {
    /// Takes `p` as the origin of what is not set yet.
    pub fn note(&mut self, p: &PoseV1) {
        self.t_ns.get_or_insert(p.header.t_valid_ns);
        if self.pos.is_none() && p.valid_mask & pose_valid::POSITION != 0 {
            self.pos = Some(Geodetic {
                lat_deg: p.lat_deg,
                lon_deg: p.lon_deg,
                h_m: 0.0,
            });
        }
    }

    fn t_s(&self, t_ns: i64) -> f64 {
        (t_ns - self.t_ns.unwrap_or(t_ns)) as f64 * 1e-9
    }

    /// The first position, once a pose had one.
    pub fn position(&self) -> Option<Geodetic> {
        self.pos
    }

    fn east_north(&self, p: Geodetic) -> Option<(f64, f64)> {
        let d = enu_offset(self.pos?, p);
        Some((d.east_m, d.north_m))
    }
}

/// One track point for the page's history: `[t_s, east_m, north_m, class, mode]`, the
/// position `null` while unknown.
pub type TrackPoint = Value;

/// A pose as the page's `pose` event, and its track point (`origin` has noted it).
pub fn pose(p: &PoseV1, n: u64, origin: &Origin) -> (Value, TrackPoint) {
    let has = |bit: u32| p.valid_mask & bit != 0;
    let opt = |bit: u32, v: f64| has(bit).then_some(v);
    let age = |bit: u32, ns: i64| has(bit).then_some(ns as f64 * 1e-9);
    let t_s = origin.t_s(p.header.t_valid_ns);
    let geo = has(pose_valid::POSITION).then_some(Geodetic {
        lat_deg: p.lat_deg,
        lon_deg: p.lon_deg,
        h_m: 0.0,
    });
    let en = geo.and_then(|g| origin.east_north(g));
    let (class, mode) = (class_name(p.motion_class), mode_name(p.fusion_mode));
    let cov = has(pose_valid::POSITION_COV);
    let event = json!({
        "n": n,
        "t_s": t_s,
        "utc_ns": has(pose_valid::UTC).then_some(p.utc_ns),
        "lat_deg": geo.map(|g| g.lat_deg),
        "lon_deg": geo.map(|g| g.lon_deg),
        "east_m": en.map(|e| e.0),
        "north_m": en.map(|e| e.1),
        "heading_deg": opt(pose_valid::HEADING, p.heading_deg),
        "heading_1sigma_deg": opt(pose_valid::HEADING_SIGMA, p.heading_1sigma_deg),
        "speed_mps": opt(pose_valid::SPEED, p.speed_mps),
        "yaw_rate_ccw_dps": opt(pose_valid::YAW_RATE, p.yaw_rate_ccw_dps),
        "distance_m": opt(pose_valid::DISTANCE, p.distance_m),
        "drms_m": cov.then_some(p.drms_m),
        "ellipse": cov.then(|| json!({
            "major_1sigma_m": p.ellipse_major_1sigma_m,
            "minor_1sigma_m": p.ellipse_minor_1sigma_m,
            "major_azimuth_deg": p.ellipse_major_azimuth_deg,
        })),
        "class": class,
        "mode": mode,
        "init": init_name(p.init_state),
        "age_s": {
            "gps": age(pose_valid::AGE_GPS, p.age_gps_ns),
            "wheel": age(pose_valid::AGE_WHEEL, p.age_wheel_ns),
            "gyro": age(pose_valid::AGE_GYRO, p.age_gyro_ns),
        },
        "flags": bit_names(p.flags, pose_flags::ALL),
        "calibration": {
            "gyro_bias_dps": opt(pose_valid::GYRO_BIAS, p.gyro_bias_dps),
            "gyro_scale": opt(pose_valid::GYRO_SCALE, p.gyro_scale),
            "odo_scale": opt(pose_valid::ODO_SCALE, p.odo_scale),
        },
    });
    let point = json!([t_s, en.map(|e| e.0), en.map(|e| e.1), class, mode]);
    (event, point)
}

fn counters(c: &SensorCountersV1) -> Value {
    json!({
        "received": c.received,
        "skipped_invalid": c.skipped_invalid,
        "skipped_out_of_order": c.skipped_out_of_order,
        "skipped_stale": c.skipped_stale,
        "skipped_duplicate": c.skipped_duplicate,
        "rejected": c.rejected,
        "gaps": c.gaps,
        "deadlines_missed": c.deadlines_missed,
    })
}

fn utc_name(s: u8) -> &'static str {
    match s {
        utc_state::NONE => "none",
        utc_state::LOCKED => "locked",
        utc_state::HOLDOVER => "holdover",
        _ => "unknown",
    }
}

fn status_common(s: &StatusV1, version: u8) -> Value {
    json!({
        "version": version,
        "mode": mode_name(s.fusion_mode),
        "poses_published": s.poses_published,
        "utc": utc_name(s.utc_state),
        "calibrated": bit_names(s.calib_mask, calib::ALL),
        "sensors": {
            "gps": counters(&s.gps),
            "wheel": counters(&s.wheel),
            "gyro": counters(&s.gyro),
        },
        "noise": null,
    })
}

/// A version-1 status as the page's `status` event.
pub fn status_v1(s: &StatusV1) -> Value {
    status_common(s, 1)
}

fn noise(n: &LearntNoiseV1) -> Value {
    json!({
        "gyro_rate_hz": n.gyro_rate_hz,
        "gyro_stop_sigma_dps": n.gyro_stop_sigma_dps,
        "gyro_stop_density_dps_rt_hz": n.gyro_stop_density_dps_rt_hz,
        "gyro_bias_dps": n.gyro_bias_dps,
        "gyro_bias_sigma_dps": n.gyro_bias_sigma_dps,
        "course_lag_s": n.course_lag_s,
        "course_sigma_scale": n.course_sigma_scale,
        "course_rho": n.course_rho,
        "gps_uere_m": n.gps_uere_m,
        "gps_tau_s": n.gps_tau_s,
        "gps_antenna_forward_m": n.gps_antenna_forward_m,
        "rest_bias_var_factor": n.rest_bias_var_factor,
        "stop_windows": n.stop_windows,
        "course_residuals": n.course_residuals,
        "flags": bit_names(n.flags, noise_flags::ALL),
    })
}

/// A version-2 status (version 1's fields and the noise learnt) as the `status` event.
pub fn status_v2(s: &StatusV2) -> Value {
    let v1 = StatusV1 {
        header: s.header,
        valid_mask: s.valid_mask,
        calib_mask: s.calib_mask,
        gps: s.gps,
        wheel: s.wheel,
        gyro: s.gyro,
        poses_published: s.poses_published,
        utc_offset_ns: s.utc_offset_ns,
        utc_state: s.utc_state,
        fusion_mode: s.fusion_mode,
        _pad0: [0; 6],
    };
    let mut v = status_common(&v1, 2);
    v["noise"] = noise(&s.noise);
    v
}
