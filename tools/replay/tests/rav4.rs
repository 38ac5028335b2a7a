//! The real RAV4 minute (comma2k19, tests/data/rav4/drive) through replay.
#![allow(clippy::disallowed_macros)]

use gpsdr_fusion::{AidingMode, Estimator, Pose};
use gpsdr_replay::eval::{Collector, Truth, outage_report};
use gpsdr_replay::smooth::replay_smoothed;
use gpsdr_replay::{Outage, ReplayError, ReplayOptions, replay};
use std::path::PathBuf;

fn drive() -> PathBuf {
    gpsdr_test_support::data("rav4/drive")
}

fn truth() -> Truth {
    let folder = gpsdr_decode::drive_folder::DriveFolder::open(drive()).unwrap();
    Truth::new(folder.truth().unwrap().unwrap())
}

#[test]
fn replay_is_deterministic_and_decodes_the_whole_minute() {
    let run = || {
        let mut poses: Vec<Pose> = Vec::new();
        let s = replay(&drive(), &ReplayOptions::default(), |p| {
            poses.push(p.clone())
        })
        .unwrap();
        (poses, s)
    };
    let (a, sa) = run();
    let (b, _) = run();
    assert_eq!(a, b, "two replays differ");
    println!(
        "{} poses, yaw LSB {} deg/s, adapter {:?}",
        sa.poses, sa.yaw_lsb_dps, sa.adapter
    );
    assert_eq!(sa.poses, 4_974, "one pose per 0x024 frame");
    assert!((sa.yaw_lsb_dps - 0.244).abs() < 1e-9);
    assert_eq!(sa.adapter.gps, 60);
    let last = a.last().unwrap();
    assert!(
        !last.flags.yaw_sign_suspect,
        "the Toyota mapping's yaw sign must agree with GPS"
    );
    // The bias is found while driving straight with GPS (the car never stops).
    println!(
        "bias {:.3} deg/s (the data's offset is about -0.40), init {:?}",
        last.gyro_bias_dps, last.init
    );
    assert!(
        (last.gyro_bias_dps + 0.40).abs() < 0.1,
        "{}",
        last.gyro_bias_dps
    );
}

#[test]
fn thirty_second_outages_stay_within_2_percent_and_beat_naive_dr() {
    let truth = truth();
    for start in [20.0, 25.0, 29.0] {
        let o = Outage {
            start_s: start,
            end_s: start + 30.0,
        };
        let mut reports = Vec::new();
        for naive in [false, true] {
            let opts = ReplayOptions {
                mode: AidingMode::MotionAided,
                outages: Some(vec![o]),
                naive,
                ..ReplayOptions::default()
            };
            let mut c = Collector::new(&truth);
            let s = replay(&drive(), &opts, |p| c.push(p)).unwrap();
            reports.push(outage_report(&c.samples, &truth, o, s.t0).unwrap());
        }
        let (aided, naive) = (&reports[0], &reports[1]);
        println!(
            "outage {start}..{} s ({:.0} m): motion-aided end error {:.2} m ({:.2} %), naive DR {:.2} m ({:.2} %)",
            start + 30.0,
            aided.distance_m,
            aided.end_error_m,
            aided.end_error_pct,
            naive.end_error_m,
            naive.end_error_pct
        );
        assert!(aided.end_error_pct <= 2.0, "{aided:?}");
        assert!(
            aided.end_error_m <= 0.5 * naive.end_error_m,
            "aided {aided:?} naive {naive:?}"
        );
    }
}

#[test]
fn the_yaw_sign_monitor_agrees_with_the_toyota_mapping_and_catches_a_flipped_one() {
    // The same drive through a mapping with the yaw sign flipped.
    let dir = std::env::temp_dir().join(format!("gpsdr-rav4-flipped-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(drive().join("mapping.toml")).unwrap();
    let dbc = drive()
        .join("../../dbc/toyota_2017_base.dbc")
        .canonicalize()
        .unwrap();
    let flipped = text.replace("sign = \"ccw\"", "sign = \"cw\"").replace(
        "dbc = \"../../dbc/toyota_2017_base.dbc\"",
        &format!("dbc = \"{}\"", dbc.display()),
    );
    assert_ne!(flipped, text);
    let mapping = dir.join("mapping.toml");
    std::fs::write(&mapping, flipped).unwrap();
    let suspect = |m: Option<PathBuf>| {
        let mut last = false;
        replay(
            &drive(),
            &ReplayOptions {
                mapping: m,
                ..ReplayOptions::default()
            },
            |p| last = p.flags.yaw_sign_suspect,
        )
        .unwrap();
        last
    };
    let (right, wrong) = (suspect(None), suspect(Some(mapping)));
    std::fs::remove_dir_all(&dir).unwrap();
    println!("yaw sign suspect: committed mapping {right}, flipped mapping {wrong}");
    assert!(!right);
    assert!(wrong, "the monitor must see a flipped sign on this minute");
}

/// The fixed-interval smoother (`--smooth`): a GPS cut with fixes on both sides is
/// smoothed from both ends.
///
/// The mark (issue 25): the largest error inside the cut at most a third of the causal
/// end error, or within the two-sided budget where that is larger. The budget: a
/// smoother can be no better than its anchors, the position at the cut's two ends (the
/// fixes' own error against the truth: on this drive the u-blox is 2 to 4 m off the
/// truth throughout, so the causal error with GPS is that); inside, a heading error's
/// drift is linear in distance and the two ends remove it, a bias's is quadratic and
/// what the chord between the ends leaves of it peaks at a quarter of its end value.
/// So: the larger anchor error plus a quarter of the causal end error.
#[test]
fn the_rav4_cut_smoothed_stays_within_its_two_sided_budget() {
    let truth = truth();
    let o = Outage {
        start_s: 20.0,
        end_s: 50.0,
    };
    let opts = ReplayOptions {
        outages: Some(vec![o]),
        estimator: Estimator::Joint,
        ..ReplayOptions::default()
    };
    let mut causal = Collector::new(&truth);
    let s = replay(&drive(), &opts, |p| causal.push(p)).unwrap();
    let mut smoothed = Collector::new(&truth);
    let mut n = 0;
    let (ss, stats) = replay_smoothed(&drive(), &opts, |p| {
        smoothed.push(p);
        n += 1;
    })
    .unwrap();
    assert_eq!(n, s.poses, "one smoothed pose per causal pose");
    assert_eq!(ss.poses, s.poses);
    let c = outage_report(&causal.samples, &truth, o, s.t0).unwrap();
    let m = outage_report(&smoothed.samples, &truth, o, s.t0).unwrap();
    // The anchors: the causal error at the cut's start (with GPS until then) and 5 s
    // after its end (GPS back).
    let t0 = s.t0.as_secs_f64();
    let error_at = |t: f64| {
        causal
            .samples
            .iter()
            .find(|x| x.t_s - t0 >= t)
            .map(|x| x.h_err_m)
            .unwrap()
    };
    let anchors = error_at(o.start_s).max(error_at(o.end_s + 5.0));
    let budget = anchors + c.end_error_m / 4.0;
    println!(
        "cut {:.0} m: causal end {:.2} m, max {:.2} m; smoothed end {:.2} m, max {:.2} m; anchors {anchors:.2} m, budget {budget:.2} m; {stats:?}",
        c.distance_m, c.end_error_m, c.max_error_m, m.end_error_m, m.max_error_m
    );
    assert!(
        m.max_error_m <= (c.end_error_m / 3.0).max(budget),
        "smoothed max {m:?} causal {c:?}"
    );
}

#[test]
fn smoothing_the_naive_reference_is_a_clear_error() {
    let opts = ReplayOptions {
        naive: true,
        ..ReplayOptions::default()
    };
    let e = replay_smoothed(&drive(), &opts, |_: &Pose| {}).unwrap_err();
    assert!(matches!(e, ReplayError::SmoothingNeedsJoint), "{e}");
}
