//! Poses as rows: CSV with a header, or JSON lines. The fields are the pose's, with
//! units in their names; times are seconds from the drive's first input.

use gpsdr_fusion::{MonoTime, Pose};
use serde::Serialize;
use std::io::{self, Write};

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct PoseRow {
    pub t_s: f64,
    pub utc_ns: Option<i64>,
    pub lat_deg: Option<f64>,
    pub lon_deg: Option<f64>,
    pub alt_m: Option<f64>,
    pub heading_deg: Option<f64>,
    pub speed_mps: f64,
    pub yaw_rate_dps: f64,
    pub distance_m: f64,
    pub motion_class: &'static str,
    pub mode: &'static str,
    pub h_err_1sigma_m: Option<f64>,
    pub heading_sigma_deg: Option<f64>,
    pub ellipse_major_m: f64,
    pub ellipse_minor_m: f64,
    pub ellipse_orientation_deg: f64,
    pub gyro_bias_dps: f64,
    pub gyro_sf: f64,
    pub odo_scale: f64,
    pub reversing: bool,
    pub gps_rejected: bool,
    pub reacquired: bool,
    pub yaw_sign_suspect: bool,
    /// The gyro bias's 1-sigma as the core reports it, deg/s.
    pub gyro_bias_sigma_dps: f64,
}

impl PoseRow {
    pub fn new(p: &Pose, t0: MonoTime) -> Self {
        PoseRow {
            t_s: p.t.secs_since(t0),
            utc_ns: p.utc_ns,
            lat_deg: p.position.map(|g| g.lat_deg),
            lon_deg: p.position.map(|g| g.lon_deg),
            alt_m: p.position.map(|g| g.h_m),
            heading_deg: p.heading_deg,
            speed_mps: p.speed_mps,
            yaw_rate_dps: p.yaw_rate_dps,
            distance_m: p.distance_m,
            motion_class: p.motion_class.name(),
            mode: p.mode.name(),
            h_err_1sigma_m: p.h_err_1sigma_m,
            heading_sigma_deg: p.heading_sigma_deg,
            ellipse_major_m: p.ellipse.semi_major_m,
            ellipse_minor_m: p.ellipse.semi_minor_m,
            ellipse_orientation_deg: p.ellipse.orientation_deg,
            gyro_bias_dps: p.gyro_bias_dps,
            gyro_sf: p.gyro_sf,
            odo_scale: p.odo_scale,
            reversing: p.flags.reversing,
            gps_rejected: p.flags.gps_rejected,
            reacquired: p.flags.reacquired,
            yaw_sign_suspect: p.flags.yaw_sign_suspect,
            gyro_bias_sigma_dps: p.gyro_bias_sigma_dps,
        }
    }
}

pub const CSV_HEADER: &str = "t_s,utc_ns,lat_deg,lon_deg,alt_m,heading_deg,speed_mps,yaw_rate_dps,distance_m,motion_class,mode,h_err_1sigma_m,heading_sigma_deg,ellipse_major_m,ellipse_minor_m,ellipse_orientation_deg,gyro_bias_dps,gyro_sf,odo_scale,reversing,gps_rejected,reacquired,yaw_sign_suspect,gyro_bias_sigma_dps";

/// An empty cell for `None`, else `v` with `digits` decimals.
fn optf(v: Option<f64>, digits: usize) -> String {
    v.map_or(String::new(), |x| format!("{x:.digits$}"))
}

/// One CSV row, [`CSV_HEADER`]'s columns, each number with its fixed decimals.
///
/// Written by hand, not with the `csv` crate: these bytes are the golden replays'
/// (hashed by tools/replay/tests/golden.rs), and they are fixed-decimal (`{:.3}`,
/// `{:.9}`, ...), which csv's serde writer does not do (it writes the shortest
/// round-trip form: `0.3` where `{:.3}` writes `0.300`); every cell would be formatted here
/// anyway, leaving the crate only the commas. No cell can need quoting (numbers and
/// fixed names).
pub fn write_csv_row(w: &mut impl Write, r: &PoseRow) -> io::Result<()> {
    writeln!(
        w,
        "{:.3},{},{},{},{},{},{:.3},{:.3},{:.3},{},{},{},{},{:.3},{:.3},{:.1},{:.5},{:.6},{:.6},{},{},{},{},{:.5}",
        r.t_s,
        r.utc_ns.map_or(String::new(), |x| x.to_string()),
        optf(r.lat_deg, 9),
        optf(r.lon_deg, 9),
        optf(r.alt_m, 2),
        optf(r.heading_deg, 3),
        r.speed_mps,
        r.yaw_rate_dps,
        r.distance_m,
        r.motion_class,
        r.mode,
        optf(r.h_err_1sigma_m, 2),
        optf(r.heading_sigma_deg, 3),
        r.ellipse_major_m,
        r.ellipse_minor_m,
        r.ellipse_orientation_deg,
        r.gyro_bias_dps,
        r.gyro_sf,
        r.odo_scale,
        r.reversing as u8,
        r.gps_rejected as u8,
        r.reacquired as u8,
        r.yaw_sign_suspect as u8,
        r.gyro_bias_sigma_dps,
    )
}

pub fn write_json_row(w: &mut impl Write, r: &PoseRow) -> io::Result<()> {
    serde_json::to_writer(&mut *w, r)?;
    writeln!(w)
}
