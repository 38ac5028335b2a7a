//! `gpsdr-gps` as a process, reading a real pseudo-terminal, with this test as its
//! subscriber in another process over iceoryx2 (a private prefix and root per test).
//! The NMEA is written here and each fix is checked field by field against the values
//! the sentences carry, computed here by hand.

use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{Receiver, channel};
use std::time::{Duration, Instant};

use gpsdr_decode::nmea_line::with_checksum;
use gpsdr_ipc_types::clock::monotonic_now;
use gpsdr_ipc_types::gps_fix::gps_fix_valid as v;
use gpsdr_ipc_types::iceoryx2::node::NodeView;
use gpsdr_ipc_types::iceoryx2::prelude::*;
use gpsdr_ipc_types::services::GPS_FIX;
use gpsdr_ipc_types::{Bus, BusConfig, GpsFixV1, TopicSubscriber};
use serialport::{SerialPort, TTYPort};

const GPS: &str = env!("CARGO_BIN_EXE_gpsdr-gps");
const WAIT: Duration = Duration::from_secs(20);

struct Env {
    prefix: String,
    root: String,
    dir: PathBuf,
}

impl Env {
    fn new(test: &str) -> Env {
        let id = std::process::id();
        let dir = std::env::temp_dir().join(format!("gpsdr-gpstest-{id}-{test}"));
        std::fs::create_dir_all(&dir).unwrap();
        Env {
            prefix: format!("gpsdrg{id}{test}_"),
            root: format!("/tmp/gpsdr-gpstest-iox-{id}-{test}/"),
            dir,
        }
    }

    fn bus_config(&self) -> BusConfig {
        BusConfig {
            prefix: Some(self.prefix.clone()),
            root: Some(self.root.clone()),
        }
    }

    fn iceoryx2_config(&self) -> Config {
        let mut cfg = Config::default();
        cfg.global.prefix = FileName::new(self.prefix.as_bytes()).unwrap();
        cfg.global.set_root_path(
            &gpsdr_ipc_types::iceoryx2::prelude::Path::new(self.root.as_bytes()).unwrap(),
        );
        cfg
    }

    /// Alive and dead iceoryx2 nodes on this test's bus, by name.
    fn nodes(&self) -> (Vec<String>, usize) {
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

    fn start(&self, device: &Path) -> Daemon {
        let cfg = self.dir.join("gps.toml");
        std::fs::write(
            &cfg,
            format!(
                "[serial]\ndevice = {:?}\nbaud = 4800\nread_timeout_ms = 20\nreopen_backoff_min_ms = 50\nreopen_backoff_max_ms = 200\n",
                device.display().to_string()
            ),
        )
        .unwrap();
        let mut child = Command::new(GPS)
            .args(["--config", cfg.to_str().unwrap()])
            .env("GPSDR_IOX2_PREFIX", &self.prefix)
            .env("GPSDR_IOX2_ROOT", &self.root)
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

struct Daemon {
    child: Child,
    log: Receiver<String>,
}

impl Daemon {
    /// The first log line containing `what`, waiting for it.
    fn wait_log(&self, what: &str) -> String {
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
    fn stop(mut self) -> String {
        // SAFETY: kill(2) on our own child's pid.
        assert_eq!(
            unsafe { libc::kill(self.child.id() as i32, libc::SIGTERM) },
            0
        );
        let exit = self.wait_log("exit: ");
        let st = self.child.wait().unwrap();
        assert!(st.success(), "gpsdr-gps exited with {st}");
        exit
    }
}

/// `key=value` from a summary line.
fn field(line: &str, key: &str) -> String {
    line.split_whitespace()
        .find_map(|w| w.strip_prefix(&format!("{key}=")))
        .unwrap_or_else(|| panic!("no {key} in {line}"))
        .to_owned()
}

fn num(line: &str, key: &str) -> u64 {
    field(line, key).parse().unwrap()
}

/// Epoch `k`: 12:35:(10+k) UTC on 1994-03-23 at 48°(7.038+k/1000)' N, 11°31.5' E.
fn epoch(k: u32) -> String {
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

fn check_fix(f: &GpsFixV1, k: u32, seq: u64, window: (i64, i64)) {
    let kf = f64::from(k);
    assert_eq!(f.header.seq, seq, "seq of epoch {k}");
    assert_eq!(f.header.source, 1, "GPS_READER");
    assert_eq!(f.header.source_instance, 0);
    let t_rx = f.header.t_receive_ns;
    assert!(
        (window.0..=window.1).contains(&t_rx),
        "epoch {k}: receive time {t_rx} outside the write window {window:?}"
    );
    assert_eq!(
        f.header.t_valid_ns,
        t_rx - 200_000_000,
        "the default latency, 0.2 s"
    );
    assert!(f.header.t_publish_ns >= t_rx);
    let all = v::UTC | v::LAT_LON | v::ALT_MSL | v::SPEED | v::COURSE | v::HDOP | v::NUM_SATS;
    assert_eq!(f.valid_mask, all, "epoch {k}");
    // 1994-03-23 12:35:(10+k) UTC
    assert_eq!(f.utc_ns, (764_426_110 + i64::from(k)) * 1_000_000_000);
    assert!((f.lat_deg - (48.0 + (7.038 + kf / 1000.0) / 60.0)).abs() < 1e-9);
    assert!((f.lon_deg - (11.0 + 31.5 / 60.0)).abs() < 1e-9);
    assert!((f.alt_msl_m - 545.4).abs() < 1e-4);
    assert!((f.speed_mps - 22.4 * 1852.0 / 3600.0).abs() < 1e-4);
    assert!((f.course_deg - 84.4).abs() < 1e-4);
    assert_eq!(f.hdop, 0.9);
    assert_eq!(u32::from(f.num_sats_used), 5 + k);
    assert_eq!(f.fix_quality, 1);
}

fn receive(sub: &TopicSubscriber<GpsFixV1>, n: usize) -> Vec<GpsFixV1> {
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

/// Writes the epochs, 60 ms apart; returns the monotonic window of each write.
fn write_epochs(master: &mut TTYPort, ks: std::ops::Range<u32>) -> Vec<(i64, i64)> {
    let mut w = Vec::new();
    for k in ks {
        let t0 = monotonic_now().as_ns();
        master.write_all(epoch(k).as_bytes()).unwrap();
        master.flush().unwrap();
        std::thread::sleep(Duration::from_millis(60));
        w.push((t0, monotonic_now().as_ns()));
    }
    w
}

/// A pty pair whose fds a child does not inherit (serialport opens them without
/// O_CLOEXEC; a daemon holding the master itself would never see the hang-up).
fn pty_pair() -> (TTYPort, TTYPort) {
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

fn link(target: &Path, link: &Path) {
    let tmp = link.with_extension("new");
    std::fs::remove_file(&tmp).ok();
    std::os::unix::fs::symlink(target, &tmp).unwrap();
    std::fs::rename(&tmp, link).unwrap();
}

#[test]
fn fixes_arrive_field_by_field_and_garbage_is_counted_not_fatal() {
    let env = Env::new("garbage");
    let (mut master, slave) = pty_pair();
    let dev = env.dir.join("gps0");
    link(Path::new(slave.name().as_deref().unwrap()), &dev);
    // The subscriber starts first: start order does not matter.
    let bus = Bus::open("gps-test-sub", &env.bus_config()).unwrap();
    let sub = bus.subscriber(GPS_FIX).unwrap();
    let d = env.start(&dev);
    d.wait_log("device opened");

    let mut windows = write_epochs(&mut master, 0..2);
    // Garbage between epochs: binary noise, a bad checksum, a cut-off sentence, an
    // over-long line, an unused sentence.
    let mut bad = with_checksum("GPGGA,123511.00,4807.039,N,01131.500,E,1,06,0.9,545.4,M,46.9,M,,");
    bad.replace_range(bad.len() - 2.., "00");
    master.write_all(&[0xFF, 0x00, 0x81, 0xC3, b'\n']).unwrap();
    master.write_all(format!("{bad}\r\n").as_bytes()).unwrap();
    master.write_all(b"$GPRMC,1235\r\n").unwrap();
    master
        .write_all(format!("${}\r\n", "A".repeat(150)).as_bytes())
        .unwrap();
    master
        .write_all(format!("{}\r\n", with_checksum("GPGSV,1,1,01,07,79,048,42")).as_bytes())
        .unwrap();
    windows.extend(write_epochs(&mut master, 2..6));

    let fixes = receive(&sub, 6);
    for (k, f) in fixes.iter().enumerate() {
        check_fix(f, k as u32, k as u64, windows[k]);
    }
    std::thread::sleep(Duration::from_millis(400));
    assert!(sub.receive().unwrap().is_none(), "no fix from the garbage");

    let exit = d.stop();
    assert_eq!(num(&exit, "fixes"), 6, "{exit}");
    assert_eq!(num(&exit, "used"), 12, "{exit}");
    assert_eq!(num(&exit, "bad_checksum"), 1, "{exit}");
    assert_eq!(num(&exit, "non_ascii"), 1, "{exit}");
    assert_eq!(num(&exit, "too_long"), 1, "{exit}");
    assert_eq!(num(&exit, "skipped"), 1, "{exit}");
    assert_eq!(num(&exit, "rejected"), 4, "{exit}");
    assert_eq!(field(&exit, "last_outage_s"), "none");
    // SIGTERM ended it cleanly: its node is gone, none is left dead.
    let (alive, dead) = env.nodes();
    assert_eq!((alive, dead), (vec!["gps-test-sub".to_owned()], 0));
    drop(slave);
}

#[test]
fn unplugged_receiver_is_reopened_and_the_stream_resumes() {
    let env = Env::new("unplug");
    let (mut master, slave) = pty_pair();
    let dev = env.dir.join("gps0");
    link(Path::new(slave.name().as_deref().unwrap()), &dev);
    let d = env.start(&dev);
    d.wait_log("device opened");
    let bus = Bus::open("gps-test-sub", &env.bus_config()).unwrap();
    let sub = bus.subscriber(GPS_FIX).unwrap();
    // Half an epoch, then the device vanishes: the partial line is dropped, not merged.
    let w = write_epochs(&mut master, 0..3);
    for (k, f) in receive(&sub, 3).iter().enumerate() {
        check_fix(f, k as u32, k as u64, w[k]);
    }
    master.write_all(b"$GPGGA,123513.00,48").unwrap();
    std::thread::sleep(Duration::from_millis(100));
    let t_unplug = Instant::now();
    drop(master);
    drop(slave);
    d.wait_log("device gone");
    std::thread::sleep(Duration::from_millis(500));

    // Replugged: a new pty behind the same stable name.
    let (mut master, slave) = pty_pair();
    link(Path::new(slave.name().as_deref().unwrap()), &dev);
    let back = d.wait_log("device back after");
    let gone_s: f64 = field(&back, "gone_s").trim_matches('"').parse().unwrap();
    assert!(
        gone_s >= 0.5 && gone_s <= t_unplug.elapsed().as_secs_f64(),
        "gone_s {gone_s}: {back}"
    );
    let w = write_epochs(&mut master, 3..6);
    let fixes = receive(&sub, 3);
    for (i, f) in fixes.iter().enumerate() {
        check_fix(f, 3 + i as u32, 3 + i as u64, w[i]);
    }
    let exit = d.stop();
    assert_eq!(num(&exit, "fixes"), 6, "{exit}");
    assert_eq!(num(&exit, "opens"), 2, "{exit}");
    assert_eq!(num(&exit, "partial_lines_dropped"), 1, "{exit}");
    assert_eq!(num(&exit, "rejected"), 0, "{exit}");
    let outage: f64 = field(&exit, "last_outage_s").parse().unwrap();
    assert!((outage - gone_s).abs() < 0.002, "{exit}");
    drop(slave);
}
