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
use std::time::{Duration, Instant};

use common::{assert_one_sequence, assert_samples_match_rows, csv_rows, ns};
use gpsdr_ipc_types::services::{CAN_GYRO, CAN_WHEEL};
use gpsdr_ipc_types::wheel::wheel_valid;
use gpsdr_ipc_types::{Bus, GyroSampleV1, TopicSubscriber, WheelSampleV1};
use gpsdr_test_support::{Proc, TestBus, data, num};

const WAIT: Duration = Duration::from_secs(60);
/// About 5 s of the drive.
const SLICE_LINES: usize = 12_000;

/// One test's bus, the slice of the log, and the config naming the RAV4 mapping.
struct Env {
    bus: TestBus,
    slice: PathBuf,
    cfg: PathBuf,
    lines: Vec<String>,
}

impl Env {
    fn new(test: &str) -> Env {
        let bus = TestBus::new(test);
        let log = std::fs::read_to_string(data("rav4/raw_can.candump.log")).unwrap();
        let lines: Vec<String> = log.lines().take(SLICE_LINES).map(str::to_owned).collect();
        let slice = bus.write("slice.log", &(lines.join("\n") + "\n"));
        let cfg = bus.write(
            "can.toml",
            &format!(
                "[can]\nmapping = {:?}\n",
                data("rav4/drive/mapping.toml").display().to_string()
            ),
        );
        Env {
            bus,
            slice,
            cfg,
            lines,
        }
    }

    /// This process's subscribers to the gyro and the wheel samples (before the replay
    /// starts, so none is missed).
    fn subscribe(
        &self,
    ) -> (
        Bus,
        TopicSubscriber<GyroSampleV1>,
        TopicSubscriber<WheelSampleV1>,
    ) {
        let bus = Bus::open("can-test-sub", &self.bus.bus_config()).unwrap();
        let gyro = bus.subscriber(CAN_GYRO).unwrap();
        let wheel = bus.subscriber(CAN_WHEEL).unwrap();
        (bus, gyro, wheel)
    }

    /// `gpsdr-can --replay SLICE --speed SPEED EXTRA...`.
    fn replay(&self, speed: &str, extra: &[&str]) -> Proc {
        let mut args = vec![
            "--config",
            self.cfg.to_str().unwrap(),
            "--replay",
            self.slice.to_str().unwrap(),
            "--speed",
            speed,
        ];
        args.extend_from_slice(extra);
        common::spawn(&self.bus, &args).waiting(WAIT)
    }
}

#[test]
fn a_candump_log_replays_to_the_datasets_samples_with_one_sequence() {
    let env = Env::new("rav4");
    let lines = &env.lines;
    let stamp = |l: &str| ns(l.split(['(', ')']).nth(1).unwrap());
    let (t0, t1) = (stamp(&lines[0]), stamp(lines.last().unwrap()));
    let yaw_rows = csv_rows("rav4/can_0x024_kinematics_decoded.csv", t0, t1);
    let wheel_rows = csv_rows("rav4/can_wheel_speeds.csv", t0, t1);
    assert!(
        yaw_rows.len() > 300 && wheel_rows.len() > 300,
        "slice too short"
    );

    let (_bus, gyro_sub, wheel_sub) = env.subscribe();
    let can = env.replay("2", &[]);
    let (gyro, wheel) = common::receive_samples(
        &gyro_sub,
        &wheel_sub,
        (yaw_rows.len(), wheel_rows.len()),
        WAIT,
    );
    let exit = can.finish("replay exit");
    assert!(
        gyro_sub.receive().unwrap().is_none(),
        "one gyro sample per 0x024 frame"
    );
    assert!(
        wheel_sub.receive().unwrap().is_none(),
        "one wheel sample per 0x0AA frame"
    );
    assert_eq!(num(&exit, "frames"), SLICE_LINES as u64, "{exit}");
    assert_eq!(
        num(&exit, "other_iface"),
        0,
        "all interfaces by default: {exit}"
    );
    assert_eq!(num(&exit, "gyro"), yaw_rows.len() as u64, "{exit}");
    assert_eq!(num(&exit, "wheel"), wheel_rows.len() as u64, "{exit}");

    assert_samples_match_rows(&gyro, &yaw_rows, &wheel, &wheel_rows);
    for (k, (g, row)) in gyro.iter().zip(&yaw_rows).enumerate() {
        // The dataset's CSV stamps are the log's: the receive time is the logged one.
        assert_eq!(g.header.t_receive_ns, ns(&row[0]), "gyro {k}");
        assert_eq!(g.header.t_valid_ns, g.header.t_receive_ns, "latency 0");
        assert_eq!((g.header.source, g.header.source_instance), (2, 0));
    }
    for (k, (w, row)) in wheel.iter().zip(&wheel_rows).enumerate() {
        assert_eq!(w.header.t_receive_ns, ns(&row[0]), "wheel {k}");
    }
    assert!(
        wheel.iter().any(|w| w.valid_mask & wheel_valid::GEAR != 0),
        "the gear frames (0x3BC, 1 Hz) reach the wheel samples"
    );
    let n = assert_one_sequence(&gyro, &wheel);
    assert_eq!(num(&exit, "next_seq"), n as u64, "{exit}");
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
    let on = |i: &str| {
        env.lines
            .iter()
            .filter(|l| l.split_whitespace().nth(1) == Some(i))
            .count() as u64
    };
    let _subs = env.subscribe();
    let exit = env
        .replay("0", &["--replay-iface", "can1,can128"])
        .finish("replay exit");
    assert_eq!(num(&exit, "frames"), on("can1") + on("can128"), "{exit}");
    assert_eq!(
        num(&exit, "other_iface"),
        on("can0") + on("can129"),
        "{exit}"
    );
    assert!(on("can0") > 0 && on("can1") > 0, "the slice has both");
    // The mapped messages are on can0.
    assert_eq!(num(&exit, "gyro") + num(&exit, "wheel"), 0, "{exit}");
}

#[test]
fn sigterm_ends_a_replay_cleanly() {
    let env = Env::new("term");
    let (_bus, gyro_sub, _wheel_sub) = env.subscribe();
    let can = env.replay("1", &[]);
    let end = Instant::now() + WAIT;
    while gyro_sub.receive().unwrap().is_none() {
        assert!(Instant::now() < end, "no gyro sample");
        std::thread::sleep(Duration::from_millis(5));
    }
    let exit = can.terminate("replay exit");
    assert!(exit.contains("(stopped)"), "{exit}");
    assert!(num(&exit, "frames") < SLICE_LINES as u64, "{exit}");
}
