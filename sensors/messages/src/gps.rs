//! An assembled receiver fix -> `gpsdr.GpsFix.v1`.

use gpsdr_decode::drive_folder::TimedFix;
use gpsdr_decode::gps_fix::ReceiverFix;
use gpsdr_ipc_types::gps_fix::gps_fix_valid as v;
use gpsdr_ipc_types::header::source;
use gpsdr_ipc_types::{GpsFixV1, HeaderV1};
use gpsdr_units::time::Span;

/// The bus message for one assembled fix: valid `latency` before it was received.
pub fn fix_message(fix: &ReceiverFix, latency: Span, source_instance: u16) -> GpsFixV1 {
    let mut m = GpsFixV1 {
        header: HeaderV1 {
            t_valid_ns: (fix.t_receive - latency).as_ns(),
            t_receive_ns: fix.t_receive.as_ns(),
            source: source::GPS_READER,
            source_instance,
            ..HeaderV1::default()
        },
        ..GpsFixV1::default()
    };
    let mut mask = 0;
    if let Some(ns) = fix.utc_unix_ns() {
        m.utc_ns = ns;
        mask |= v::UTC;
    }
    // A position only with a satellite fix: quality 0 or 6 (the receiver's own dead
    // reckoning) is not a measurement. The quality field still says what it was.
    if let (Some(lat), Some(lon), true) = (fix.lat_deg, fix.lon_deg, fix.is_gps_fix()) {
        m.lat_deg = lat;
        m.lon_deg = lon;
        mask |= v::LAT_LON;
        if let Some(a) = fix.alt_msl_m {
            m.alt_msl_m = a;
            mask |= v::ALT_MSL;
        }
    }
    if let Some(s) = fix.speed_mps {
        m.speed_mps = s.max(0.0);
        mask |= v::SPEED;
    }
    if let Some(c) = fix.course_deg {
        m.course_deg = c.rem_euclid(360.0);
        mask |= v::COURSE;
    }
    if let Some(h) = fix.hdop {
        m.hdop = h as f32;
        mask |= v::HDOP;
    }
    if let (Some(a), Some(b)) = (fix.lat_err_1sigma_m, fix.lon_err_1sigma_m) {
        m.h_err_1sigma_m = a.hypot(b) as f32;
        mask |= v::H_ERR;
    }
    if let Some(n) = fix.satellites_used {
        m.num_sats_used = n.min(255) as u8;
        mask |= v::NUM_SATS;
    }
    m.fix_quality = fix.quality.map(|q| q.as_digit()).unwrap_or(0);
    m.valid_mask = mask;
    m
}

/// The message for a fix read from a log, at the times `gpsdr replay` gives it: valid at
/// its UTC mapped onto the log clock, received when its epoch closed. `None` before the
/// mapping is known (replay skips those fixes too).
pub fn timed_fix_message(t: &TimedFix, source_instance: u16) -> Option<GpsFixV1> {
    let t_valid = t.t_valid?;
    let mut m = fix_message(&t.fix, Span::ZERO, source_instance);
    m.header.t_valid_ns = t_valid.as_ns();
    m.header.t_receive_ns = t.t_available.as_ns();
    Some(m)
}

#[cfg(test)]
mod tests {
    use super::*;
    use gpsdr_decode::gps_fix::{FixMode, GgaQuality};
    use gpsdr_units::time::MonoTime;

    #[test]
    fn a_fix_maps_field_by_field_with_validity() {
        let fix = ReceiverFix {
            utc_date: chrono::NaiveDate::from_ymd_opt(2018, 8, 2),
            utc_time: chrono::NaiveTime::from_hms_milli_opt(16, 14, 48, 300),
            t_receive: MonoTime::from_ns(5_000_000_000),
            lat_deg: Some(37.5),
            lon_deg: Some(-122.25),
            alt_msl_m: Some(33.5),
            speed_mps: Some(7.75),
            course_deg: Some(360.0),
            hdop: Some(0.9),
            quality: Some(GgaQuality::Gps),
            mode: FixMode::ThreeD,
            satellites_used: Some(11),
            lat_err_1sigma_m: Some(3.0),
            lon_err_1sigma_m: Some(4.0),
            dead_reckoning: false,
        };
        let m = fix_message(&fix, Span::from_ms(100), 2);
        assert_eq!(m.header.t_receive_ns, 5_000_000_000);
        assert_eq!(m.header.t_valid_ns, 4_900_000_000);
        assert_eq!(m.header.source, source::GPS_READER);
        assert_eq!(m.header.source_instance, 2);
        assert_eq!(m.utc_ns, 1_533_226_488_300_000_000);
        assert_eq!((m.lat_deg, m.lon_deg, m.alt_msl_m), (37.5, -122.25, 33.5));
        assert_eq!((m.speed_mps, m.course_deg), (7.75, 0.0));
        assert_eq!((m.hdop, m.h_err_1sigma_m, m.num_sats_used), (0.9, 5.0, 11));
        assert_eq!(m.fix_quality, 1);
        let all = v::UTC
            | v::LAT_LON
            | v::ALT_MSL
            | v::SPEED
            | v::COURSE
            | v::HDOP
            | v::H_ERR
            | v::NUM_SATS;
        assert_eq!(m.valid_mask, all);

        let dr = ReceiverFix {
            quality: Some(GgaQuality::DeadReckoning),
            mode: FixMode::NoFix,
            lat_err_1sigma_m: None,
            ..fix
        };
        let m = fix_message(&dr, Span::ZERO, 0);
        assert_eq!(m.fix_quality, 6);
        assert_eq!(m.valid_mask & (v::LAT_LON | v::ALT_MSL | v::H_ERR), 0);
        assert_eq!((m.lat_deg, m.lon_deg), (0.0, 0.0));
    }
}
