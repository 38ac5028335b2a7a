//! The fixed-interval smoother (`--smooth`) on the real RAV4 minute: a GPS cut with
//! fixes on both sides is smoothed from both ends.
//!
//! The mark (issue 25): the largest error inside the cut at most a third of the causal
//! end error, or within the two-sided budget where that is larger. The budget: a
//! smoother can be no better than its anchors, the position at the cut's two ends (the
//! fixes' own error against the truth: on this drive the u-blox is 3 to 4 m off the
//! truth throughout, so the causal error with GPS is that); inside, a heading error's
//! drift is linear in distance and the two ends remove it, a bias's is quadratic and
//! what the chord between the ends leaves of it peaks at a quarter of its end value.
//! So: the larger anchor error plus a quarter of the causal end error.
#![allow(clippy::disallowed_macros)]

use gpsdr_fusion::{Estimator, Pose};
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
