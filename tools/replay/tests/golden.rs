//! Golden replays: the simulated scenarios and the real RAV4 minute, pose for pose.
//!
//! Each case first asserts physical bounds on its accuracy (written here, so a rewrite
//! of the golden files cannot move them), then compares its whole pose output with
//! `tests/data/golden/NAME.csv` (see golden_support for the file and the rewrite:
//! `GPSDR_BLESS=1 GPSDR_BLESS_REASON="why" cargo nextest run -p gpsdr-replay --test golden`).
//! Simulated inputs are generated here; their SHA-256 is pinned in the golden file,
//! so a simulator change shows up as an input change, not as a pose change.
#![allow(clippy::disallowed_macros)]

mod golden_support;
mod simulated;

use std::path::Path;

use golden_support::{Outcome, changes_file, check_or_bless, golden_dir, run, sha256_hex};
use gpsdr_fusion::Estimator;
use gpsdr_replay::{Outage, ReplayOptions};
use simulated::simulate;

/// Bounds on one GPS-less window: end error (% of distance, and m), heading max (deg).
/// Set from docs/ACCURACY.md: the p68 marks where the core meets them
/// (turn 2.5 %, city tunnels 2 %), about the measured p68 where it does not (straight,
/// garage, highway), with the heading a little above this seed's.
struct Bound {
    kind: &'static str,
    end_pct: f64,
    end_m: f64,
    heading_max_deg: f64,
}

fn check_bounds(name: &str, o: &Outcome, bounds: &[Bound], windows_expected: usize) {
    for l in golden_support::accuracy_lines(o) {
        println!("{name}: {l}");
    }
    assert_eq!(
        o.windows.len(),
        windows_expected,
        "{name}: GPS-less windows evaluated"
    );
    for (kind, r) in &o.windows {
        let b = bounds
            .iter()
            .find(|b| b.kind == kind)
            .unwrap_or_else(|| panic!("{name}: no bound for a {kind} window"));
        assert!(
            r.end_error_pct <= b.end_pct && r.end_error_m <= b.end_m,
            "{name}: {kind} {:.0}-{:.0} s ends {:.2} m ({:.2} %), bound {} m / {} %",
            r.start_s,
            r.end_s,
            r.end_error_m,
            r.end_error_pct,
            b.end_m,
            b.end_pct
        );
        let h = r.heading_max_deg.expect("heading is evaluated");
        assert!(
            h <= b.heading_max_deg,
            "{name}: {kind} heading error up to {h:.2} deg, bound {}",
            b.heading_max_deg
        );
    }
}

/// The case with each estimator: the cascade's golden file is `NAME.csv`, the joint
/// filter's (issue 25) `NAME-joint.csv`, both under the same physical bounds.
fn case(name: &str, dir: &Path, opts: ReplayOptions, bounds: &[Bound], windows: usize) {
    case_with(name, dir, opts, [bounds, bounds], windows);
}

/// [`case`] with the bounds per estimator, `[cascade, joint]`.
fn case_with(name: &str, dir: &Path, opts: ReplayOptions, bounds: [&[Bound]; 2], windows: usize) {
    let estimators = [(Estimator::Cascade, ""), (Estimator::Joint, "-joint")];
    for ((estimator, suffix), bounds) in estimators.into_iter().zip(bounds) {
        let name = format!("{name}{suffix}");
        let opts = ReplayOptions {
            estimator,
            ..opts.clone()
        };
        let o = run(dir, &opts);
        check_bounds(&name, &o, bounds, windows);
        check_or_bless(&name, &o);
    }
}

fn sim_case(
    name: &str,
    scenario: &str,
    excerpt: Option<(f64, f64)>,
    outages: Option<Vec<Outage>>,
    bounds: &[Bound],
    windows: usize,
) {
    let dir = simulate("golden", scenario, 1000, excerpt, false);
    let opts = ReplayOptions {
        outages,
        ..ReplayOptions::default()
    };
    case(name, &dir, opts, bounds, windows);
}

const fn bound(kind: &'static str, end_pct: f64, end_m: f64, heading_max_deg: f64) -> Bound {
    Bound {
        kind,
        end_pct,
        end_m,
        heading_max_deg,
    }
}

#[test]
fn rav4_minute_with_gps_cut_from_20_to_50_s() {
    let dir = gpsdr_test_support::data("rav4/drive");
    let opts = ReplayOptions {
        outages: Some(vec![Outage {
            start_s: 20.0,
            end_s: 50.0,
        }]),
        ..ReplayOptions::default()
    };
    case(
        "rav4-outage-20-50",
        &dir,
        opts,
        &[bound("outage", 2.0, 10.0, 3.0)],
        1,
    );
}

#[test]
fn sim_straight_seed_1000() {
    sim_case(
        "sim-straight-1000",
        "straight",
        Some((1450.0, 460.0)),
        None,
        &[bound("outage", 2.0, 150.0, 4.0)],
        1,
    );
}

#[test]
fn sim_turn_seed_1000() {
    sim_case(
        "sim-turn-1000",
        "turn",
        Some((850.0, 460.0)),
        None,
        &[bound("outage", 2.5, 80.0, 4.0)],
        1,
    );
}

#[test]
fn sim_city_seed_1000() {
    sim_case(
        "sim-city-1000",
        "city",
        None,
        None,
        &[bound("tunnel", 2.0, 8.0, 1.0)],
        3,
    );
}

#[test]
fn sim_garage_seed_1000() {
    sim_case(
        "sim-garage-1000",
        "garage",
        None,
        None,
        // Heading max 35.2 deg since the noise learning (issue 24; 29.6 before): over
        // seeds 1000..1009 its p68 fell 12.8 -> 12.1 deg and its p95 rose 32.0 -> 34.7,
        // in both modes (docs/ACCURACY.md). The joint filter's is 28.2 deg on this seed
        // since dead reckoning starts where the car is (43.7 before: the start's lag
        // taken for the antenna's offset, fusion/tests/startup.rs).
        &[bound("underground", 3.5, 45.0, 40.0)],
        1,
    );
}

#[test]
fn sim_highway_seed_1000_10_km_cut() {
    // The excerpt starts 150 s before the 10 km cut at 1500 s.
    sim_case(
        "sim-highway-1000",
        "highway",
        Some((1350.0, 500.0)),
        Some(vec![Outage {
            start_s: 150.0,
            end_s: 453.0,
        }]),
        &[bound("outage", 3.5, 350.0, 4.0)],
        1,
    );
}

#[test]
fn sim_demo_seed_1000() {
    sim_case(
        "sim-demo-1000",
        "demo",
        None,
        None,
        &[bound("tunnel", 1.5, 10.0, 1.0)],
        1,
    );
}

/// Every golden file's SHA-256 is listed in GOLDEN-CHANGES.md (with its reason).
#[test]
fn every_golden_file_is_listed_in_golden_changes() {
    if std::env::var("GPSDR_BLESS").is_ok_and(|v| v == "1") {
        println!(
            "GPSDR_BLESS=1: the files are being rewritten beside this test; run the tests again"
        );
        return;
    }
    let changes = std::fs::read_to_string(changes_file()).expect("tests/data/GOLDEN-CHANGES.md");
    let mut n = 0;
    for e in std::fs::read_dir(golden_dir()).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_none_or(|x| x != "csv") {
            continue;
        }
        n += 1;
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        let want = format!(
            "## {name} sha256={}",
            sha256_hex(&std::fs::read(&p).unwrap())
        );
        assert!(
            changes.lines().any(|l| l == want),
            "{name}: its SHA-256 is not in GOLDEN-CHANGES.md (edited by hand, or rewritten \
             without GPSDR_BLESS); expected the line {want:?}"
        );
    }
    assert_eq!(n, 14, "golden files in {}", golden_dir().display());
}
