//! Shared by gpsdr-gps's process tests: a private bus per test, the process with its
//! log lines, pty pairs.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use gpsdr_decode::nmea_line::with_checksum;
use gpsdr_ipc_types::iceoryx2::node::NodeView;
use gpsdr_ipc_types::iceoryx2::prelude::*;
use gpsdr_ipc_types::{BusConfig, GpsFixV1, TopicSubscriber};
use gpsdr_test_support::{Proc, TestBus};
use serialport::TTYPort;

pub const GPS: &str = env!("CARGO_BIN_EXE_gpsdr-gps");
pub const WAIT: Duration = Duration::from_secs(20);

/// One test's bus (gpsdr-test-support's), with gpsdr-gps started on it.
pub struct Env {
    pub bus: TestBus,
    pub dir: PathBuf,
}

impl Env {
    pub fn new(test: &str) -> Env {
        let bus = TestBus::new(test);
        let dir = bus.dir.clone();
        Env { bus, dir }
    }

    pub fn bus_config(&self) -> BusConfig {
        self.bus.bus_config()
    }

    pub fn iceoryx2_config(&self) -> Config {
        let mut cfg = Config::default();
        cfg.global.prefix = FileName::new(self.bus.prefix.as_bytes()).unwrap();
        cfg.global.set_root_path(
            &gpsdr_ipc_types::iceoryx2::prelude::Path::new(self.bus.root.as_bytes()).unwrap(),
        );
        cfg
    }

    /// Alive and dead iceoryx2 nodes on this test's bus, by name.
    pub fn nodes(&self) -> (Vec<String>, usize) {
        let mut alive = Vec::new();
        let mut dead = 0;
        Node::<ipc::Service>::list(&self.iceoryx2_config(), |s| {
            match s {
                NodeState::Alive(a) => alive.push(
                    a.details()
                        .as_ref()
                        .map(|d| d.name().to_string())
                        .unwrap_or_default(),
                ),
                NodeState::Dead(_) => dead += 1,
                _ => {}
            }
            CallbackProgression::Continue
        })
        .unwrap();
        (alive, dead)
    }

    /// gpsdr-gps on `device` (a pty), fast reads and back-off; `extra` config lines appended.
    pub fn start(&self, device: &Path) -> Daemon {
        self.start_with(device, "baud = 4800\n", &[])
    }

    /// `serial`: more `[serial]` keys (the baud among them).
    pub fn start_with(&self, device: &Path, serial: &str, args: &[&str]) -> Daemon {
        let cfg = self.dir.join("gps.toml");
        std::fs::write(
            &cfg,
            format!(
                "[serial]\ndevice = {:?}\nread_timeout_ms = 20\nreopen_backoff_min_ms = 50\nreopen_backoff_max_ms = 200\n{serial}",
                device.display().to_string()
            ),
        )
        .unwrap();
        let mut all = vec!["--config", cfg.to_str().unwrap()];
        all.extend_from_slice(args);
        self.spawn(&all)
    }

    /// gpsdr-gps with these arguments on this test's bus; its log lines are echoed.
    pub fn spawn(&self, args: &[&str]) -> Daemon {
        Proc::spawn("gpsdr-gps", self.bus.cmd(GPS).args(args)).waiting(WAIT)
    }
}

/// gpsdr-gps, its log read line by line.
pub type Daemon = Proc;

pub fn receive(sub: &TopicSubscriber<GpsFixV1>, n: usize) -> Vec<GpsFixV1> {
    let end = Instant::now() + WAIT;
    let mut got = Vec::new();
    while got.len() < n {
        assert!(Instant::now() < end, "{} of {n} fixes arrived", got.len());
        match sub.receive().unwrap() {
            Some(f) => got.push(f),
            None => std::thread::sleep(Duration::from_millis(5)),
        }
    }
    got
}

/// A pty pair whose fds a child does not inherit (serialport opens them without
/// O_CLOEXEC; a daemon holding the master itself would never see the hang-up).
pub fn pty_pair() -> (TTYPort, TTYPort) {
    use std::os::fd::AsRawFd;
    let (m, s) = TTYPort::pair().unwrap();
    for fd in [m.as_raw_fd(), s.as_raw_fd()] {
        // SAFETY: fcntl on fds we own.
        assert_eq!(
            unsafe { libc::fcntl(fd, libc::F_SETFD, libc::FD_CLOEXEC) },
            0
        );
    }
    (m, s)
}

pub fn link(target: &Path, link: &Path) {
    let tmp = link.with_extension("new");
    std::fs::remove_file(&tmp).ok();
    std::os::unix::fs::symlink(target, &tmp).unwrap();
    std::fs::rename(&tmp, link).unwrap();
}

/// Epoch `k`: 12:35:(10+k) UTC on 1994-03-23 at 48°(7.038+k/1000)' N, 11°31.5' E.
pub fn epoch(k: u32) -> String {
    let mins = format!("{:.3}", 7.038 + f64::from(k) / 1000.0);
    let gga = with_checksum(&format!(
        "GPGGA,1235{:02}.00,480{mins},N,01131.500,E,1,{:02},0.9,545.4,M,46.9,M,,",
        10 + k,
        5 + k
    ));
    let rmc = with_checksum(&format!(
        "GPRMC,1235{:02}.00,A,480{mins},N,01131.500,E,022.4,084.4,230394,003.1,W",
        10 + k
    ));
    format!("{gga}\r\n{rmc}\r\n")
}
