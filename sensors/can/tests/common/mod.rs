//! Shared by gpsdr-can's process tests: the binary, and the process on a test's bus
//! (the bus, the process handle and the test data are gpsdr-test-support's).
#![allow(dead_code)]

use std::path::PathBuf;
use std::time::{Duration, Instant};

use gpsdr_ipc_types::gyro::gyro_valid;
use gpsdr_ipc_types::wheel::{gear, wheel_valid};
use gpsdr_ipc_types::{GyroSampleV1, TopicSubscriber, WheelSampleV1};
use gpsdr_test_support::{Proc, TestBus, data};

/// How long a log line may take to come.
pub const WAIT: Duration = Proc::WAIT;

/// `gpsdr-can`: nextest's path (an archive replayed in the VM), else cargo's.
pub fn bin() -> PathBuf {
    for k in ["NEXTEST_BIN_EXE_gpsdr-can", "NEXTEST_BIN_EXE_gpsdr_can"] {
        if let Ok(p) = std::env::var(k) {
            return p.into();
        }
    }
    env!("CARGO_BIN_EXE_gpsdr-can").into()
}

/// `gpsdr-can ARGS` on `bus`, its log read line by line.
pub fn spawn(bus: &TestBus, args: &[&str]) -> Proc {
    Proc::spawn("gpsdr-can", bus.cmd(bin()).args(args))
}

/// Receives from both subscribers until `n_gyro` gyro and `n_wheel` wheel samples have
/// come (within `wait`).
pub fn receive_samples(
    gyro_sub: &TopicSubscriber<GyroSampleV1>,
    wheel_sub: &TopicSubscriber<WheelSampleV1>,
    (n_gyro, n_wheel): (usize, usize),
    wait: Duration,
) -> (Vec<GyroSampleV1>, Vec<WheelSampleV1>) {
    let (mut gyro, mut wheel) = (Vec::new(), Vec::new());
    let end = Instant::now() + wait;
    while gyro.len() < n_gyro || wheel.len() < n_wheel {
        assert!(
            Instant::now() < end,
            "{} of {n_gyro} gyro, {} of {n_wheel} wheel samples",
            gyro.len(),
            wheel.len(),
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
    (gyro, wheel)
}

/// `secs.micros` (a candump or CSV stamp) to ns.
pub fn ns(s: &str) -> i64 {
    let (a, b) = s.split_once('.').unwrap();
    (a.parse::<i64>().unwrap() * 1_000_000 + format!("{b:0<6}").parse::<i64>().unwrap()) * 1000
}

/// The rows (after the header) of the dataset's CSV `rel` with t_boot_s in [t0, t1] ns.
pub fn csv_rows(rel: &str, t0: i64, t1: i64) -> Vec<Vec<String>> {
    std::fs::read_to_string(data(rel))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_owned).collect::<Vec<_>>())
        .filter(|r| (t0..=t1).contains(&ns(&r[0])))
        .collect()
}

/// The samples carry the values of the dataset's decoded CSV rows (to the CSVs'
/// printed precision), with their valid bits, and the RAV4 minute never reverses.
pub fn assert_samples_match_rows(
    gyro: &[GyroSampleV1],
    yaw_rows: &[Vec<String>],
    wheel: &[WheelSampleV1],
    wheel_rows: &[Vec<String>],
) {
    for (k, (g, row)) in gyro.iter().zip(yaw_rows).enumerate() {
        assert_eq!(g.valid_mask, gyro_valid::YAW_RATE);
        assert_eq!(
            format!("{:.3}", g.yaw_rate_ccw_dps),
            row[2],
            "gyro {k} (t_boot {})",
            row[0]
        );
    }
    for (k, (w, row)) in wheel.iter().zip(wheel_rows).enumerate() {
        let got: Vec<String> = w
            .wheel_speed_mps
            .iter()
            .map(|v| format!("{v:.5}"))
            .collect();
        assert_eq!(got, row[1..5], "wheel {k} (t_boot {})", row[0]);
        assert_ne!(w.valid_mask & wheel_valid::WHEEL_SPEED, 0);
        if w.valid_mask & wheel_valid::GEAR != 0 {
            assert_eq!(w.gear, gear::DRIVE, "the RAV4 minute never reverses");
        }
    }
}

/// One sequence over both services, from 0, in receive order; its length.
pub fn assert_one_sequence(gyro: &[GyroSampleV1], wheel: &[WheelSampleV1]) -> usize {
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
    all.len()
}

/// The first `n` 0x024 (KINEMATICS, yaw rate) frames on the RAV4 log's can0: their data.
pub fn yaw_frames(n: usize) -> Vec<[u8; 8]> {
    std::fs::read_to_string(data("rav4/raw_can.candump.log"))
        .unwrap()
        .lines()
        .filter_map(|l| {
            let mut w = l.split_whitespace().skip(1);
            (w.next()? == "can0").then_some(())?;
            w.next()?.strip_prefix("024#").map(str::to_owned)
        })
        .take(n)
        .map(|hex| {
            let mut b = [0u8; 8];
            for (i, out) in b.iter_mut().enumerate() {
                *out = u8::from_str_radix(&hex[2 * i..2 * i + 2], 16).unwrap();
            }
            b
        })
        .collect()
}

/// A classic `struct can_frame`: id (little-endian u32), length, 3 bytes of padding, data.
pub fn can_frame(id: u32, data: &[u8; 8]) -> [u8; 16] {
    let mut f = [0u8; 16];
    f[..4].copy_from_slice(&id.to_le_bytes());
    f[4] = 8;
    f[8..].copy_from_slice(data);
    f
}
