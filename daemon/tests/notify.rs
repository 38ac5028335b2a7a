//! systemd's notify protocol, without systemd: `gpsdrd` with `$NOTIFY_SOCKET` pointing at
//! a datagram socket this test owns and `$WATCHDOG_USEC` set.
//!
//! - `READY=1` comes once the pose service exists with the daemon's publisher in it;
//! - `WATCHDOG=1` comes at least every `WATCHDOG_USEC / 2`;
//! - when the main loop is stalled (the test hook `GPSDR_TEST_STALL_MAIN_LOOP_AFTER_MS`)
//!   the pings stop, so systemd would restart the service.

mod common;

use std::os::unix::net::UnixDatagram;
use std::path::Path;
use std::process::Stdio;
use std::time::{Duration, Instant};

use common::procs::TestBus;
use gpsdr_ipc_types::iceoryx2::prelude::*;
use gpsdr_ipc_types::services::FUSION_POSE;
use gpsdr_ipc_types::{Bus, BusConfig, PoseV1};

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

#[test]
fn ready_after_the_services_exist_watchdog_from_the_main_loop_and_silent_when_it_stalls() {
    let bus = TestBus::new("notify");
    let sock_path = bus.dir.join("notify.sock");
    let sock = UnixDatagram::bind(&sock_path).unwrap();
    sock.set_read_timeout(Some(Duration::from_secs(20)))
        .unwrap();
    let drive = common::rav4();
    let cfg = bus.dir.join("gpsdrd.toml");
    std::fs::write(
        &cfg,
        format!(
            "[vehicle]\nid = \"rav4\"\nmapping = {:?}\n",
            drive.join("mapping.toml")
        ),
    )
    .unwrap();
    let started = Instant::now();
    let mut daemon = bus
        .cmd(Path::new(env!("CARGO_BIN_EXE_gpsdrd")))
        .arg("--config")
        .arg(&cfg)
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
    assert!(first.starts_with("READY=1"), "first message: {first:?}");
    // Now a subscriber sees the pose service, and the daemon's publisher in it.
    let bus_cfg = BusConfig {
        prefix: Some(bus.prefix.clone()),
        root: Some(bus.root.to_string_lossy().into_owned()),
    };
    let client = Bus::open("notify-test", &bus_cfg).unwrap();
    let name = ServiceName::new(FUSION_POSE.spec.name).unwrap();
    let pose = client
        .node()
        .service_builder(&name)
        .publish_subscribe::<PoseV1>()
        .open()
        .expect("the pose service exists at READY=1");
    assert_eq!(
        pose.dynamic_config().number_of_publishers(),
        1,
        "the daemon's pose publisher is there"
    );

    // Pings until the stall, then none.
    sock.set_read_timeout(Some(WATCHDOG * 2)).unwrap();
    let mut pings = Vec::new();
    while let Some((t, m)) = recv(&sock) {
        assert_eq!(m, "WATCHDOG=1");
        pings.push(t);
        if t.duration_since(started) > STALL_AFTER + WATCHDOG * 3 {
            break;
        }
    }
    let silent_for = pings.last().map(|t| t.elapsed());
    let _ = daemon.kill();
    let _ = daemon.wait();
    let gaps: Vec<f64> = pings
        .windows(2)
        .map(|w| (w[1] - w[0]).as_secs_f64())
        .collect();
    let max_gap = gaps.iter().fold(0.0f64, |a, &g| a.max(g));
    println!(
        "{} pings before the stall, largest gap {:.0} ms (watchdog {} ms), then silent for {:?}",
        pings.len(),
        max_gap * 1e3,
        WATCHDOG.as_millis(),
        silent_for
    );
    assert!(
        pings.len() >= 8,
        "{} pings in the {} s before the stall",
        pings.len(),
        STALL_AFTER.as_secs()
    );
    assert!(
        max_gap <= WATCHDOG.as_secs_f64() / 2.0,
        "a gap of {max_gap:.3} s between pings, more than WATCHDOG_USEC / 2"
    );
    let last = pings.last().unwrap().duration_since(started);
    assert!(
        last < STALL_AFTER + WATCHDOG / 2,
        "pings went on {last:?} after start, past the stall at {STALL_AFTER:?}"
    );
    assert!(
        silent_for.is_some_and(|s| s >= WATCHDOG * 2),
        "no ping for two watchdog periods after the stall"
    );
}
