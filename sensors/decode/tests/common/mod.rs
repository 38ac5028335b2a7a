//! Shared by the integration tests: the RAV4 minute's u-blox fixes as 1 Hz NMEA.
#![allow(dead_code)]

use gpsdr_decode::nmea_line::with_checksum;
use gpsdr_decode::tnmea::TnmeaWriter;
use gpsdr_units::time::MonoTime;

pub use gpsdr_test_support::data;

/// Unix seconds of `t_boot_s = 0` on the RAV4 minute: GPS time of week is
/// `t_boot_s + 357697.849502` in GPS week 2012, and GPS - UTC = 18 s in 2018.
pub const RAV4_BOOT_ZERO_UNIX_S: f64 = 315_964_800.0 + 2012.0 * 604_800.0 + 357_697.849502 - 18.0;

fn ddmm(deg: f64, pos: char, neg: char, deg_digits: usize) -> String {
    let h = if deg < 0.0 { neg } else { pos };
    let a = deg.abs();
    let d = a.floor();
    let m = (a - d) * 60.0;
    format!("{:0w$}{:010.7},{h}", d as u32, m, w = deg_digits)
}

/// One row of gnss_ublox_fix.csv.
pub struct UbloxRow {
    pub t_boot_us: i64,
    pub lat: f64,
    pub lon: f64,
    pub speed_mps: f64,
    pub utc_ms: i64,
    pub alt_m: f64,
    pub bearing_deg: f64,
}

pub fn ublox_rows() -> Vec<UbloxRow> {
    let text = std::fs::read_to_string(data("rav4/gnss_ublox_fix.csv")).unwrap();
    text.lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let (a, b) = f[0].split_once('.').unwrap();
            UbloxRow {
                t_boot_us: a.parse::<i64>().unwrap() * 1_000_000
                    + format!("{b:0<6}").parse::<i64>().unwrap(),
                lat: f[1].parse().unwrap(),
                lon: f[2].parse().unwrap(),
                speed_mps: f[3].parse().unwrap(),
                utc_ms: f[4].parse().unwrap(),
                alt_m: f[5].parse().unwrap(),
                bearing_deg: f[6].parse().unwrap(),
            }
        })
        .collect()
}

/// The fixes decimated to 1 Hz (the first fix of each UTC second) as timestamped NMEA
/// on the `boot` clock: a GGA received at the row's `t_boot_s`, an RMC 10 ms later.
/// The CSV has no HDOP or satellite count: HDOP 0.9 and 9 satellites are written.
pub fn rav4_tnmea_1hz() -> String {
    let mut w = TnmeaWriter::new(Vec::new(), "boot").unwrap();
    let mut last_s = None;
    for r in ublox_rows() {
        let s = r.utc_ms.div_euclid(1000);
        if last_s == Some(s) {
            continue;
        }
        last_s = Some(s);
        let utc = chrono::DateTime::from_timestamp_millis(r.utc_ms).unwrap();
        let hms = utc.format("%H%M%S%.3f").to_string();
        let date = utc.format("%d%m%y").to_string();
        let lat = ddmm(r.lat, 'N', 'S', 2);
        let lon = ddmm(r.lon, 'E', 'W', 3);
        let gga = with_checksum(&format!(
            "GNGGA,{hms},{lat},{lon},1,09,0.9,{:.1},M,-32.0,M,,",
            r.alt_m
        ));
        let rmc = with_checksum(&format!(
            "GNRMC,{hms},A,{lat},{lon},{:.3},{:.2},{date},,,A",
            r.speed_mps / 0.514_444,
            r.bearing_deg
        ));
        let t = MonoTime::from_ns(r.t_boot_us * 1000);
        w.write_line(t, &gga).unwrap();
        w.write_line(MonoTime::from_ns(t.as_ns() + 10_000_000), &rmc)
            .unwrap();
    }
    String::from_utf8(w.into_inner()).unwrap()
}
