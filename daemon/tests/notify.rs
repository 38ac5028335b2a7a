//! systemd's notify protocol, without systemd: `gpsdrd`, `gpsdr-gps` and `gpsdr-can`,
//! each with `$NOTIFY_SOCKET` pointing at a datagram socket this test owns and
//! `$WATCHDOG_USEC` set (the sensors with no device: they keep retrying it, so their
//! main loops run on this host without a receiver or SocketCAN).
//!
//! - `READY=1` comes once the process's services exist with its publishers in them;
//! - `WATCHDOG=1` comes at least every `WATCHDOG_USEC / 2`;
//! - when the main loop is stalled (the test hook `GPSDR_TEST_STALL_MAIN_LOOP_AFTER_MS`)
//!   the pings stop, so systemd would restart the service.

mod common;

use std::os::unix::net::UnixDatagram;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::procs::gpsdrd_config;
use gpsdr_ipc_types::iceoryx2::prelude::*;
use gpsdr_ipc_types::services::{CAN_GYRO, CAN_WHEEL, FUSION_POSE, FUSION_STATUS, GPS_FIX};
use gpsdr_ipc_types::{Bus, GpsFixV1, GyroSampleV1, PoseV1, StatusV1, WheelSampleV1};
use gpsdr_test_support::{TestBus, workspace_exe};

const WATCHDOG: Duration = Duration::from_secs(1);
const STALL_AFTER: Duration = Duration::from_secs(4);

fn recv(sock: &UnixDatagram) -> Option<(Instant, String)> {
    let mut buf = [0u8; 512];
    match sock.recv(&mut buf) {
        Ok(n) => Some((
            Instant::now(),
            String::from_utf8_lossy(&buf[..n]).into_owned(),
        )),
        Err(_) => None,
    }
}

fn publishers<T: gpsdr_ipc_types::Message>(client: &Bus, service: &str) -> usize {
    let name = ServiceName::new(service).unwrap();
    client
        .node()
        .service_builder(&name)
        .publish_subscribe::<T>()
        .open()
        .unwrap_or_else(|e| panic!("{service} does not exist at READY=1: {e:?}"))
        .dynamic_config()
        .number_of_publishers()
}

/// Runs `cmd` under the protocol; `check` looks at the bus right after READY=1.
fn protocol(name: &str, mut cmd: Command, bus: &TestBus, check: impl Fn(&Bus)) {
    let sock_path = bus.dir.join("notify.sock");
    let sock = UnixDatagram::bind(&sock_path).unwrap();
    sock.set_read_timeout(Some(Duration::from_secs(20)))
        .unwrap();
    let started = Instant::now();
    let mut child = cmd
        .env("NOTIFY_SOCKET", &sock_path)
        .env("WATCHDOG_USEC", WATCHDOG.as_micros().to_string())
        .env(
            "GPSDR_TEST_STALL_MAIN_LOOP_AFTER_MS",
            STALL_AFTER.as_millis().to_string(),
        )
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let (_, first) = recv(&sock).expect("a first notification");
    assert!(
        first.starts_with("READY=1"),
        "{name}: first message {first:?}"
    );
    check(&Bus::open("notify-test", &bus.bus_config()).unwrap());

    // Pings until the stall, then none.
    sock.set_read_timeout(Some(WATCHDOG * 2)).unwrap();
    let mut pings = Vec::new();
    while let Some((t, m)) = recv(&sock) {
        assert_eq!(m, "WATCHDOG=1", "{name}");
        pings.push(t);
        if t.duration_since(started) > STALL_AFTER + WATCHDOG * 3 {
            break;
        }
    }
    let silent_for = pings.last().map(|t| t.elapsed());
    let _ = child.kill();
    let _ = child.wait();
    let max_gap = pings
        .windows(2)
        .map(|w| (w[1] - w[0]).as_secs_f64())
        .fold(0.0f64, f64::max);
    println!(
        "{name}: {} pings before the stall, largest gap {:.0} ms (watchdog {} ms), then silent for {:?}",
        pings.len(),
        max_gap * 1e3,
        WATCHDOG.as_millis(),
        silent_for
    );
    assert!(
        pings.len() >= 8,
        "{name}: {} pings before the stall",
        pings.len()
    );
    assert!(
        max_gap <= WATCHDOG.as_secs_f64() / 2.0,
        "{name}: a gap of {max_gap:.3} s between pings, more than WATCHDOG_USEC / 2"
    );
    let last = pings.last().unwrap().duration_since(started);
    assert!(
        last < STALL_AFTER + WATCHDOG / 2,
        "{name}: pings went on {last:?} after start, past the stall at {STALL_AFTER:?}"
    );
    assert!(
        silent_for.is_some_and(|s| s >= WATCHDOG * 2),
        "{name}: no ping for two watchdog periods after the stall"
    );
}

#[test]
fn gpsdrd_speaks_the_protocol() {
    let bus = TestBus::new("notifyd");
    let cfg = gpsdrd_config(&bus, &common::rav4());
    let mut cmd = bus.cmd(Path::new(env!("CARGO_BIN_EXE_gpsdrd")));
    cmd.arg("--config").arg(&cfg);
    protocol("gpsdrd", cmd, &bus, |client| {
        assert_eq!(publishers::<PoseV1>(client, FUSION_POSE.spec.name), 1);
        assert_eq!(publishers::<StatusV1>(client, FUSION_STATUS.spec.name), 1);
    });
}

#[test]
fn gpsdr_gps_speaks_the_protocol_while_its_receiver_is_missing() {
    let bus = TestBus::new("notifyg");
    let cfg = bus.dir.join("gpsdr-gps.toml");
    std::fs::write(&cfg, "[serial]\ndevice = \"/nonexistent/gps0\"\n").unwrap();
    let mut cmd = bus.cmd(workspace_exe("gpsdr-gps", "gpsdr-gps"));
    cmd.arg("--config").arg(&cfg);
    protocol("gpsdr-gps", cmd, &bus, |client| {
        assert_eq!(publishers::<GpsFixV1>(client, GPS_FIX.spec.name), 1);
    });
}

#[test]
fn gpsdr_can_speaks_the_protocol_while_its_interface_is_missing() {
    let bus = TestBus::new("notifyc");
    let cfg = bus.dir.join("gpsdr-can.toml");
    std::fs::write(
        &cfg,
        format!(
            "[can]\ninterface = \"gpsdrnone0\"\nmapping = {:?}\n",
            common::rav4().join("mapping.toml")
        ),
    )
    .unwrap();
    let mut cmd = bus.cmd(workspace_exe("gpsdr-can", "gpsdr-can"));
    cmd.arg("--config").arg(&cfg);
    protocol("gpsdr-can", cmd, &bus, |client| {
        assert_eq!(publishers::<GyroSampleV1>(client, CAN_GYRO.spec.name), 1);
        assert_eq!(publishers::<WheelSampleV1>(client, CAN_WHEEL.spec.name), 1);
    });
}
