//! `gpsdr-can --replay` as a process, with this test as the subscriber in another
//! process over iceoryx2 (a private prefix and root per test), on a slice of the RAV4
//! minute's candump log (all four of its interfaces).
//!
//! - every 0x024 and 0x0AA frame becomes a gyro / wheel sample with the dataset's own
//!   decoded values (its CSVs), stamped with the logged time, numbered with one
//!   sequence over both services in receive order, at the speed asked;
//! - `--replay-iface` reads only the interfaces named (the mapped ids are on can0).

mod common;

use std::path::PathBuf;
use std::process::{Child, Command};
use std::sync::mpsc::Receiver;
use std::time::{Duration, Instant};

use common::{data, field};
use gpsdr_ipc_types::gyro::gyro_valid;
use gpsdr_ipc_types::services::{CAN_GYRO, CAN_WHEEL};
use gpsdr_ipc_types::wheel::{gear, wheel_valid};
use gpsdr_ipc_types::{Bus, BusConfig, GyroSampleV1, WheelSampleV1};

const WAIT: Duration = Duration::from_secs(60);
/// About 5 s of the drive.
const SLICE_LINES: usize = 12_000;

/// `secs.micros` to ns.
fn ns(s: &str) -> i64 {
    let (a, b) = s.split_once('.').unwrap();
    (a.parse::<i64>().unwrap() * 1_000_000 + format!("{b:0<6}").parse::<i64>().unwrap()) * 1000
}

struct Env {
    bus: BusConfig,
    dir: PathBuf,
    prefix: String,
}

impl Env {
    fn new(test: &str) -> Env {
        let id = std::process::id();
        let dir = std::env::temp_dir().join(format!("gpsdr-canreplay-{id}-{test}"));
        std::fs::create_dir_all(&dir).unwrap();
        let prefix = format!("gpsdrr{id}{test}_");
        Env {
            bus: BusConfig {
                prefix: Some(prefix.clone()),
                root: Some(dir.join("iox2").display().to_string()),
            },
            dir,
            prefix,
        }
    }

    /// The slice of the log, and the config naming the RAV4 mapping.
    fn inputs(&self) -> (PathBuf, PathBuf, Vec<String>) {
        let log = std::fs::read_to_string(data("rav4/raw_can.candump.log")).unwrap();
        let lines: Vec<String> = log.lines().take(SLICE_LINES).map(str::to_owned).collect();
        let slice = self.dir.join("slice.log");
        std::fs::write(&slice, lines.join("\n") + "\n").unwrap();
        let cfg = self.dir.join("can.toml");
        std::fs::write(
            &cfg,
            format!(
                "[can]\nmapping = {:?}\n",
                data("rav4/drive/mapping.toml").display().to_string()
            ),
        )
        .unwrap();
        (slice, cfg, lines)
    }

    fn spawn(&self, args: &[&str]) -> (Child, Receiver<String>) {
        let p = common::spawn(&self.bus, args);
        (p.child, p.log)
    }
}

impl Drop for Env {
    fn drop(&mut self) {
        std::fs::remove_dir_all(&self.dir).ok();
        common::remove_shm(&self.prefix);
    }
}

/// Waits for the process to end by itself; its exit line.
fn finish(mut child: Child, log: &Receiver<String>) -> String {
    let end = Instant::now() + WAIT;
    let exit = loop {
        match log.recv_timeout(end.saturating_duration_since(Instant::now())) {
            Ok(l) if l.contains("replay exit") => break l,
            Ok(_) => {}
            Err(e) => panic!("no exit line ({e})"),
        }
    };
    assert!(child.wait().unwrap().success(), "gpsdr-can failed");
    exit
}

/// CSV rows (after the header) with t_boot_s in [t0, t1] ns.
fn csv_rows(rel: &str, t0: i64, t1: i64) -> Vec<Vec<String>> {
    std::fs::read_to_string(data(rel))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_owned).collect::<Vec<_>>())
        .filter(|r| (t0..=t1).contains(&ns(&r[0])))
        .collect()
}

#[test]
fn a_candump_log_replays_to_the_datasets_samples_with_one_sequence() {
    let env = Env::new("rav4");
    let (slice, cfg, lines) = env.inputs();
    let stamp = |l: &str| ns(l.split(['(', ')']).nth(1).unwrap());
    let (t0, t1) = (stamp(&lines[0]), stamp(lines.last().unwrap()));
    let yaw_rows = csv_rows("rav4/can_0x024_kinematics_decoded.csv", t0, t1);
    let wheel_rows = csv_rows("rav4/can_wheel_speeds.csv", t0, t1);
    assert!(
        yaw_rows.len() > 300 && wheel_rows.len() > 300,
        "slice too short"
    );

    let bus = Bus::open("can-test-sub", &env.bus).unwrap();
    let gyro_sub = bus.subscriber(CAN_GYRO).unwrap();
    let wheel_sub = bus.subscriber(CAN_WHEEL).unwrap();
    let (child, log) = env.spawn(&[
        "--config",
        cfg.to_str().unwrap(),
        "--replay",
        slice.to_str().unwrap(),
        "--speed",
        "2",
    ]);
    let mut gyro: Vec<GyroSampleV1> = Vec::new();
    let mut wheel: Vec<WheelSampleV1> = Vec::new();
    let end = Instant::now() + WAIT;
    while gyro.len() < yaw_rows.len() || wheel.len() < wheel_rows.len() {
        assert!(
            Instant::now() < end,
            "{} gyro, {} wheel",
            gyro.len(),
            wheel.len()
        );
        let mut any = false;
        while let Some(g) = gyro_sub.receive().unwrap() {
            gyro.push(g);
            any = true;
        }
        while let Some(w) = wheel_sub.receive().unwrap() {
            wheel.push(w);
            any = true;
        }
        if !any {
            std::thread::sleep(Duration::from_millis(1));
        }
    }
    let exit = finish(child, &log);
    assert!(
        gyro_sub.receive().unwrap().is_none(),
        "one gyro sample per 0x024 frame"
    );
    assert!(
        wheel_sub.receive().unwrap().is_none(),
        "one wheel sample per 0x0AA frame"
    );
    assert_eq!(field(&exit, "frames"), SLICE_LINES as u64, "{exit}");
    assert_eq!(
        field(&exit, "other_iface"),
        0,
        "all interfaces by default: {exit}"
    );
    assert_eq!(field(&exit, "gyro"), yaw_rows.len() as u64, "{exit}");
    assert_eq!(field(&exit, "wheel"), wheel_rows.len() as u64, "{exit}");

    for (k, (g, row)) in gyro.iter().zip(&yaw_rows).enumerate() {
        assert_eq!(g.valid_mask, gyro_valid::YAW_RATE);
        assert_eq!(format!("{:.3}", g.yaw_rate_ccw_dps), row[2], "gyro {k}");
        // The dataset's CSV stamps are the log's: the receive time is the logged one.
        assert_eq!(g.header.t_receive_ns, ns(&row[0]), "gyro {k}");
        assert_eq!(g.header.t_valid_ns, g.header.t_receive_ns, "latency 0");
        assert_eq!((g.header.source, g.header.source_instance), (2, 0));
    }
    for (k, (w, row)) in wheel.iter().zip(&wheel_rows).enumerate() {
        let got: Vec<String> = w
            .wheel_speed_mps
            .iter()
            .map(|v| format!("{v:.5}"))
            .collect();
        assert_eq!(got, row[1..5], "wheel {k}");
        assert_eq!(w.header.t_receive_ns, ns(&row[0]), "wheel {k}");
        assert_ne!(w.valid_mask & wheel_valid::WHEEL_SPEED, 0);
        if w.valid_mask & wheel_valid::GEAR != 0 {
            assert_eq!(w.gear, gear::DRIVE, "the RAV4 minute never reverses");
        }
    }
    assert!(
        wheel.iter().any(|w| w.valid_mask & wheel_valid::GEAR != 0),
        "the gear frames (0x3BC, 1 Hz) reach the wheel samples"
    );
    // One sequence over both services, from 0, in receive order.
    let mut all: Vec<(u64, i64)> = gyro
        .iter()
        .map(|m| (m.header.seq, m.header.t_receive_ns))
        .chain(wheel.iter().map(|m| (m.header.seq, m.header.t_receive_ns)))
        .collect();
    all.sort_unstable();
    for (k, (seq, _)) in all.iter().enumerate() {
        assert_eq!(*seq, k as u64, "one sequence over gyro and wheel");
    }
    assert!(
        all.windows(2).all(|w| w[0].1 <= w[1].1),
        "numbered in receive order"
    );
    assert_eq!(field(&exit, "next_seq"), all.len() as u64, "{exit}");
    // Twice real time, not faster.
    let (a, b) = (&gyro[0].header, &gyro.last().unwrap().header);
    let (data_ns, wall_ns) = (
        b.t_receive_ns - a.t_receive_ns,
        b.t_publish_ns - a.t_publish_ns,
    );
    assert!(
        wall_ns as f64 >= data_ns as f64 / 2.0 * 0.95,
        "{data_ns} ns of data in {wall_ns} ns"
    );
}

#[test]
fn replay_iface_reads_only_the_interfaces_named() {
    let env = Env::new("iface");
    let (slice, cfg, lines) = env.inputs();
    let on = |i: &str| {
        lines
            .iter()
            .filter(|l| l.split_whitespace().nth(1) == Some(i))
            .count() as u64
    };
    let bus = Bus::open("can-test-sub", &env.bus).unwrap();
    let _gyro_sub = bus.subscriber(CAN_GYRO).unwrap();
    let _wheel_sub = bus.subscriber(CAN_WHEEL).unwrap();
    let (child, log) = env.spawn(&[
        "--config",
        cfg.to_str().unwrap(),
        "--replay",
        slice.to_str().unwrap(),
        "--speed",
        "0",
        "--replay-iface",
        "can1,can128",
    ]);
    let exit = finish(child, &log);
    assert_eq!(field(&exit, "frames"), on("can1") + on("can128"), "{exit}");
    assert_eq!(
        field(&exit, "other_iface"),
        on("can0") + on("can129"),
        "{exit}"
    );
    assert!(on("can0") > 0 && on("can1") > 0, "the slice has both");
    // The mapped messages are on can0.
    assert_eq!(field(&exit, "gyro") + field(&exit, "wheel"), 0, "{exit}");
}

#[test]
fn sigterm_ends_a_replay_cleanly() {
    let env = Env::new("term");
    let (slice, cfg, _) = env.inputs();
    let bus = Bus::open("can-test-sub", &env.bus).unwrap();
    let gyro_sub = bus.subscriber(CAN_GYRO).unwrap();
    let _wheel_sub = bus.subscriber(CAN_WHEEL).unwrap();
    let (child, log) = env.spawn(&[
        "--config",
        cfg.to_str().unwrap(),
        "--replay",
        slice.to_str().unwrap(),
        "--speed",
        "1",
    ]);
    let end = Instant::now() + WAIT;
    while gyro_sub.receive().unwrap().is_none() {
        assert!(Instant::now() < end, "no gyro sample");
        std::thread::sleep(Duration::from_millis(5));
    }
    Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    let exit = finish(child, &log);
    assert!(exit.contains("(stopped)"), "{exit}");
    assert!(field(&exit, "frames") < SLICE_LINES as u64, "{exit}");
}
