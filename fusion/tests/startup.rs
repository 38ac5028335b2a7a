//! Start-up states, warm start, reversing, mounting and the yaw-sign monitor (issue 8).
#![allow(clippy::disallowed_macros)] // tests print their figures

mod synthetic;

use gpsdr_fusion::pose::UpdateKind;
use gpsdr_fusion::startup::{BiasInit, Calibration, HeadingInit, PositionInit};
use gpsdr_fusion::units::heading_diff_deg;
use gpsdr_fusion::{FusionMode, NavConfig, Navigator, OdometerKind, Pose};
use synthetic::{Sensors, leg, ramp, run, simulate, straight};

const PULSES: OdometerKind = OdometerKind::Pulses {
    metres_per_pulse: 0.4203,
};

fn cfg() -> NavConfig {
    NavConfig::can_yaw_rate(0.01, PULSES)
}

fn first(poses: &[Pose], f: impl Fn(&Pose) -> bool) -> Option<f64> {
    poses
        .iter()
        .find(|p| f(p))
        .map(|p| p.t.as_secs_f64() - 100.0)
}

#[test]
fn cold_start_heading_needs_3s_of_course_and_no_dr_position_before() {
    // Drives off at once (never stops, like the RAV4 minute), 12 m/s from 3 s on.
    let drive = simulate(
        &[ramp(3.0, 0.0, 12.0), leg(30.0, 12.0, 0.0)],
        120.0,
        &Sensors::default(),
        3,
    );
    let poses = run(&mut Navigator::new(cfg()), &drive);
    let t_heading = first(&poses, |p| p.heading_deg.is_some()).unwrap();
    let before = poses
        .iter()
        .filter(|p| p.heading_deg.is_none() && p.position.is_some());
    assert!(
        before
            .clone()
            .all(|p| p.mode == FusionMode::GpsOnly && p.h_err_1sigma_m.is_none())
    );
    let last = poses.last().unwrap();
    println!(
        "heading known at {t_heading:.2} s ({:?}); bias {:?}",
        last.init.heading, last.init.bias
    );
    // Course is usable from 5 m/s (1.25 s); three more seconds of it.
    assert!((4.0..6.5).contains(&t_heading), "{t_heading}");
    assert_eq!(last.init.heading, HeadingInit::GpsCourse);
    assert_eq!(last.init.position, PositionInit::Gps);
    assert_eq!(
        last.init.bias,
        BiasInit::StraightWithGps,
        "the car never stops: bias from straight driving with GPS"
    );
    assert!(heading_diff_deg(last.heading_deg.unwrap(), 120.0).abs() < 1.0);
}

#[test]
fn heading_from_30m_of_displacement_without_course() {
    let s = Sensors {
        gps_course: false,
        gps_pos_sigma_m: 0.5,
        ..Sensors::default()
    };
    let drive = simulate(
        &[leg(4.0, 0.0, 0.0), ramp(2.0, 0.0, 4.0), leg(30.0, 4.0, 0.0)],
        200.0,
        &s,
        5,
    );
    let poses = run(&mut Navigator::new(cfg()), &drive);
    let t = first(&poses, |p| p.heading_deg.is_some()).expect("no heading");
    let last = poses.last().unwrap();
    println!(
        "heading from displacement at {t:.1} s: {:.2} deg (true 200)",
        last.heading_deg.unwrap()
    );
    assert_eq!(last.init.heading, HeadingInit::GpsDisplacement);
    assert!(heading_diff_deg(last.heading_deg.unwrap(), 200.0).abs() < 5.0);
    assert_eq!(last.init.bias, BiasInit::Standstill);
}

fn warm(heading_deg: f64) -> Calibration {
    Calibration {
        gyro_sf: 1.0,
        gyro_bias_units: 0.0,
        gyro_bias_sigma_dps: 0.01,
        odo_scale: 0.4203,
        position: Some(synthetic::START),
        heading_deg: Some(heading_deg),
        noise: None,
    }
}

#[test]
fn warm_start_is_checked_against_the_first_course() {
    let drive = simulate(
        &[
            leg(3.0, 0.0, 0.0),
            ramp(3.0, 0.0, 10.0),
            leg(20.0, 10.0, 0.0),
        ],
        60.0,
        &Sensors::default(),
        7,
    );
    // Right heading: confirmed, and DR runs from the first sample, before any GPS.
    let poses = run(&mut Navigator::with_calibration(cfg(), warm(61.0)), &drive);
    assert!(poses[0].heading_deg.is_some() && poses[0].position.is_some());
    assert_eq!(poses[0].init.heading, HeadingInit::Stored);
    assert_eq!(poses[0].init.position, PositionInit::Stored);
    assert_eq!(
        poses.last().unwrap().init.heading,
        HeadingInit::StoredConfirmed
    );
    // 90 deg off (the car was turned on a car-park turntable): reset to the course.
    let poses = run(&mut Navigator::with_calibration(cfg(), warm(150.0)), &drive);
    let last = poses.last().unwrap();
    let err = heading_diff_deg(last.heading_deg.unwrap(), 60.0);
    println!(
        "warm start 90 deg off: {:?}, final heading error {err:.2} deg",
        last.init.heading
    );
    assert_eq!(last.init.heading, HeadingInit::StoredRejected);
    assert!(err.abs() < 1.0);
}

#[test]
fn a_cold_start_underground_says_so() {
    let s = Sensors {
        gps: false,
        ..Sensors::default()
    };
    let drive = simulate(
        &[
            leg(5.0, 0.0, 0.0),
            ramp(3.0, 0.0, 5.0),
            leg(20.0, 5.0, 10.0),
        ],
        0.0,
        &s,
        9,
    );
    let poses = run(&mut Navigator::new(cfg()), &drive);
    let last = poses.last().unwrap();
    assert_eq!(last.mode, FusionMode::Initialising);
    assert_eq!(last.init.position, PositionInit::Unknown);
    assert_eq!(last.init.heading, HeadingInit::Unknown);
    assert!(last.position.is_none() && last.heading_deg.is_none() && last.h_err_1sigma_m.is_none());
    // It still learnt its bias while it waited.
    assert_eq!(last.init.bias, BiasInit::Standstill);
}

fn reversing_drive(s: &Sensors) -> synthetic::Drive {
    // Forward at 8 m/s, stop, reverse 20 s at 2 m/s (GPS course points backwards), stop.
    let legs = straight(
        3.0,
        &[
            (3.0, 8.0, 20.0),
            (3.0, 0.0, 2.0),
            (2.0, -2.0, 20.0),
            (2.0, 0.0, 5.0),
        ],
    );
    simulate(&legs, 10.0, s, 11)
}

#[test]
fn reversing_with_a_direction_signal() {
    let drive = reversing_drive(&Sensors::default());
    let poses = run(&mut Navigator::new(cfg()), &drive);
    let reversing: Vec<&Pose> = poses.iter().filter(|p| p.flags.reversing).collect();
    assert!(reversing.len() > 1_800, "{}", reversing.len());
    assert!(
        reversing
            .iter()
            .all(|p| p.speed_mps <= 0.0 && !p.flags.reversing_inferred)
    );
    // No GPS course used while reversing (its course points backwards).
    let t_rev = (31.5..55.0, UpdateKind::AbsoluteHeading);
    let bad = poses
        .iter()
        .flat_map(|p| &p.updates)
        .filter(|u| u.kind == t_rev.1 && t_rev.0.contains(&(u.t.as_secs_f64() - 100.0)))
        .count();
    assert_eq!(bad, 0);
    let last = poses.last().unwrap();
    let truth = drive.truth.last().unwrap();
    let err = gpsdr_fusion::geodesy::enu_offset(truth.position, last.position.unwrap()).norm_m();
    println!(
        "after reversing 40 m: position error {err:.2} m, heading error {:.2} deg",
        heading_diff_deg(last.heading_deg.unwrap(), truth.heading_deg)
    );
    assert!(err < 3.0);
    assert!(
        last.distance_m < 200.0 && last.distance_m > 120.0,
        "signed distance {}",
        last.distance_m
    );
}

#[test]
fn reversing_is_inferred_without_a_direction_signal() {
    let drive = reversing_drive(&Sensors {
        direction_signal: false,
        ..Sensors::default()
    });
    let mut c = cfg();
    c.odometer.has_direction = false;
    let poses = run(&mut Navigator::new(c), &drive);
    let inferred = poses.iter().filter(|p| p.flags.reversing_inferred).count();
    let t0 = first(&poses, |p| p.flags.reversing_inferred).unwrap();
    println!("reversing inferred from {t0:.1} s for {inferred} poses");
    // Reversing from 31 s, at 1.5 m/s from 32.5 s: the first fix after that.
    assert!((32.5..34.5).contains(&t0), "{t0}");
    assert!(inferred > 1_500, "{inferred}");
    // While inferred, the odometer's distance counts backwards.
    let backing: Vec<&Pose> = poses
        .iter()
        .filter(|p| {
            p.flags.reversing_inferred && (34.0..52.0).contains(&(p.t.as_secs_f64() - 100.0))
        })
        .collect();
    assert!(backing.len() > 1_500 && backing.iter().all(|p| p.speed_mps <= 0.0));
    // Stopped at the end: no longer reversing.
    let last = poses.last().unwrap();
    assert!(
        !last.flags.reversing && last.speed_mps == 0.0,
        "{:?}",
        last.flags
    );
}

#[test]
fn a_20deg_tilted_gyro_scale_is_learnt_within_1_percent_after_ten_turns() {
    let tilt = 20f64.to_radians().cos();
    let s = Sensors {
        gyro_sf_err: tilt - 1.0,
        ..Sensors::default()
    };
    let mut legs = vec![
        leg(10.0, 0.0, 0.0),
        ramp(5.0, 0.0, 10.0),
        leg(20.0, 10.0, 0.0),
    ];
    for i in 0..10 {
        legs.push(leg(10.0, 10.0, if i % 2 == 0 { 9.0 } else { -9.0 }));
        legs.push(leg(20.0, 10.0, 0.0));
    }
    let drive = simulate(&legs, 30.0, &s, 13);
    let last = run(&mut Navigator::new(cfg()), &drive).pop().unwrap();
    // The model's SF multiplies the reading: it must become 1 / cos(20 deg).
    let read_scale = 1.0 / last.gyro_sf;
    println!("tilted 20 deg: gyro reads {read_scale:.4} of the truth (cos 20 = {tilt:.4})");
    assert!((read_scale - tilt).abs() / tilt < 0.01);
}

#[test]
fn the_yaw_sign_monitor_flags_a_flipped_gyro() {
    // Weaving at 15 m/s (lane changes every 10 s).
    let mut legs = vec![ramp(3.0, 0.0, 15.0), leg(10.0, 15.0, 0.0)];
    for i in 0..12 {
        legs.push(leg(5.0, 15.0, if i % 2 == 0 { 3.0 } else { -3.0 }));
    }
    let drive = simulate(&legs, 0.0, &Sensors::default(), 15);
    let ok = run(&mut Navigator::new(cfg()), &drive).pop().unwrap();
    let mut flipped = cfg();
    flipped.gyro.model.sf_dps_per_unit = -1.0;
    let bad = run(&mut Navigator::new(flipped), &drive).pop().unwrap();
    assert!(!ok.flags.yaw_sign_suspect);
    assert!(bad.flags.yaw_sign_suspect);
}

/// A stored bias of 7 deg/s (a calibration file from a sensor gone bad, or edited): the
/// first heading update holds it at the 5 deg/s bound and every pose from then on says
/// so (`bias_clamped`); before the update nothing is flagged.
#[test]
fn a_stored_bias_beyond_its_bound_is_held_there_and_flagged() {
    let mut cal = warm(0.0);
    cal.gyro_bias_units = 7.0;
    let s = Sensors {
        gyro_bias_dps: 7.0,
        ..Sensors::default()
    };
    let drive = simulate(
        &[
            leg(30.0, 0.0, 0.0),
            ramp(5.0, 0.0, 15.0),
            leg(30.0, 15.0, 0.0),
        ],
        0.0,
        &s,
        4,
    );
    let poses = run(&mut Navigator::with_calibration(cfg(), cal), &drive);
    assert!(!poses[0].flags.bias_clamped);
    let first = poses
        .iter()
        .position(|p| p.flags.bias_clamped)
        .expect("the first update clamps the bias");
    assert!(poses[first..].iter().all(
        |p| // The bound is on the zero-rate output, 5 deg/s at the nominal scale.
            p.flags.bias_clamped && p.gyro_bias_dps / p.gyro_sf <= 5.0 + 1e-12
    ));
    assert!(
        poses
            .iter()
            .all(|p| p.gyro_bias_dps <= 7.0 && p.yaw_rate_dps.is_finite())
    );
}

/// Dead reckoning starts where the car is, not where it was when the starting fix was
/// valid: the fix arrives 0.7 s late (latency and a 4800 baud epoch), 8.4 m of driving
/// at 12 m/s. The first dead-reckoned pose is within 1 m of the truth (before the fix:
/// 8.4 m behind it), with either estimator (the joint filter took the lag for the
/// antenna's offset).
#[test]
fn dead_reckoning_starts_where_the_car_is_though_the_fix_arrives_late() {
    let s = Sensors {
        gps_latency_s: 0.7,
        gps_pos_sigma_m: 0.05,
        ..Sensors::default()
    };
    let drive = simulate(&[ramp(3.0, 0.0, 12.0), leg(30.0, 12.0, 0.0)], 60.0, &s, 9);
    for estimator in [
        gpsdr_fusion::Estimator::Cascade,
        gpsdr_fusion::Estimator::Joint,
    ] {
        let mut c = cfg();
        c.estimator = estimator;
        let poses = run(&mut Navigator::new(c), &drive);
        let i = poses
            .iter()
            .position(|p| p.heading_deg.is_some())
            .expect("a heading");
        let err =
            gpsdr_fusion::geodesy::enu_offset(drive.truth[i].position, poses[i].position.unwrap())
                .norm_m();
        println!("{estimator:?}: first dead-reckoned pose {err:.2} m from the truth");
        assert!(err < 1.0, "{estimator:?}: {err:.2} m");
    }
}
