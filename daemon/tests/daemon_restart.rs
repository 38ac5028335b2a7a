//! `gpsdrd` SIGKILLed under load and started again, as separate processes on the real
//! RAV4 minute (`gpsdr-can --replay` at twice the drive's pace, `gpsdr-gps --replay`, one
//! `gpsdr sub`, a private bus): the subscriber is never restarted and gets the new
//! daemon's poses; the new daemon starts warm from the calibration the old one saved.
//! Prints the poses lost and the recovery time.

mod common;

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::Stdio;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use common::procs::pose_sub;
use gpsdr_test_support::{TestBus, sensor_replays, signal};

fn t_valid_ns(line: &str) -> i64 {
    let v: serde_json::Value = serde_json::from_str(line).unwrap();
    v["header"]["t_valid_ns"].as_i64().unwrap()
}

#[test]
fn subscribers_carry_on_across_a_daemon_sigkill_and_restart() {
    let drive = common::rav4();
    let (poses, lsb) = common::replay_poses(&drive);
    let bus = TestBus::new("restart");
    let cal = bus.dir.join("calibration.toml");
    let cfg = bus.dir.join("gpsdrd.toml");
    // Saves whenever the calibration changed, every 200 ms status tick.
    std::fs::write(
        &cfg,
        format!(
            "[vehicle]\nid = \"rav4\"\nmapping = {:?}\n[core]\nyaw_lsb_dps = {lsb:?}\n\
             [calibration]\npath = {cal:?}\nsave_interval_s = 0\n[status]\ninterval_ms = 200\n",
            drive.join("mapping.toml")
        ),
    )
    .unwrap();
    let mut sub = pose_sub(&bus, "json", None);
    let (tx, rx) = mpsc::channel::<(Instant, String)>();
    let out = BufReader::new(sub.stdout.take().unwrap());
    std::thread::spawn(move || {
        for l in out.lines() {
            let Ok(l) = l else { break };
            if tx.send((Instant::now(), l)).is_err() {
                break;
            }
        }
    });
    let daemon_exe = Path::new(env!("CARGO_BIN_EXE_gpsdrd"));
    let start_daemon = || {
        bus.cmd(daemon_exe)
            .arg("--config")
            .arg(&cfg)
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let mut daemon = start_daemon();
    let (mut can, mut gps) = sensor_replays(&bus, &drive, "2");

    let mut got: Vec<(Instant, String)> = Vec::new();
    let recv = |got: &mut Vec<(Instant, String)>, limit: Duration| -> bool {
        match rx.recv_timeout(limit) {
            Ok(x) => {
                got.push(x);
                true
            }
            Err(_) => false,
        }
    };
    while got.len() < 1_500 {
        assert!(
            recv(&mut got, Duration::from_secs(30)),
            "poses before the kill"
        );
    }
    let killed_at = Instant::now();
    signal(daemon.id(), "KILL");
    let _ = daemon.wait();
    let before = got.len();
    let saved = std::fs::read_to_string(&cal).expect("the old daemon had saved a calibration");
    let mut daemon = start_daemon();
    let mut log = BufReader::new(daemon.stderr.take().unwrap());
    let mut first = String::new();
    log.read_line(&mut first).unwrap();
    // The rest of the drive, until the CAN publisher is done and the poses stop.
    while recv(&mut got, Duration::from_secs(3)) {}
    let can_ok = can.wait().unwrap().success();
    let _ = gps.kill();
    let _ = gps.wait();
    signal(daemon.id(), "TERM");
    let _ = daemon.wait();
    let _ = sub.kill();
    let _ = sub.wait();
    assert!(can_ok, "CAN publisher");

    let after = &got[before..];
    assert!(!after.is_empty(), "no pose from the restarted daemon");
    let recovery = after[0].0 - killed_at;
    let gap_s = (t_valid_ns(&after[0].1) - t_valid_ns(&got[before - 1].1)) as f64 * 1e-9;
    let lost = got.len() as i64 - poses.len() as i64;
    println!(
        "SIGKILL after {before} poses: first pose of the new daemon {:.0} ms later (wall), \
         {gap_s:.2} s of drive without a pose; {} poses in all of {} ({lost:+}); new daemon: {}",
        recovery.as_secs_f64() * 1e3,
        got.len(),
        poses.len(),
        first.trim()
    );
    assert!(first.contains("warm start"), "warm start: {first}");
    assert!(saved.contains("vehicle_id = \"rav4\""), "{saved}");
    assert!(
        after.len() > 2_000,
        "the subscriber carried on: {} poses after the restart",
        after.len()
    );
    assert!(
        recovery < Duration::from_secs(5),
        "recovery took {recovery:?}"
    );
    assert!(gap_s < 5.0, "{gap_s:.2} s of the drive without a pose");
    for w in after.windows(2) {
        assert!(
            t_valid_ns(&w[1].1) > t_valid_ns(&w[0].1),
            "poses in time order after the restart"
        );
    }
}
