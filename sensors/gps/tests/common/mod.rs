//! Shared by gpsdr-gps's process tests: a private bus per test, the process with its
//! log lines, pty pairs.
#![allow(dead_code)]

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{Receiver, channel};
use std::time::{Duration, Instant};

use gpsdr_decode::nmea_line::with_checksum;
use gpsdr_ipc_types::iceoryx2::node::NodeView;
use gpsdr_ipc_types::iceoryx2::prelude::*;
use gpsdr_ipc_types::{BusConfig, GpsFixV1, TopicSubscriber};
use serialport::TTYPort;

pub const GPS: &str = env!("CARGO_BIN_EXE_gpsdr-gps");
pub const WAIT: Duration = Duration::from_secs(20);

pub struct Env {
    pub prefix: String,
    pub root: String,
    pub dir: PathBuf,
}

impl Env {
    pub fn new(test: &str) -> Env {
        let id = std::process::id();
        let dir = std::env::temp_dir().join(format!("gpsdr-gpstest-{id}-{test}"));
        std::fs::create_dir_all(&dir).unwrap();
        Env {
            prefix: format!("gpsdrg{id}{test}_"),
            root: format!("/tmp/gpsdr-gpstest-iox-{id}-{test}/"),
            dir,
        }
    }

    pub fn bus_config(&self) -> BusConfig {
        BusConfig {
            prefix: Some(self.prefix.clone()),
            root: Some(self.root.clone()),
        }
    }

    pub fn iceoryx2_config(&self) -> Config {
        let mut cfg = Config::default();
        cfg.global.prefix = FileName::new(self.prefix.as_bytes()).unwrap();
        cfg.global.set_root_path(
            &gpsdr_ipc_types::iceoryx2::prelude::Path::new(self.root.as_bytes()).unwrap(),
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
        let mut child = Command::new(GPS)
            .args(args)
            .env("GPSDR_IOX2_PREFIX", &self.prefix)
            .env("GPSDR_IOX2_ROOT", &self.root)
            .stdin(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let (tx, rx) = channel();
        let err = BufReader::new(child.stderr.take().unwrap());
        std::thread::spawn(move || {
            for l in err.lines().map_while(Result::ok) {
                eprintln!("[gpsdr-gps] {l}");
                if tx.send(l).is_err() {
                    break;
                }
            }
        });
        Daemon { child, log: rx }
    }
}

impl Drop for Env {
    fn drop(&mut self) {
        std::fs::remove_dir_all(&self.root).ok();
        std::fs::remove_dir_all(&self.dir).ok();
        for e in std::fs::read_dir("/dev/shm")
            .into_iter()
            .flatten()
            .flatten()
        {
            if e.file_name().to_string_lossy().starts_with(&self.prefix) {
                std::fs::remove_file(e.path()).ok();
            }
        }
    }
}

pub struct Daemon {
    pub child: Child,
    pub log: Receiver<String>,
}

impl Daemon {
    /// The first log line containing `what`, waiting for it.
    pub fn wait_log(&self, what: &str) -> String {
        let end = Instant::now() + WAIT;
        loop {
            let left = end.saturating_duration_since(Instant::now());
            match self.log.recv_timeout(left) {
                Ok(l) if l.contains(what) => return l,
                Ok(_) => {}
                Err(e) => panic!("no log line with {what:?} ({e})"),
            }
        }
    }

    /// SIGTERM, a clean exit, and its exit summary.
    /// Waits for the process to end by itself (a replay), with its exit line.
    pub fn finish(mut self, exit_line: &str) -> String {
        let exit = self.wait_log(exit_line);
        let st = self.child.wait().unwrap();
        assert!(st.success(), "gpsdr-gps exited with {st}");
        exit
    }

    pub fn stop(self) -> String {
        self.stop_with("exit: ")
    }

    /// SIGTERM, a clean exit, and the log line containing `exit_line`.
    pub fn stop_with(mut self, exit_line: &str) -> String {
        // SAFETY: kill(2) on our own child's pid.
        assert_eq!(
            unsafe { libc::kill(self.child.id() as i32, libc::SIGTERM) },
            0
        );
        let exit = self.wait_log(exit_line);
        let st = self.child.wait().unwrap();
        assert!(st.success(), "gpsdr-gps exited with {st}");
        exit
    }
}

/// `key=value` from a summary line.
pub fn field(line: &str, key: &str) -> String {
    line.split_whitespace()
        .find_map(|w| w.strip_prefix(&format!("{key}=")))
        .unwrap_or_else(|| panic!("no {key} in {line}"))
        .to_owned()
}

pub fn num(line: &str, key: &str) -> u64 {
    field(line, key).parse().unwrap()
}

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
