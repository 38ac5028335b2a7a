//! The cascade's behaviour on synthetic drives: each test states its noise and
//! quantisation, and asserts on the estimates against the known truth.
#![allow(clippy::disallowed_macros)] // tests print their figures

mod synthetic;

use gpsdr_fusion::{AidingMode, NavConfig, Navigator, OdometerKind};
use synthetic::{Sensors, leg, ramp, run, simulate, straight};

const PULSES: OdometerKind = OdometerKind::Pulses {
    metres_per_pulse: 0.4203,
};

fn nav(lsb_dps: f64) -> Navigator {
    Navigator::new(NavConfig::can_yaw_rate(lsb_dps, PULSES))
}

#[test]
fn bias_within_0_01_dps_after_60s_standstill() {
    // White noise 0.1 deg/s rms at 100 Hz, quantised to 0.01 deg/s, unknown 0.5 deg/s bias.
    let s = Sensors {
        gyro_bias_dps: 0.5,
        gps: false,
        ..Sensors::default()
    };
    let drive = simulate(&[leg(63.0, 0.0, 0.0)], 0.0, &s, 1);
    let mut n = nav(0.01);
    let poses = run(&mut n, &drive);
    // 60 s of standstill after the 3 s bootstrap.
    let last = poses.last().unwrap();
    let err = last.gyro_bias_dps - 0.5;
    println!(
        "bias after 60 s stop: {:.5} deg/s (error {err:+.5}, sigma {:.5})",
        last.gyro_bias_dps, last.gyro_bias_sigma_dps
    );
    assert!(err.abs() < 0.01, "bias error {err}");
    assert_eq!(last.motion_class, gpsdr_fusion::MotionClass::Stop);
}

/// With a 0.244 deg/s LSB the quantiser is dithered by the 0.1 deg/s noise (sigma =
/// 0.41 LSB). The mean of a dithered quantiser is off the true value by at most
/// about (LSB / pi) exp(-2 pi^2 sigma^2 / LSB^2) = 0.0029 deg/s (first Fourier term,
/// e.g. Widrow & Kollar, "Quantization Noise", ch. 5); the white part (sigma 0.12 deg/s
/// per sample, 6000 samples) adds 0.0016 deg/s at 1 sigma. Bound asserted: 0.01.
#[test]
fn bias_with_toyota_quantisation_within_the_derived_bound() {
    for (seed, bias) in [(2, 0.5), (3, 0.55), (4, 0.61), (5, -0.42)] {
        let s = Sensors {
            gyro_bias_dps: bias,
            gyro_lsb_dps: 0.244,
            gps: false,
            ..Sensors::default()
        };
        let drive = simulate(&[leg(63.0, 0.0, 0.0)], 0.0, &s, seed);
        let mut n = nav(0.244);
        let last = run(&mut n, &drive).pop().unwrap();
        let err = last.gyro_bias_dps - bias;
        println!(
            "0.244 LSB, bias {bias}: estimate {:.5} (error {err:+.5})",
            last.gyro_bias_dps
        );
        assert!(err.abs() < 0.01, "bias {bias}: error {err}");
    }
}

fn turns_drive(n_turns: usize, seed: u64) -> (synthetic::Drive, Sensors) {
    // 36 km/h; a 10 s stop first, 20 s straight, then 90 deg turns at 9 deg/s,
    // alternating left and right, 20 s straight between them.
    let s = Sensors {
        gyro_bias_dps: 0.2,
        gyro_sf_err: 0.0,
        ..Sensors::default()
    };
    let mut legs = vec![
        leg(10.0, 0.0, 0.0),
        ramp(5.0, 0.0, 10.0),
        leg(20.0, 10.0, 0.0),
    ];
    for i in 0..n_turns {
        let dir = if i % 2 == 0 { 1.0 } else { -1.0 };
        legs.push(leg(10.0, 10.0, 9.0 * dir));
        legs.push(leg(20.0, 10.0, 0.0));
    }
    (simulate(&legs, 30.0, &s, seed), s)
}

#[test]
fn ten_turns_take_a_1_percent_scale_error_to_0_3_percent() {
    let (drive, _) = turns_drive(10, 7);
    let mut cfg = NavConfig::can_yaw_rate(0.01, PULSES);
    // The gyro really reads 1 % low against the filter's nominal model: start the
    // model 1 % high instead, equivalent and simpler to state.
    cfg.gyro.model.sf_dps_per_unit = 1.01;
    let mut n = Navigator::new(cfg);
    let poses = run(&mut n, &drive);
    let sf_err = |i: usize| poses[i].gyro_sf - 1.0;
    let before_first = sf_err(34 * 100);
    let after_first = sf_err(66 * 100);
    let end = sf_err(poses.len() - 1);
    println!(
        "scale-factor error: start {before_first:+.5}, after one turn {after_first:+.5}, after ten {end:+.5}"
    );
    assert!((before_first - 0.01).abs() < 0.001, "{before_first}");
    assert!(
        after_first.abs() < 0.7 * before_first.abs(),
        "one turn must cut the error by 30 %: {after_first}"
    );
    assert!(end.abs() <= 0.003, "after ten turns: {end}");
}

#[test]
fn odometer_scale_2_percent_learnt_within_0_2_percent_in_5_minutes() {
    // True 0.4203 x 1.02 m/pulse; the filter starts from the nominal 0.4203.
    let s = Sensors {
        metres_per_pulse: 0.4203 * 1.02,
        ..Sensors::default()
    };
    let legs = straight(
        5.0,
        &[(10.0, 15.0, 90.0), (20.0, 25.0, 100.0), (20.0, 12.0, 60.0)],
    );
    let drive = simulate(&legs, 80.0, &s, 11);
    let mut n = nav(0.01);
    let last = run(&mut n, &drive).pop().unwrap();
    let err_rel = last.odo_scale / (0.4203 * 1.02) - 1.0;
    println!(
        "odometer scale after 5 min: {:.5} m/pulse (error {:+.3} %)",
        last.odo_scale,
        err_rel * 100.0
    );
    assert!(err_rel.abs() < 0.002, "{err_rel}");
}

#[test]
fn in_an_outage_motion_aided_keeps_learning_the_bias_and_conventional_does_not() {
    // Bias 0.3 deg/s, learnt with GPS; GPS is cut from 60 s on; at 70 s the bias steps
    // to 0.35 deg/s (a temperature change). The car drives straight and stops twice for
    // 20 s (ending at 85 s and 175 s).
    let s = Sensors {
        gyro_bias_dps: 0.3,
        gyro_bias_step: Some((70.0, 0.35)),
        outages: vec![(60.0, 1e9)],
        ..Sensors::default()
    };
    let legs = straight(
        5.0,
        &[
            (5.0, 15.0, 50.0),
            (5.0, 0.0, 20.0),
            (5.0, 15.0, 60.0),
            (5.0, 0.0, 20.0),
            (5.0, 15.0, 60.0),
        ],
    );
    let drive = simulate(&legs, 45.0, &s, 13);
    let mut out = Vec::new();
    for mode in [AidingMode::MotionAided, AidingMode::Conventional] {
        let mut cfg = NavConfig::can_yaw_rate(0.01, PULSES);
        cfg.mode = mode;
        let poses = run(&mut Navigator::new(cfg), &drive);
        let at_cut = &poses[60 * 100 - 1];
        let after_stops = &poses[175 * 100 - 1];
        let end = poses.last().unwrap();
        let t_end = drive.truth.last().unwrap();
        let heading_err =
            gpsdr_fusion::units::heading_diff_deg(end.heading_deg.unwrap(), t_end.heading_deg);
        println!(
            "{}: bias at the cut {:.4} (sigma {:.4}); after the second stop {:.4} (sigma {:.4}); heading error at the end {heading_err:+.3} deg",
            mode.name(),
            at_cut.gyro_bias_dps,
            at_cut.gyro_bias_sigma_dps,
            after_stops.gyro_bias_dps,
            after_stops.gyro_bias_sigma_dps,
        );
        out.push((
            at_cut.gyro_bias_sigma_dps,
            after_stops.gyro_bias_dps,
            after_stops.gyro_bias_sigma_dps,
            heading_err,
        ));
    }
    let (aided, conv) = (out[0], out[1]);
    // Motion-aided: the stops in the outage find the new bias (a 0.05 deg/s step is
    // eight of the filter's own sigmas at the cut: it moves most of the way in 40 s).
    assert!(
        aided.1 - 0.3 > 0.03 && (aided.1 - 0.35).abs() < 0.02,
        "aided bias {aided:?}"
    );
    assert!(aided.2 < aided.0, "aided sigma did not shrink: {aided:?}");
    // Conventional: nothing corrects the gyro without GPS; it keeps the old bias.
    assert!((conv.1 - 0.3).abs() < 0.01, "conventional bias {conv:?}");
    assert!(
        conv.2 > conv.0,
        "conventional sigma shrank without GPS: {conv:?}"
    );
    assert!(
        aided.3.abs() < conv.3.abs(),
        "aided heading error {} vs conventional {}",
        aided.3,
        conv.3
    );
}

/// Property: whatever sequence of predictions and updates, with whatever (finite)
/// inputs, the covariances stay symmetric and positive semi-definite.
#[test]
fn covariances_stay_symmetric_positive_semi_definite() {
    use gpsdr_fusion::heading_filter::{HeadingFilter, HeadingNoise};
    use gpsdr_fusion::position_filter::PositionFilter;
    use gpsdr_fusion::velocity_filter::VelocityFilter;
    let noise = NavConfig::can_yaw_rate(0.244, PULSES).heading_noise;
    let mut rng = synthetic::Noise::new(99);
    for case in 0..200 {
        let mut h = HeadingFilter::new(
            rng.uniform() * 180.0,
            rng.uniform() * 0.05,
            rng.uniform() * 2.0,
            HeadingNoise { ..noise },
        );
        let mut p = PositionFilter::new(rng.uniform() * 50.0, 0.01);
        let mut v = VelocityFilter::new(0.01, 1e-5);
        let mut c = gpsdr_fusion::error_coupling::ErrorCoupling::default();
        for _ in 0..300 {
            let dt = 0.01 + rng.uniform() * 2.0;
            match (rng.uniform() * 5.0) as u32 {
                0 => h.predict(dt, rng.gauss(50.0), 1.0 + rng.gauss(0.02)),
                1 => {
                    let _ = h.update_zero_rate(
                        rng.gauss(1.0),
                        dt,
                        1.0,
                        (
                            rng.uniform() < 0.5,
                            gpsdr_fusion::heading_filter::StopRateVar::Configured,
                        ),
                        rng.uniform() * 30.0,
                    );
                }
                2 => {
                    let _ = h.update_turn(
                        rng.gauss(90.0),
                        rng.gauss(90.0),
                        0.1 + rng.uniform(),
                        dt,
                        1.0,
                        None,
                    );
                }
                3 => {
                    let _ =
                        h.update_absolute(rng.gauss(5.0), 0.05 + rng.uniform() * 3.0, Some(10.8));
                }
                _ => {
                    let (d, hd) = (rng.gauss(30.0), rng.uniform() * 360.0);
                    c.dr_step(
                        &mut p,
                        &mut h,
                        &mut v,
                        d,
                        hd,
                        0.4203 * (1.0 + rng.gauss(0.02)),
                    );
                    if rng.uniform() < 0.3 {
                        p.update(
                            gpsdr_fusion::Enu::new(rng.gauss(10.0), rng.gauss(10.0)),
                            0.5 + rng.uniform() * 10.0,
                        );
                    }
                    v.predict(dt);
                    v.update(
                        rng.gauss(20.0),
                        rng.gauss(20.0),
                        rng.uniform() * 60.0,
                        0.05 + rng.uniform(),
                        None,
                    );
                }
            }
            let m = h.p;
            assert!(
                (m - m.transpose()).abs().max() <= 1e-12 * m.abs().max().max(1.0),
                "case {case}: asymmetric {m}"
            );
            let eig = m.symmetric_eigen().eigenvalues;
            assert!(
                eig.min() >= -1e-9 * eig.max().abs().max(1.0),
                "case {case}: heading P not PSD {eig}"
            );
            let e2 = p.p.symmetric_eigen().eigenvalues;
            assert!(
                e2.min() >= -1e-9 * e2.max().abs().max(1.0),
                "case {case}: position P not PSD {e2}"
            );
            assert!(v.p >= 0.0, "case {case}: velocity P negative");
        }
    }
}

/// A window closed by a fix ends at the fix's time of validity, but is closed when the
/// fix arrives (here 0.7 s later, as from a 4800 baud NMEA receiver). Its class must be
/// decided on the same interval as its measurement: classified from the samples
/// received since the last close, the window after each corner looked straight while
/// its interval still held the corner's end, and the zero-rate update took degrees of
/// turning for gyro error (NIS in the hundreds; docs/fusion.md, "Windows and time").
#[test]
fn a_late_fix_never_makes_a_corners_end_a_zero_rate_update() {
    let mut legs = vec![ramp(5.0, 0.0, 7.0), leg(20.0, 7.0, 0.0)];
    for i in 0..8 {
        // 90 deg corners ending half-way between two fixes.
        let turn = if i % 2 == 0 { 20.0 } else { -20.0 };
        legs.push(leg(4.5, 7.0, turn));
        legs.push(leg(12.0, 7.0, 0.0));
    }
    let s = Sensors {
        gyro_bias_dps: 0.2,
        gps_latency_s: 0.7,
        ..Sensors::default()
    };
    let drive = simulate(&legs, 30.0, &s, 7);
    let poses = run(&mut nav(0.01), &drive);
    let straight: Vec<f64> = poses
        .iter()
        .flat_map(|p| p.updates.iter())
        .filter(|u| u.kind == gpsdr_fusion::pose::UpdateKind::ZeroRateStraight)
        .map(|u| u.innovation.nis)
        .collect();
    let worst = straight.iter().fold(0.0f64, |a, &b| a.max(b));
    let last = poses.last().unwrap();
    println!(
        "{} straight updates, largest NIS {worst:.1}; bias {:.4} deg/s (true 0.2)",
        straight.len(),
        last.gyro_bias_dps
    );
    assert!(straight.len() > 50, "{}", straight.len());
    assert!(worst < 15.0, "a straight window held a turn: NIS {worst}");
    assert!(
        (last.gyro_bias_dps - 0.2).abs() < 0.01,
        "{}",
        last.gyro_bias_dps
    );
}
