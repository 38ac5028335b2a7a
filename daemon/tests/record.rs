//! `gpsdrd --record DIR` and `gpsdr replay DIR`: a field run becomes a test.
//!
//! The real RAV4 minute through separate processes (`gpsdr-can --replay`, `gpsdr-gps
//! --replay`, `gpsdrd --record`, `gpsdr sub`) on a private bus, warm-started from a stored
//! calibration; then `gpsdr replay` on the recording. Every pose `gpsdr sub` printed
//! comes back from the replay with the same bytes in every field but the publish time.

mod common;

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Command, Stdio};

use common::procs::{gpsdr_exe, pose_sub};
use gpsdr_daemon::calibration::{self, CalibrationFile};
use gpsdr_fusion::Geodetic;
use gpsdr_fusion::startup::Calibration;
use gpsdr_test_support::{TestBus, sensor_replays, signal};

/// The hash gpsdrd checks a calibration file against: the mapping and its DBC.
fn mapping_hash(mapping: &Path) -> String {
    let text = std::fs::read(mapping).unwrap();
    let cfg: toml::Value = toml::from_str(&String::from_utf8_lossy(&text)).unwrap();
    let dbc = mapping.parent().unwrap().join(cfg["dbc"].as_str().unwrap());
    calibration::mapping_hash(&[&text, &std::fs::read(dbc).unwrap()])
}

/// A pose line without its publish time (the only field a replay cannot know).
fn without_publish_time(line: &str) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_str(line).unwrap();
    let h = v["header"].as_object_mut().expect("a header");
    assert!(h.remove("t_publish_ns").is_some(), "{line}");
    v
}

#[test]
fn a_recorded_run_replays_to_the_same_poses_bit_for_bit() {
    recorded_run_replays_bit_for_bit("cascade");
}

/// The same with the joint estimator (issue 25): the recording names it, the replay
/// runs it.
#[test]
fn a_recorded_run_of_the_joint_estimator_replays_bit_for_bit() {
    recorded_run_replays_bit_for_bit("joint");
}

fn recorded_run_replays_bit_for_bit(estimator: &str) {
    let drive = common::rav4();
    let (poses, lsb) = common::replay_poses(&drive);
    let bus = TestBus::new(&format!("record-{estimator}"));
    let mapping = drive.join("mapping.toml");
    // A warm start: the calibration a previous run would have left.
    let cal_path = bus.dir.join("calibration.toml");
    let warm = Calibration {
        gyro_sf: 1.0,
        gyro_bias_units: 0.15,
        gyro_bias_sigma_dps: 0.05,
        odo_scale: 0.42,
        position: Some(Geodetic {
            lat_deg: 32.8,
            lon_deg: -117.1,
            h_m: 90.0,
        }),
        heading_deg: Some(10.0),
        noise: None,
    };
    calibration::save(
        &cal_path,
        &CalibrationFile::new("rav4", &mapping_hash(&mapping), &warm),
    )
    .unwrap();
    let cfg = bus.dir.join("gpsdrd.toml");
    std::fs::write(
        &cfg,
        format!(
            "[vehicle]\nid = \"rav4\"\nmapping = {mapping:?}\n[core]\nyaw_lsb_dps = {lsb:?}\n\
             estimator = {estimator:?}\n[merge]\nexact_order = true\n[calibration]\npath = {cal_path:?}\n"
        ),
    )
    .unwrap();
    let rec = bus.dir.join("rec");

    let mut sub = pose_sub(&bus, "json", Some(poses.len()));
    // Read as it comes: a full pipe would stall `gpsdr sub` and overflow its buffer.
    let sub_out = BufReader::new(sub.stdout.take().unwrap());
    let reader =
        std::thread::spawn(move || sub_out.lines().map(|l| l.unwrap()).collect::<Vec<String>>());
    let mut daemon = bus
        .cmd(Path::new(env!("CARGO_BIN_EXE_gpsdrd")))
        .arg("--config")
        .arg(&cfg)
        .arg("--record")
        .arg(&rec)
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();
    // Twice the drive's pace: `gpsdr sub` keeps up on a loaded machine.
    let (mut can, mut gps) = sensor_replays(&bus, &drive, "2");
    assert!(can.wait().unwrap().success(), "CAN publisher");
    let _ = gps.wait();
    signal(daemon.id(), "TERM");
    assert!(daemon.wait().unwrap().success(), "gpsdrd on SIGTERM");
    let live = reader.join().unwrap();
    let _ = sub.wait();
    assert_eq!(
        live.len(),
        poses.len(),
        "one pose per gyro sample, none lost"
    );

    let manifest = std::fs::read_to_string(rec.join("recording.toml")).unwrap();
    // The cascade is the default, which a recording leaves unsaid.
    let named = manifest.contains(&format!("estimator = {estimator:?}"));
    assert!(
        named || (estimator == "cascade" && !manifest.contains("estimator")),
        "{manifest}"
    );
    let out = Command::new(gpsdr_exe())
        .args(["replay", "--format", "json"])
        .arg(&rec)
        .output()
        .unwrap();
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "gpsdr replay: {log}");
    assert!(
        log.contains("warm start") && log.contains("complete"),
        "{log}"
    );
    let replayed: Vec<&str> = std::str::from_utf8(&out.stdout).unwrap().lines().collect();
    assert_eq!(
        replayed.len(),
        live.len(),
        "one replayed pose per live pose"
    );
    let differ: Vec<usize> = live
        .iter()
        .zip(&replayed)
        .enumerate()
        .filter(|(_, (a, b))| without_publish_time(a) != without_publish_time(b))
        .map(|(i, _)| i)
        .collect();
    assert!(
        differ.is_empty(),
        "{} of {} poses differ; first {}: live {}\nreplayed {}",
        differ.len(),
        live.len(),
        differ[0],
        live[differ[0]],
        replayed[differ[0]]
    );
    // The warm start mattered: the first pose knows the stored bias.
    let first = without_publish_time(&live[0]);
    assert!(
        first["gyro_bias_dps"].as_f64().unwrap().abs() > 0.0,
        "{first}"
    );
}
