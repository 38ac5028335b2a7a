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

use common::{can_frame, yaw_frames};
use gpsdr_ipc_types::clock::monotonic_now;
use gpsdr_ipc_types::services::CAN_GYRO;
use gpsdr_ipc_types::{Bus, GyroSampleV1};
use gpsdr_test_support::{TestBus, data, num};

#[test]
fn frames_on_a_unix_socket_are_decoded_with_kernel_receive_stamps() {
    let env = TestBus::new("canunix");
    let dir = &env.dir;
    let bus_cfg = env.bus_config();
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
    let p = common::spawn(&env, &["--config", cfg.to_str().unwrap()]);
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
    let exit = p.terminate("exit:");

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
    assert_eq!(num(&exit, "frames"), 50, "{exit}");
    assert_eq!(num(&exit, "other_datagrams"), 1, "{exit}");
    assert_eq!(num(&exit, "gyro"), 50, "{exit}");
    assert_eq!(num(&exit, "stamps_kernel"), 50, "{exit}");
    assert_eq!(num(&exit, "read_errors"), 0, "{exit}");
}
