//! The real RAV4 minute: does the rear wheels' differential yaw rate agree with the
//! gyro? The figures of docs/ACCURACY.md ("The rear wheels as a yaw reference"),
//! asserted so they cannot drift silently.
#![allow(clippy::disallowed_macros)]

use gpsdr_replay::wheel_yaw_check::{WheelYawAgreement, measure};
use std::path::PathBuf;

fn drive() -> PathBuf {
    gpsdr_test_support::data("rav4/drive")
}

/// The nominal rear track the figures are computed with, m.
const TRACK_M: f64 = 1.6;

fn at(window_s: f64) -> WheelYawAgreement {
    let a = measure(&drive(), TRACK_M, window_s).unwrap();
    println!("{a:#?}");
    a
}

fn within(what: &str, x: f64, lo: f64, hi: f64) {
    assert!(
        (lo..=hi).contains(&x),
        "{what} = {x}, expected {lo} to {hi}"
    );
}

#[test]
fn rear_wheel_yaw_agrees_with_the_gyro_in_shape_with_an_offset_proportional_to_speed() {
    let a1 = at(1.0);
    let a2 = at(2.0);
    let a4 = at(4.0);
    // The offset: a left/right rolling-radius mismatch of -0.040 %, the same at every
    // window length and against either reference (-0.24 deg/s at the minute's 16.8 m/s).
    for a in [&a1, &a2, &a4] {
        within(
            "mismatch vs gyro, deg/s per m/s",
            a.vs_gyro.mismatch_dps_per_mps,
            -0.0155,
            -0.0130,
        );
        within(
            "mismatch vs truth, deg/s per m/s",
            a.vs_truth.mismatch_dps_per_mps,
            -0.0155,
            -0.0130,
        );
        within("radius mismatch", a.radius_mismatch_rel, -0.00044, -0.00036);
        within("gyro bias, deg/s", a.gyro_bias_dps, -0.42, -0.39);
    }
    // Shape: over 1 s windows the wheels follow the gyro with a scale of 1 (the nominal
    // 1.6 m track) and correlate at 0.86; the residual falls as a white noise would.
    within("scale vs gyro, 1 s", a1.vs_gyro.scale, 0.95, 1.07);
    within(
        "correlation vs gyro, 1 s",
        a1.vs_gyro.correlation,
        0.82,
        0.90,
    );
    within(
        "residual vs gyro, 1 s",
        a1.vs_gyro.residual_rms_dps,
        0.085,
        0.11,
    );
    within(
        "residual vs gyro, 2 s",
        a2.vs_gyro.residual_rms_dps,
        0.063,
        0.085,
    );
    within(
        "residual vs gyro, 4 s",
        a4.vs_gyro.residual_rms_dps,
        0.045,
        0.064,
    );
    within(
        "residual vs truth, 1 s",
        a1.vs_truth.residual_rms_dps,
        0.11,
        0.145,
    );
    within("residual, turning windows, 1 s", a1.turning.0, 0.09, 0.16);
    within("residual, straight windows, 1 s", a1.straight.0, 0.08, 0.11);
    assert_eq!((a1.turning.1, a1.straight.1), (5, 54));
    // Quantisation: 0.01 km/h over 1.6 m is 0.0995 deg/s, far under the frames' own
    // noise (1.4 deg/s: the ABS speeds jitter by 14 quanta from frame to frame).
    within("quantum, deg/s", a1.quantum_dps, 0.0990, 0.1000);
    within("frame noise, deg/s", a1.frame_sd_dps, 1.3, 1.5);
}

/// The existing opt-in witness (`ReplayOptions::track_m`: a window is straight only if
/// the wheels also say under the straight threshold, 0.2 deg/s since decision 10 of
/// docs/fusion.md), uncorrected for the offset: it takes 43 to 48 % of the poses out of
/// straight (0.75 to 0.78 without it, 0.29 to 0.32 with it; with the old 0.5 deg/s it
/// was 5 %) and still changes the 30 s outages' end errors by at most 0.03 m.
#[test]
fn the_uncorrected_witness_neither_helps_nor_hurts_the_rav4_outages() {
    use gpsdr_fusion::{AidingMode, MotionClass};
    use gpsdr_replay::eval::{Collector, Truth, outage_report};
    use gpsdr_replay::{Outage, ReplayOptions, replay};
    let folder = gpsdr_decode::drive_folder::DriveFolder::open(drive()).unwrap();
    let truth = Truth::new(folder.truth().unwrap().unwrap());
    for start in [20.0, 25.0, 29.0] {
        let o = Outage {
            start_s: start,
            end_s: start + 30.0,
        };
        let mut results = Vec::new();
        for track in [None, Some(TRACK_M)] {
            let opts = ReplayOptions {
                mode: AidingMode::MotionAided,
                outages: Some(vec![o]),
                track_m: track,
                ..ReplayOptions::default()
            };
            let mut c = Collector::new(&truth);
            let mut straight = 0;
            let mut n = 0;
            let s = replay(&drive(), &opts, |p| {
                c.push(p);
                n += 1;
                straight += usize::from(p.motion_class == MotionClass::Straight);
            })
            .unwrap();
            let r = outage_report(&c.samples, &truth, o, s.t0).unwrap();
            let share = straight as f64 / n as f64;
            println!(
                "{start} track {track:?}: end {:.2} m ({:.2} %), straight share {share:.2}",
                r.end_error_m, r.end_error_pct
            );
            results.push((r.end_error_m, share));
        }
        let (off, on) = (results[0], results[1]);
        assert!((on.0 - off.0).abs() < 0.1, "{off:?} {on:?}");
        within("straight share without the wheels", off.1, 0.70, 0.82);
        within("straight share with them", on.1, off.1 - 0.5, off.1 - 0.4);
    }
}
