//! `gpsdr-can` with `interface = "unix:PATH"` as a process: it binds a Unix datagram
//! socket, reads `struct can_frame` datagrams from it with the kernel's receive stamps,
//! and publishes through the same decoder as on SocketCAN (the benchmarks' path on a
//! machine without SocketCAN; the vcan tests cover the CAN socket itself).
//!
//! - every RAV4 0x024 frame sent becomes one gyro sample with the dataset's value;
//! - its receive time is the kernel's stamp: after the send began, before the sample
//!   arrived, and counted as `stamps_kernel` in the exit line;
//! - a datagram that is not a `can_frame` is counted (`other_datagrams`) and skipped.

mod common;

use std::os::unix::net::UnixDatagram;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use common::{can_frame, data, field, yaw_frames};
use gpsdr_ipc_types::clock::monotonic_now;
use gpsdr_ipc_types::services::CAN_GYRO;
use gpsdr_ipc_types::{Bus, BusConfig, GyroSampleV1};

#[test]
fn frames_on_a_unix_socket_are_decoded_with_kernel_receive_stamps() {
    let id = std::process::id();
    let dir = std::env::temp_dir().join(format!("gpsdr-canunix-{id}"));
    std::fs::create_dir_all(&dir).unwrap();
    let prefix = format!("gpsdru{id}_");
    let bus_cfg = BusConfig {
        prefix: Some(prefix.clone()),
        root: Some(dir.join("iox2").display().to_string()),
    };
    let sock: PathBuf = dir.join("can.sock");
    let cfg = dir.join("can.toml");
    std::fs::write(
        &cfg,
        format!(
            "[can]\ninterface = \"unix:{}\"\nmapping = {:?}\n",
            sock.display(),
            data("rav4/drive/mapping.toml").display().to_string()
        ),
    )
    .unwrap();
    let bus = Bus::open("can-unix-test", &bus_cfg).unwrap();
    let gyro_sub = bus.subscriber(CAN_GYRO).unwrap();
    let mut p = common::spawn(&bus_cfg, &["--config", cfg.to_str().unwrap()]);
    p.wait_log("listening on");

    let frames = yaw_frames(50);
    assert_eq!(frames.len(), 50);
    let tx = UnixDatagram::unbound().unwrap();
    tx.send_to(b"not a can_frame", &sock).unwrap();
    let mut got: Vec<(i64, GyroSampleV1, i64)> = Vec::new();
    for f in &frames {
        let before = monotonic_now().as_ns();
        tx.send_to(&can_frame(0x024, f), &sock).unwrap();
        let end = Instant::now() + Duration::from_secs(10);
        loop {
            if let Some(g) = gyro_sub.receive().unwrap() {
                got.push((before, g, monotonic_now().as_ns()));
                break;
            }
            assert!(
                Instant::now() < end,
                "no gyro sample for frame {}",
                got.len()
            );
            std::thread::sleep(Duration::from_micros(200));
        }
    }
    std::process::Command::new("kill")
        .args(["-TERM", &p.child.id().to_string()])
        .status()
        .unwrap();
    let exit = p.wait_log("exit:");
    assert!(p.child.wait().unwrap().success());

    // The dataset's own decoding of the same frames (its first 50 0x024 rows).
    let csv = std::fs::read_to_string(data("rav4/can_0x024_kinematics_decoded.csv")).unwrap();
    let want: Vec<String> = csv
        .lines()
        .skip(1)
        .take(50)
        .map(|l| l.split(',').nth(2).unwrap().to_owned())
        .collect();
    let mut worst_us = 0.0f64;
    for (k, (before, g, arrived)) in got.iter().enumerate() {
        let t = g.header.t_receive_ns;
        assert!(
            *before <= t && t <= *arrived,
            "frame {k}: receive time {t} outside its send {before} .. arrival {arrived}"
        );
        worst_us = worst_us.max((t - before) as f64 / 1e3);
        assert_eq!(format!("{:.3}", g.yaw_rate_ccw_dps), want[k], "frame {k}");
    }
    println!("50 frames: kernel stamp at most {worst_us:.0} us after the send began; {exit}");
    assert_eq!(field(&exit, "frames"), 50, "{exit}");
    assert_eq!(field(&exit, "other_datagrams"), 1, "{exit}");
    assert_eq!(field(&exit, "gyro"), 50, "{exit}");
    assert_eq!(field(&exit, "stamps_kernel"), 50, "{exit}");
    assert_eq!(field(&exit, "read_errors"), 0, "{exit}");

    std::fs::remove_dir_all(&dir).ok();
    common::remove_shm(&prefix);
}
