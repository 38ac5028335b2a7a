use super::*;
use crate::config::OdometerKind;
use crate::geodesy::enu_offset;
use crate::motion_window::GpsQuality;

fn cfg() -> NavConfig {
    NavConfig::can_yaw_rate(0.0, OdometerKind::Speed)
}

fn at(ms: i64) -> MonoTime {
    MonoTime::from_ns(ms * 1_000_000)
}

fn fix(ms: i64, pos: Geodetic, speed_mps: f64, course_deg: f64) -> GpsFix {
    GpsFix {
        t_valid: at(ms),
        t_receive: at(ms),
        utc_ns: None,
        position: Some(pos),
        speed_mps: Some(speed_mps),
        course_deg: Some(course_deg),
        quality: GpsQuality {
            gga_quality: 1,
            rmc_active: Some(true),
            satellites: Some(8),
            hdop: Some(0.9),
            speed_mps: Some(speed_mps),
        },
    }
}

/// Gyro at 100 Hz reading `raw`, odometer at 50 Hz reading `speed`, from `from_ms` for
/// `ms`; returns the last pose.
fn drive(n: &mut NaiveDeadReckoner, from_ms: i64, ms: i64, raw: f64, speed: f64) -> Pose {
    let mut last = None;
    for k in 0..ms / 10 {
        let t = from_ms + 10 * (k + 1);
        if k % 2 == 0 {
            n.on_odometer(OdometerSample {
                t_valid: at(t),
                reading: OdometerReading::Speed { speed_mps: speed },
            });
        }
        last = Some(n.on_gyro(GyroSample {
            t_valid: at(t),
            raw,
        }));
    }
    last.expect("at least one sample")
}

const HOME: Geodetic = Geodetic {
    lat_deg: 37.5,
    lon_deg: 127.0,
    h_m: 0.0,
};

#[test]
fn the_bias_is_the_mean_of_a_stop_of_three_seconds_held_until_the_next() {
    let mut n = NaiveDeadReckoner::new(&cfg());
    drive(&mut n, 0, 1_000, 0.3, 10.0);
    // A 2 s stop is too short: the bias stays 0.
    drive(&mut n, 1_000, 2_000, 0.5, 0.0);
    assert_eq!(n.bias_dps(), 0.0);
    drive(&mut n, 3_000, 1_000, 0.3, 10.0);
    // 4 s: the bias is the stop's mean, and it is held while driving.
    let p = drive(&mut n, 4_000, 4_000, 0.5, 0.0);
    assert!((p.gyro_bias_dps - 0.5).abs() < 1e-12, "{}", p.gyro_bias_dps);
    let p = drive(&mut n, 8_000, 5_000, 0.9, 10.0);
    assert!((p.gyro_bias_dps - 0.5).abs() < 1e-12);
    assert!((p.yaw_rate_dps - 0.4).abs() < 1e-12);
}

#[test]
fn heading_comes_from_a_fast_fix_position_from_every_fix() {
    let mut n = NaiveDeadReckoner::new(&cfg());
    drive(&mut n, 0, 1_000, 0.0, 3.0);
    // 3 m/s: a position but no heading yet.
    n.on_gps(fix(1_000, HOME, 3.0, 90.0));
    let p = drive(&mut n, 1_000, 100, 0.0, 3.0);
    assert_eq!(p.heading_deg, None);
    assert!(p.position.is_some());
    // 10 m/s due east: heading 90, then it dead-reckons east.
    n.on_gps(fix(1_100, HOME, 10.0, 90.0));
    let p = drive(&mut n, 1_100, 10_000, 0.0, 10.0);
    let h = p.heading_deg.expect("heading from the fix");
    assert!((h - 90.0).abs() < 1e-3, "{h}");
    let d = enu_offset(HOME, p.position.expect("position"));
    assert!(
        (d.east_m - 100.0).abs() < 0.5 && d.north_m.abs() < 0.5,
        "{d:?}"
    );
    // A slow fix moves the position back but leaves the heading.
    n.on_gps(fix(11_100, HOME, 2.0, 0.0));
    let p = drive(&mut n, 11_100, 10, 0.0, 10.0);
    assert!((p.heading_deg.unwrap() - 90.0).abs() < 1e-3);
    assert!(enu_offset(HOME, p.position.unwrap()).norm_m() < 0.5);
}

#[test]
fn a_late_fix_is_carried_forward_to_the_latest_gyro_sample() {
    let mut n = NaiveDeadReckoner::new(&cfg());
    drive(&mut n, 0, 1_000, 0.0, 20.0);
    // The fix was valid 0.2 s ago: at 20 m/s the car is 4 m further on.
    n.on_gps(fix(800, HOME, 20.0, 0.0));
    let p = n.pose(at(1_000));
    let d = enu_offset(HOME, p.position.unwrap());
    assert!((d.north_m - 4.0).abs() < 0.01, "{d:?}");
}

#[test]
fn bad_samples_are_counted_never_integrated() {
    let mut n = NaiveDeadReckoner::new(&cfg());
    drive(&mut n, 0, 1_000, 0.0, 10.0);
    let p = n.on_gyro(GyroSample {
        t_valid: at(1_010),
        raw: f64::NAN,
    });
    assert_eq!(p.faults.non_finite, 1);
    let p = n.on_gyro(GyroSample {
        t_valid: at(500),
        raw: 0.0,
    });
    assert_eq!(p.faults.backwards, 1);
    assert!(p.yaw_rate_dps.is_finite());
}
