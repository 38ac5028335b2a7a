//! `gpsdr eval` end to end: a drive whose truth is the motion-aided estimate itself has
//! zero error; a truth shifted by a known offset gives that error; `--report` writes
//! the page and its plots.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use gpsdr_fusion::geodesy::meridian_radius_m;
use gpsdr_fusion::{AidingMode, Pose};
use gpsdr_replay::{Outage, ReplayOptions, replay};

const OUTAGE: &str = "30:60";

fn base(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("gpsdr-cli-eval-{name}-{}", std::process::id()))
}

fn gpsdr(args: &[&str], dirs: &[&Path]) -> std::process::Output {
    let out = Command::new(env!("CARGO_BIN_EXE_gpsdr"))
        .args(args)
        .args(dirs)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "gpsdr {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn simulate(dir: &Path) {
    gpsdr(
        &[
            "sim",
            "--scenario",
            "demo",
            "--seed",
            "7",
            "--duration",
            "80",
            "--out",
        ],
        &[dir],
    );
}

fn eval_json(dir: &Path) -> serde_json::Value {
    let out = gpsdr(&["eval", "--outage", OUTAGE, "--json"], &[dir]);
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Rewrite truth.csv from the motion-aided poses, shifted `north_m` north and turned
/// `heading_deg` clockwise.
fn truth_from_estimate(dir: &Path, north_m: f64, heading_deg: f64) {
    let opts = ReplayOptions {
        mode: AidingMode::MotionAided,
        outages: Some(vec![OUTAGE.parse::<Outage>().unwrap()]),
        ..ReplayOptions::default()
    };
    let mut poses: Vec<Pose> = Vec::new();
    replay(dir, &opts, |p| poses.push(p.clone())).unwrap();
    let mut csv = String::from(
        "t_s,lat_deg,lon_deg,h_m,speed_mps,heading_deg,yaw_rate_dps,gyro_bias_dps,gyro_sf,odo_sf,reversing,in_tunnel\n",
    );
    let mut rows = 0;
    for p in &poses {
        let (Some(pos), Some(h)) = (p.position, p.heading_deg) else {
            continue;
        };
        let lat = pos.lat_deg + (north_m / meridian_radius_m(pos.lat_deg)).to_degrees();
        let _ = writeln!(
            csv,
            "{:.9},{lat:.11},{:.11},0,{},{},,,,,,",
            p.t.as_secs_f64(),
            pos.lon_deg,
            p.speed_mps,
            (h + heading_deg).rem_euclid(360.0)
        );
        rows += 1;
    }
    assert!(rows > 5_000, "only {rows} poses with a position");
    std::fs::write(dir.join("truth.csv"), csv).unwrap();
}

fn window(v: &serde_json::Value, mode: &str, field: &str) -> f64 {
    let w = &v["drives"][0]["outages"];
    assert_eq!(w.as_array().unwrap().len(), 1, "{w}");
    assert_eq!(w[0]["kind"], "outage");
    w[0][mode][field].as_f64().unwrap()
}

#[test]
fn eval_of_an_estimate_against_itself_is_zero_and_a_known_offset_is_known() {
    let dir = base("self");
    simulate(&dir);

    truth_from_estimate(&dir, 0.0, 0.0);
    let v = eval_json(&dir);
    for f in ["end_error_m", "max_error_m", "rms_error_m"] {
        let e = window(&v, "motion_aided", f);
        assert!(e < 1e-3, "{f} = {e} m against its own estimate");
    }
    assert!(window(&v, "motion_aided", "heading_max_deg") < 1e-6);
    // The other mode is a different estimate: the same truth must show it.
    assert!(window(&v, "conventional", "max_error_m") > 0.01, "{v}");

    truth_from_estimate(&dir, 25.0, 3.0);
    let v = eval_json(&dir);
    for f in ["end_error_m", "max_error_m", "rms_error_m"] {
        let e = window(&v, "motion_aided", f);
        assert!((e - 25.0).abs() < 0.01, "{f} = {e} m, expected 25 m");
    }
    let h = window(&v, "motion_aided", "heading_max_deg");
    assert!((h - 3.0).abs() < 1e-6, "heading {h} deg, expected 3");
    let pct = window(&v, "motion_aided", "end_error_pct");
    let d = window(&v, "motion_aided", "distance_m").max(200.0);
    assert!((pct - 100.0 * 25.0 / d).abs() < 0.01, "{pct} % over {d} m");
    let _ = std::fs::remove_dir_all(dir);
}

/// `gpsdr eval --report` of one simulated drive, given `times` times; returns the
/// test's folder and the report's.
fn eval_report(name: &str, times: usize) -> (PathBuf, PathBuf) {
    let b = base(name);
    let (dir, report) = (b.join("drive"), b.join("report"));
    simulate(&dir);
    let dirs = vec![dir.as_path(); times];
    gpsdr(
        &[
            "eval",
            "--outage",
            OUTAGE,
            "--report",
            report.to_str().unwrap(),
        ],
        &dirs,
    );
    (b, report)
}

#[test]
fn eval_report_writes_the_page_and_its_plots() {
    let (b, report) = eval_report("report", 1);
    let index = std::fs::read_to_string(report.join("index.html")).unwrap();
    assert!(
        index.contains("<table>") && index.contains("p68"),
        "{index}"
    );
    assert!(index.contains("end error, % of distance"));
    for plot in [
        "track",
        "track_window",
        "position_error",
        "heading_error",
        "motion_class",
        "gyro_bias",
        "gyro_scale",
        "odo_scale",
    ] {
        let name = format!("d0-{plot}.svg");
        assert!(
            index.contains(&format!("src=\"{name}\"")),
            "{plot} not on the page"
        );
        let svg = std::fs::read_to_string(report.join(&name)).unwrap();
        assert!(svg.starts_with("<svg"), "{name} is not an SVG");
        assert!(
            svg.contains("<polyline") || svg.contains("<rect"),
            "{name} draws nothing"
        );
        assert!(svg.len() > 2_000, "{name}: {} bytes", svg.len());
    }
    // The simulated truth has the calibration: the plots draw it beside the estimates.
    for plot in ["gyro_bias", "gyro_scale", "odo_scale"] {
        let svg = std::fs::read_to_string(report.join(format!("d0-{plot}.svg"))).unwrap();
        assert!(svg.contains("truth"), "{plot} has no truth line");
    }
    let _ = std::fs::remove_dir_all(b);
}

#[test]
fn eval_report_of_several_drives_plots_the_end_error_distribution() {
    // The same drive twice: two windows of kind `outage`.
    let (b, report) = eval_report("report-many", 2);
    let index = std::fs::read_to_string(report.join("index.html")).unwrap();
    assert!(
        index.contains("src=\"end_error-outage.svg\""),
        "the distribution is not on the page"
    );
    let svg = std::fs::read_to_string(report.join("end_error-outage.svg")).unwrap();
    assert!(
        svg.starts_with("<svg") && svg.contains("<polyline"),
        "{svg}"
    );
    for mode in ["motion-aided (2 windows)", "conventional (2 windows)"] {
        assert!(svg.contains(mode), "{mode} not in the legend");
    }
    let _ = std::fs::remove_dir_all(b);
}

/// The sweep's smoke (docs/ACCURACY.md has the manual 30-seed sweeps): every sensor class
/// simulated and evaluated on three seeds of the demo, all three modes in the JSON with
/// finite figures, the naive reference among them.
#[test]
fn every_sensor_class_runs_a_three_seed_smoke() {
    for class in ["hyundai", "phone", "phone100", "automotive", "paper"] {
        let work = base(&format!("smoke-{class}"));
        let out = gpsdr(
            &[
                "eval",
                "--scenario",
                "demo",
                "--seeds",
                "0..2",
                "--sensors",
                class,
                "--work",
                work.to_str().unwrap(),
                "--json",
            ],
            &[],
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        for mode in ["motion_aided", "conventional", "naive"] {
            let p = &v["end_error_pct"][mode];
            assert_eq!(p["windows"], 3, "{class} {mode}: {p}");
            let p68 = p["p68"].as_f64().unwrap();
            assert!(p68.is_finite() && p68 > 0.0, "{class} {mode}: {p}");
        }
        let _ = std::fs::remove_dir_all(&work);
    }
}

/// The paper's literal setting (`--preset paper`, issue 25) runs every mode on the paper
/// class, the SV-8000CB model in mV learning the gyro's scale near its nominal 1/16.5
/// (deg/s)/mV; an unknown preset is refused, naming it.
#[test]
fn the_paper_preset_runs_and_an_unknown_preset_is_refused_naming_it() {
    let work = base("preset");
    let out = gpsdr(
        &[
            "eval",
            "--scenario",
            "demo",
            "--seeds",
            "0..0",
            "--sensors",
            "paper",
            "--preset",
            "paper",
            "--work",
            work.to_str().unwrap(),
            "--json",
        ],
        &[],
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for mode in ["motion_aided", "conventional", "naive"] {
        let p68 = v["end_error_pct"][mode]["p68"].as_f64().unwrap();
        assert!(p68.is_finite() && p68 > 0.0 && p68 < 10.0, "{mode}: {p68}");
    }
    // The replay's poses report the model's scale in deg/s per mV.
    let dir = work.join("demo-0");
    let out = gpsdr(
        &["replay", "--preset", "paper", "--format", "json"],
        &[&dir],
    );
    let last = String::from_utf8(out.stdout).unwrap();
    let last: serde_json::Value = serde_json::from_str(last.lines().last().unwrap()).unwrap();
    let sf = last["gyro_sf"].as_f64().unwrap();
    assert!((sf * 16.5 - 1.0).abs() < 0.06, "gyro_sf {sf} (deg/s)/mV");
    let bad = Command::new(env!("CARGO_BIN_EXE_gpsdr"))
        .args(["replay", "--preset", "papr"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        err.contains("unknown preset \"papr\"; known: paper"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&work);
}

/// `--smooth` (issue 25 item 2): `gpsdr replay --smooth` writes one smoothed pose per
/// pose and moves them; `gpsdr eval --smooth` shows the smoothed row beside the causal
/// ones; smoothing the cascade is refused, saying why.
#[test]
fn smoothing_replays_and_evaluates_the_rav4_cut_and_refuses_the_cascade() {
    let rav4 = gpsdr_test_support::data("rav4/drive");
    let causal = gpsdr(
        &["replay", "--estimator", "joint", "--outage", "20:50"],
        &[&rav4],
    );
    let smoothed = gpsdr(&["replay", "--smooth", "--outage", "20:50"], &[&rav4]);
    let (c, s) = (
        String::from_utf8(causal.stdout).unwrap(),
        String::from_utf8(smoothed.stdout).unwrap(),
    );
    assert_eq!(c.lines().count(), s.lines().count(), "one row per pose");
    assert_eq!(c.lines().next(), s.lines().next(), "the same header");
    let differ = c.lines().zip(s.lines()).filter(|(a, b)| a != b).count();
    assert!(differ > c.lines().count() / 2, "{differ} rows moved");
    let err = String::from_utf8_lossy(&smoothed.stderr);
    assert!(
        err.contains("smoothed;") && err.contains("MB held"),
        "{err}"
    );

    let out = gpsdr(&["eval", "--smooth", "--outage", "20:50"], &[&rav4]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("aided smoothed"), "{text}");

    let refused = Command::new(env!("CARGO_BIN_EXE_gpsdr"))
        .args(["replay", "--smooth", "--estimator", "cascade"])
        .arg(&rav4)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(
        !refused.status.success() && err.contains("--smooth smooths the joint filter"),
        "{err}"
    );
    assert!(refused.stdout.is_empty());
}
