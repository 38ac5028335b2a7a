//! `gpsdr decode` as a real process, on the committed captures.

use std::process::Command;

use gpsdr_test_support::data;
use serde_json::Value;

fn run(args: &[&str]) -> (Vec<Value>, String, bool) {
    let o = Command::new(env!("CARGO_BIN_EXE_gpsdr"))
        .arg("decode")
        .args(args)
        .output()
        .unwrap();
    let lines = String::from_utf8(o.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    (
        lines,
        String::from_utf8(o.stderr).unwrap(),
        o.status.success(),
    )
}

#[test]
fn nmea_prints_fixes_then_a_summary_of_skipped_sentences() {
    let f = data("nmea/garmin-geko201.log");
    let (v, _, ok) = run(&["nmea", f.to_str().unwrap()]);
    assert!(ok);
    let (summary, fixes) = v.split_last().unwrap();
    assert_eq!(summary["class"], "summary");
    assert_eq!(summary["fixes"].as_u64().unwrap() as usize, fixes.len());
    assert!(
        summary["skipped"]["GPRMB"].as_u64().unwrap() > 0,
        "{summary}"
    );
    let f0 = &fixes[0];
    for k in [
        "utc",
        "lat",
        "lon",
        "alt_m",
        "speed_mps",
        "course_deg",
        "hdop",
        "quality",
        "satellites",
        "mode",
    ] {
        assert!(f0.get(k).is_some(), "{k} missing in {f0}");
    }
    let f = data("nmea/neo-m8n.log");
    let (v, _, ok) = run(&["nmea", f.to_str().unwrap()]);
    assert!(ok);
    let f3 = v.iter().find(|f| f["mode"] == 3).unwrap();
    assert_eq!(
        (f3["quality"].as_u64(), f3["hdop"].as_f64()),
        (Some(1), Some(0.91))
    );
    assert!((f3["lat"].as_f64().unwrap() - 44.069).abs() < 0.001);
}

#[test]
fn can_prints_toyota_samples_and_a_missing_file_fails_with_its_name() {
    let log = data("rav4/raw_can.candump.log");
    let m = data("dbc/toyota_2017_base.mapping.toml");
    let (v, _, ok) = run(&[
        "can",
        log.to_str().unwrap(),
        "--mapping",
        m.to_str().unwrap(),
        "--iface",
        "can0",
    ]);
    assert!(ok);
    let count = |c: &str| v.iter().filter(|x| x["class"] == c).count();
    assert_eq!((count("wheel_speeds"), count("yaw_rate")), (4974, 4974));
    assert!(count("direction") > 0);
    let first = v.iter().find(|x| x["class"] == "wheel_speeds").unwrap();
    // The dataset's first row: 46408.589503, fl 8.01667 m/s.
    assert_eq!(first["t_s"].as_f64().unwrap(), 46408.589503);
    assert!((first["fl_mps"].as_f64().unwrap() - 8.01667).abs() < 1e-5);
    let s = v.last().unwrap();
    assert_eq!(s["records"], 135468);
    let (_, err, ok) = run(&["can", "/nonexistent.log", "--mapping", m.to_str().unwrap()]);
    assert!(!ok && err.contains("/nonexistent.log"), "{err}");
}
