//! The RAV4 minute live through the real processes with `gpsdr-gps` on a real
//! pseudo-terminal: `gpsdr-can --replay` of the drive's CAN log (its stamps moved onto
//! this machine's monotonic clock), `gpsdrd` in its default live merge, `gpsdr sub` of
//! the poses and the status, and the test writing the drive's u-blox NMEA to the pty at
//! the drive's pace, each epoch through a fault function that may change, repeat or
//! drop it.
//!
//! The time base: a live `gpsdr-gps` stamps a fix with the monotonic time its first
//! byte was read, minus its configured latency (`docs/time.md`); the CAN replay stamps
//! each sample with its log time. The log is shifted so its first frame is "now"; the
//! replay then runs `delta` behind (its start-up, measured from the first poses as
//! `gyro_t_publish_ns - t_receive_ns`); each epoch is written at its logged receive time
//! plus that, and gpsdr-gps's latency is the drive folders' 0.2 s plus `delta`. So
//! every fix gets the time of validity `gpsdr replay` gives it, on the CAN clock.

use std::io::{BufRead, BufReader, Write};
use std::os::fd::AsRawFd;
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Stdio};
use std::sync::mpsc::channel;
use std::time::{Duration, Instant};

use gpsdr_decode::nmea_line::with_checksum;
use gpsdr_ipc_types::clock::monotonic_now;

use super::procs::{gpsdr_exe, gpsdrd_config, pose_sub};
use gpsdr_test_support::{Proc, TestBus, signal, wait_for_line, workspace_exe};

/// How long a process's log line may take to come.
const LOG_WAIT: Duration = Duration::from_secs(30);

/// One pose as `gpsdr sub --format json` prints it (the fields the fault tests read).
#[derive(Clone, Debug)]
pub struct PoseRec {
    pub seq: u64,
    pub t_valid_ns: i64,
    pub t_receive_ns: i64,
    pub gyro_t_publish_ns: i64,
    pub utc_ns: i64,
    pub lat_deg: f64,
    pub lon_deg: f64,
    pub vel_east_mps: f64,
    pub vel_north_mps: f64,
    pub speed_mps: f64,
    pub heading_deg: f64,
    pub drms_m: f64,
    pub age_gps_ns: i64,
    pub valid_mask: u32,
    pub flags: u32,
    pub fusion_mode: u8,
    /// A number in the line was null (`gpsdr sub` prints NaN and infinities so).
    pub has_null: bool,
}

fn has_null(v: &serde_json::Value) -> bool {
    match v {
        serde_json::Value::Null => true,
        serde_json::Value::Array(a) => a.iter().any(has_null),
        serde_json::Value::Object(o) => o.values().any(has_null),
        _ => false,
    }
}

impl PoseRec {
    pub fn parse(line: &str) -> PoseRec {
        let v: serde_json::Value =
            serde_json::from_str(line).unwrap_or_else(|e| panic!("{e}: {line}"));
        let f = |k: &str| v[k].as_f64().unwrap_or(f64::NAN);
        let i = |x: &serde_json::Value| x.as_i64().unwrap_or(0);
        PoseRec {
            seq: v["header"]["seq"].as_u64().unwrap_or(0),
            t_valid_ns: i(&v["header"]["t_valid_ns"]),
            t_receive_ns: i(&v["header"]["t_receive_ns"]),
            gyro_t_publish_ns: i(&v["gyro_t_publish_ns"]),
            utc_ns: i(&v["utc_ns"]),
            lat_deg: f("lat_deg"),
            lon_deg: f("lon_deg"),
            vel_east_mps: f("vel_east_mps"),
            vel_north_mps: f("vel_north_mps"),
            speed_mps: f("speed_mps"),
            heading_deg: f("heading_deg"),
            drms_m: f("drms_m"),
            age_gps_ns: i(&v["age_gps_ns"]),
            valid_mask: v["valid_mask"].as_u64().unwrap_or(0) as u32,
            flags: v["flags"].as_u64().unwrap_or(0) as u32,
            fusion_mode: v["fusion_mode"].as_u64().unwrap_or(255) as u8,
            has_null: has_null(&v),
        }
    }
}

/// One receiver cycle of the log: its receive time (boot clock, s) and its sentences
/// (without `$`, checksum or line end: the bodies, to edit).
#[derive(Clone, Debug)]
pub struct Epoch {
    pub t_boot_s: f64,
    pub bodies: Vec<String>,
}

impl Epoch {
    /// The bytes a receiver sends for these bodies.
    pub fn bytes(bodies: &[String]) -> Vec<u8> {
        bodies
            .iter()
            .flat_map(|b| format!("{}\r\n", with_checksum(b)).into_bytes())
            .collect()
    }
}

fn stamp(line: &str) -> Option<(f64, &str)> {
    let rest = line.strip_prefix('(')?;
    let (t, rest) = rest.split_once(')')?;
    Some((t.parse().ok()?, rest.trim_start()))
}

/// The drive's NMEA epochs (a GGA starts one).
pub fn epochs(drive: &Path) -> Vec<Epoch> {
    let text = std::fs::read_to_string(drive.join("gps.tnmea")).unwrap();
    let mut out: Vec<Epoch> = Vec::new();
    for (t, s) in text.lines().filter_map(stamp) {
        let body = s
            .strip_prefix('$')
            .and_then(|b| b.split('*').next())
            .unwrap()
            .to_owned();
        if body.contains("GGA") || out.is_empty() {
            out.push(Epoch {
                t_boot_s: t,
                bodies: vec![body],
            });
        } else {
            out.last_mut().unwrap().bodies.push(body);
        }
    }
    out
}

/// The first CAN frame's stamp (boot clock, s): the drive's time 0.
pub fn can_t0_s(drive: &Path) -> f64 {
    let text = std::fs::read_to_string(drive.join("can.log")).unwrap();
    text.lines().find_map(stamp).unwrap().0
}

/// Field `i` (0: the address) of a sentence body.
pub fn field(body: &str, i: usize) -> &str {
    body.split(',').nth(i).unwrap_or("")
}

fn set_field(body: &str, i: usize, value: &str) -> String {
    let mut f: Vec<&str> = body.split(',').collect();
    f[i] = value;
    f.join(",")
}

fn ddmm(deg: f64, int_digits: usize, decimals: usize) -> String {
    let d = deg.trunc();
    let m = (deg - d) * 60.0;
    format!(
        "{:0w$}{:0mw$.decimals$}",
        d as i64,
        m,
        w = int_digits,
        mw = decimals + 3
    )
}

fn parse_ddmm(s: &str, int_digits: usize) -> f64 {
    let d: f64 = s[..int_digits].parse().unwrap();
    let m: f64 = s[int_digits..].parse().unwrap();
    d + m / 60.0
}

/// The sentence with its position moved `east_m`, `north_m` (GGA and RMC; others as they are).
pub fn displaced(body: &str, east_m: f64, north_m: f64) -> String {
    let (lat_i, ns_i) = if body[2..].starts_with("GGA") {
        (2, 3)
    } else if body[2..].starts_with("RMC") {
        (3, 4)
    } else {
        return body.to_owned();
    };
    let (lat_s, lon_s) = (field(body, lat_i), field(body, lat_i + 2));
    let decimals = lat_s.split('.').nth(1).map_or(0, str::len);
    let lat_sign = if field(body, ns_i) == "S" { -1.0 } else { 1.0 };
    let lon_sign = if field(body, ns_i + 2) == "W" {
        -1.0
    } else {
        1.0
    };
    let lat = lat_sign * parse_ddmm(lat_s, 2);
    let lon = lon_sign * parse_ddmm(lon_s, 3);
    const R: f64 = 6_378_137.0;
    let lat2 = lat + (north_m / R).to_degrees();
    let lon2 = lon + (east_m / (R * lat.to_radians().cos())).to_degrees();
    let b = set_field(body, lat_i, &ddmm(lat2.abs(), 2, decimals));
    set_field(&b, lat_i + 2, &ddmm(lon2.abs(), 3, decimals))
}

/// The sentence with its UTC time of day moved by `hours` (GGA and RMC).
pub fn utc_shifted_hours(body: &str, hours: i64) -> String {
    if !(body[2..].starts_with("GGA") || body[2..].starts_with("RMC")) {
        return body.to_owned();
    }
    let t = field(body, 1);
    let h: i64 = t[..2].parse().unwrap();
    set_field(
        body,
        1,
        &format!("{:02}{}", (h + hours).rem_euclid(24), &t[2..]),
    )
}

/// Horizontal distance between two positions, m (flat earth: fine over a few km).
pub fn distance_m(lat1: f64, lon1: f64, lat2: f64, lon2: f64) -> f64 {
    let (e, n) = enu_m(lat1, lon1, lat2, lon2);
    e.hypot(n)
}

/// (east, north) of the second position from the first, m.
pub fn enu_m(lat1: f64, lon1: f64, lat2: f64, lon2: f64) -> (f64, f64) {
    const R: f64 = 6_378_137.0;
    let n = (lat2 - lat1).to_radians() * R;
    let e = (lon2 - lon1).to_radians() * R * lat1.to_radians().cos();
    (e, n)
}

/// The drive's truth (boot clock): position at `t_boot_s`, interpolated.
pub struct Truth(Vec<(f64, f64, f64)>);

impl Truth {
    pub fn load(drive: &Path) -> Truth {
        let text = std::fs::read_to_string(drive.join("truth.csv")).unwrap();
        Truth(
            text.lines()
                .skip(1)
                .filter_map(|l| {
                    let mut f = l.split(',');
                    Some((
                        f.next()?.parse().ok()?,
                        f.next()?.parse().ok()?,
                        f.next()?.parse().ok()?,
                    ))
                })
                .collect(),
        )
    }

    pub fn at(&self, t_boot_s: f64) -> Option<(f64, f64)> {
        let i = self.0.partition_point(|r| r.0 <= t_boot_s);
        if i == 0 || i >= self.0.len() {
            return None;
        }
        let (a, b) = (self.0[i - 1], self.0[i]);
        let w = (t_boot_s - a.0) / (b.0 - a.0);
        Some((a.1 + w * (b.1 - a.1), a.2 + w * (b.2 - a.2)))
    }
}

/// A pseudo-terminal: the test writes the master; gpsdr-gps opens `slave_path`.
/// The test keeps the slave open too (raw, never read), so the line never hangs up.
struct Pty {
    master: std::fs::File,
    _slave: std::fs::File,
    slave_path: PathBuf,
}

fn open_pty() -> Pty {
    let master = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .custom_flags(libc::O_NOCTTY)
        .open("/dev/ptmx")
        .unwrap();
    let fd = master.as_raw_fd();
    let mut name = [0 as libc::c_char; 128];
    // SAFETY: fd is our open ptmx; `name` is a writable buffer of the given length.
    unsafe {
        assert_eq!(libc::grantpt(fd), 0);
        assert_eq!(libc::unlockpt(fd), 0);
        assert_eq!(libc::ptsname_r(fd, name.as_mut_ptr(), name.len()), 0);
    }
    // SAFETY: ptsname_r wrote a NUL-terminated string into `name`.
    let slave_path = PathBuf::from(
        unsafe { std::ffi::CStr::from_ptr(name.as_ptr()) }
            .to_str()
            .unwrap(),
    );
    let slave = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .custom_flags(libc::O_NOCTTY)
        .open(&slave_path)
        .unwrap();
    // SAFETY: termios calls on the slave fd we own; `t` is fully written by tcgetattr.
    unsafe {
        let mut t: libc::termios = std::mem::zeroed();
        assert_eq!(libc::tcgetattr(slave.as_raw_fd(), &mut t), 0);
        libc::cfmakeraw(&mut t);
        assert_eq!(libc::tcsetattr(slave.as_raw_fd(), libc::TCSANOW, &t), 0);
    }
    Pty {
        master,
        _slave: slave,
        slave_path,
    }
}

/// `key=N` in a log line.
pub fn num(line: &str, key: &str) -> i64 {
    line.split_whitespace()
        .find_map(|w| w.strip_prefix(&format!("{key}=")))
        .unwrap_or_else(|| panic!("no {key} in {line}"))
        .trim_matches('"')
        .parse()
        .unwrap_or_else(|e| panic!("{key} in {line}: {e}"))
}

/// What the fault function gets for each epoch of the drive.
pub struct EpochCtx<'a> {
    /// Index in the drive's epochs.
    pub k: usize,
    /// Drive time of the epoch, s (from the first CAN frame).
    pub t_s: f64,
    pub all: &'a [Epoch],
}

/// One epoch as written to the pty.
#[derive(Clone, Debug)]
pub struct Written {
    pub k: usize,
    pub t_s: f64,
    /// Monotonic time just before the write, ns.
    pub mono_ns: i64,
    pub bodies: Vec<String>,
}

/// What a live drive gave.
pub struct DriveRun {
    pub poses: Vec<PoseRec>,
    pub statuses: Vec<serde_json::Value>,
    pub written: Vec<Written>,
    /// Epochs not written: gpsdr-gps was not reading yet.
    pub skipped_at_start: usize,
    /// Data clock = boot clock + shift.
    pub shift_ns: i64,
    /// The CAN replay's lag behind its stamps at start (median of its first poses), ns.
    pub delta_ns: i64,
    /// The lag's range over the run, ns (its schedule restarts after stalls).
    pub delta_range_ns: (i64, i64),
    /// gpsdr-gps's configured latency, ns.
    pub latency_ns: i64,
    pub t0_boot_s: f64,
    pub gps_exit: String,
    pub daemon_exit: String,
}

impl DriveRun {
    /// Drive time of a pose, s.
    pub fn t_s(&self, p: &PoseRec) -> f64 {
        (p.t_valid_ns - self.shift_ns) as f64 * 1e-9 - self.t0_boot_s
    }

    /// Boot-clock time of a data-clock time.
    pub fn boot_s(&self, t_ns: i64) -> f64 {
        (t_ns - self.shift_ns) as f64 * 1e-9
    }

    /// (index of the pose after it, drive time of the fix, the epoch written for it)
    /// for each fix the daemon fed the core, seen as the pose's GPS age dropping. The
    /// epoch: the one whose write time minus gpsdr-gps's latency is the fix's time of
    /// validity (within 50 ms: the read follows the write at once).
    pub fn fixes(&self) -> Vec<(usize, f64, Option<&Written>)> {
        let mut out = Vec::new();
        let mut last_age = i64::MAX;
        for (i, p) in self.poses.iter().enumerate() {
            let has = p.valid_mask & gpsdr_ipc_types::pose::pose_valid::AGE_GPS != 0;
            if has && p.age_gps_ns < last_age {
                let t_valid_ns = p.t_valid_ns - p.age_gps_ns;
                let w = self
                    .written
                    .iter()
                    .min_by_key(|w| (w.mono_ns - self.latency_ns - t_valid_ns).abs())
                    .filter(|w| (w.mono_ns - self.latency_ns - t_valid_ns).abs() < 50_000_000);
                out.push((i, self.t_s(p) - p.age_gps_ns as f64 * 1e-9, w));
            }
            last_age = if has { p.age_gps_ns } else { i64::MAX };
        }
        out
    }

    /// Horizontal error of a pose against truth, m (None without a position).
    pub fn error_m(&self, truth: &Truth, p: &PoseRec) -> Option<f64> {
        if p.valid_mask & gpsdr_ipc_types::pose::pose_valid::POSITION == 0 {
            return None;
        }
        let (lat, lon) = truth.at(self.boot_s(p.t_valid_ns))?;
        Some(distance_m(lat, lon, p.lat_deg, p.lon_deg))
    }

    /// Largest step of the pose beyond its own velocity between consecutive poses, m,
    /// over drive times [from_s, to_s): what a correction or reset moves it at once.
    pub fn max_jump_m(&self, from_s: f64, to_s: f64) -> (f64, f64) {
        (1..self.poses.len())
            .filter(|&i| (from_s..to_s).contains(&self.t_s(&self.poses[i])))
            .map(|i| (self.step_m(i), self.t_s(&self.poses[i])))
            .fold((0.0, f64::NAN), |a, b| if b.0 > a.0 { b } else { a })
    }

    /// The pose's step beyond its velocity from the pose before (at index `i`), m.
    pub fn step_m(&self, i: usize) -> f64 {
        let pos = gpsdr_ipc_types::pose::pose_valid::POSITION;
        if i == 0 {
            return 0.0;
        }
        let (a, b) = (&self.poses[i - 1], &self.poses[i]);
        if a.valid_mask & b.valid_mask & pos == 0 {
            return 0.0;
        }
        let dt = (b.t_valid_ns - a.t_valid_ns) as f64 * 1e-9;
        let (e, n) = enu_m(a.lat_deg, a.lon_deg, b.lat_deg, b.lon_deg);
        (e - b.vel_east_mps * dt).hypot(n - b.vel_north_mps * dt)
    }

    /// Largest gap between consecutive poses on the data clock, s, and poses with a null.
    pub fn stream_figures(&self) -> (f64, usize) {
        let gap = self
            .poses
            .windows(2)
            .map(|w| (w[1].t_valid_ns - w[0].t_valid_ns) as f64 * 1e-9)
            .fold(0.0, f64::max);
        (gap, self.poses.iter().filter(|p| p.has_null).count())
    }

    /// The last status message `gpsdr sub fusion/status` printed.
    pub fn last_status(&self) -> &serde_json::Value {
        self.statuses.last().expect("a status message")
    }
}

/// `gpsdr sub SERVICE --format json` on `bus`, its lines collected by a thread (and
/// each passed to `each` as it comes).
fn json_sub(
    bus: &TestBus,
    service: &str,
    mut each: impl FnMut(&str) + Send + 'static,
) -> (Child, std::thread::JoinHandle<Vec<String>>) {
    let mut sub = if service == "fusion/pose" {
        pose_sub(bus, "json", None)
    } else {
        let mut c = bus
            .cmd(gpsdr_exe())
            .args(["sub", service, "--format", "json", "--timeout-s", "300"])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        wait_for_line(c.stderr.take().unwrap(), "waiting on");
        c
    };
    let out = BufReader::new(sub.stdout.take().unwrap());
    let h = std::thread::spawn(move || {
        out.lines()
            .map_while(Result::ok)
            .inspect(|l| each(l))
            .collect()
    });
    (sub, h)
}

/// SIGKILLs the test's children if the test fails half way (nothing else would end them).
struct Reaper(Vec<u32>);

impl Drop for Reaper {
    fn drop(&mut self) {
        if std::thread::panicking() {
            for pid in &self.0 {
                let _ = std::process::Command::new("kill")
                    .args(["-KILL", &pid.to_string()])
                    .status();
            }
        }
    }
}

/// Runs the RAV4 minute's first `end_s` seconds live; `fault` gives the bodies written
/// for each epoch (empty: nothing is sent that second). Returns when every process has
/// exited cleanly (asserted).
pub fn run_drive(
    name: &str,
    end_s: f64,
    mut fault: impl FnMut(&EpochCtx, &Epoch) -> Vec<String>,
) -> DriveRun {
    let drive = super::rav4();
    let bus = TestBus::new(name);
    // Built (if need be) before the clock matters.
    let can_exe = workspace_exe("gpsdr-can", "gpsdr-can");
    let gps_exe = workspace_exe("gpsdr-gps", "gpsdr-gps");
    let t0 = can_t0_s(&drive);
    let all = epochs(&drive);

    // gpsdrd, its default live merge; poses and status subscribed first.
    let cfg = gpsdrd_config(&bus, &drive);
    // The poses as they come (the CAN replay's lag), and all of them kept by the thread.
    let (pose_tx, pose_rx) = channel::<PoseRec>();
    let (mut pose_sub, pose_lines) = json_sub(&bus, "fusion/pose", move |l| {
        let _ = pose_tx.send(PoseRec::parse(l));
    });
    let (mut status_sub, status_lines) = json_sub(&bus, "fusion/status", |_| {});
    let mut reaper = Reaper(vec![pose_sub.id(), status_sub.id()]);
    let mut cmd = bus.cmd(Path::new(env!("CARGO_BIN_EXE_gpsdrd")));
    cmd.arg("--config").arg(&cfg);
    let daemon = Proc::spawn("gpsdrd", &mut cmd).waiting(LOG_WAIT);
    reaper.0.push(daemon.child.id());
    daemon.wait_log("gpsdrd started");

    // The CAN log up to end_s, its stamps shifted so that its first frame is now.
    let now_ns = monotonic_now().as_ns();
    let shift_ns = now_ns - (t0 * 1e9).round() as i64;
    let log = std::fs::read_to_string(drive.join("can.log")).unwrap();
    let mut shifted = String::with_capacity(log.len());
    for l in log.lines() {
        match stamp(l) {
            Some((t, rest)) if t - t0 < end_s => {
                let ns = (t * 1e9).round() as i64 + shift_ns;
                shifted.push_str(&format!(
                    "({}.{:06}) {rest}\n",
                    ns / 1_000_000_000,
                    (ns % 1_000_000_000) / 1000
                ));
            }
            Some(_) => {}
            None => {
                shifted.push_str(l);
                shifted.push('\n');
            }
        }
    }
    let can_log = bus.dir.join("can.log");
    std::fs::write(&can_log, shifted).unwrap();
    let can_cfg = bus.dir.join("gpsdr-can.toml");
    std::fs::write(
        &can_cfg,
        format!("[can]\nmapping = {:?}\n", drive.join("mapping.toml")),
    )
    .unwrap();
    let mut can = bus
        .cmd(&can_exe)
        .arg("--config")
        .arg(&can_cfg)
        .arg("--replay")
        .arg(&can_log)
        .args(["--speed", "1"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    reaper.0.push(can.id());
    let first: Vec<PoseRec> = (0..40)
        .map(|_| {
            pose_rx
                .recv_timeout(Duration::from_secs(30))
                .expect("the first poses")
        })
        .collect();
    let mut lags: Vec<i64> = first
        .iter()
        .map(|p| p.gyro_t_publish_ns - p.t_receive_ns)
        .collect();
    lags.sort_unstable();
    let delta_ns = lags[lags.len() / 2];
    let latency_ms = 200 + (delta_ns + 500_000) / 1_000_000;
    assert!(
        (0..=2000).contains(&latency_ms),
        "the CAN replay started {delta_ns} ns behind its log: more than gpsdr-gps's latency can take"
    );

    // gpsdr-gps on the pty, its latency the drive's 0.2 s plus the replay's lag.
    let pty = open_pty();
    let dev = bus.dir.join("gps0");
    std::os::unix::fs::symlink(&pty.slave_path, &dev).unwrap();
    let gps_cfg = bus.dir.join("gpsdr-gps.toml");
    std::fs::write(
        &gps_cfg,
        format!(
            "[serial]\ndevice = {:?}\nbaud = 115200\nread_timeout_ms = 20\n[fix]\nlatency_ms = {latency_ms}\n",
            dev.display().to_string()
        ),
    )
    .unwrap();
    let mut cmd = bus.cmd(&gps_exe);
    cmd.arg("--config").arg(&gps_cfg);
    let gps = Proc::spawn("gpsdr-gps", &mut cmd).waiting(LOG_WAIT);
    reaper.0.push(gps.child.id());
    gps.wait_log("device opened");

    // The NMEA at the drive's pace, through the fault.
    let mut master = &pty.master;
    let mut written = Vec::new();
    let mut skipped_at_start = 0;
    let mut delta_range = (delta_ns, delta_ns);
    for (k, e) in all.iter().enumerate() {
        let t_s = e.t_boot_s - t0;
        if t_s >= end_s {
            break;
        }
        let due_ns = (e.t_boot_s * 1e9).round() as i64 + shift_ns + delta_ns;
        let now = monotonic_now().as_ns();
        if now > due_ns + 100_000_000 {
            skipped_at_start += 1;
            continue;
        }
        if due_ns > now {
            std::thread::sleep(Duration::from_nanos((due_ns - now) as u64));
        }
        let bodies = fault(&EpochCtx { k, t_s, all: &all }, e);
        let mono_ns = monotonic_now().as_ns();
        if !bodies.is_empty() {
            master.write_all(&Epoch::bytes(&bodies)).unwrap();
            master.flush().unwrap();
        }
        written.push(Written {
            k,
            t_s,
            mono_ns,
            bodies,
        });
        for p in pose_rx.try_iter() {
            let d = p.gyro_t_publish_ns - p.t_receive_ns;
            delta_range = (delta_range.0.min(d), delta_range.1.max(d));
        }
    }

    // The CAN replay ends by itself once the daemon used its last sample.
    let end = Instant::now() + Duration::from_secs(60);
    let can_ok = loop {
        if let Some(st) = can.try_wait().unwrap() {
            break st.success();
        }
        assert!(Instant::now() < end, "the CAN replay did not end");
        std::thread::sleep(Duration::from_millis(50));
    };
    let gps_exit = gps.terminate("exit: ");
    let daemon_exit = daemon.terminate("exit on");
    signal(pose_sub.id(), "TERM");
    signal(status_sub.id(), "TERM");
    let _ = pose_sub.wait();
    let _ = status_sub.wait();
    let poses: Vec<PoseRec> = pose_lines
        .join()
        .unwrap()
        .iter()
        .map(|l| PoseRec::parse(l))
        .collect();
    for p in pose_rx.try_iter() {
        let d = p.gyro_t_publish_ns - p.t_receive_ns;
        delta_range = (delta_range.0.min(d), delta_range.1.max(d));
    }
    let statuses = status_lines
        .join()
        .unwrap()
        .iter()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert!(can_ok, "gpsdr-can --replay exit status");
    drop(pty);
    DriveRun {
        poses,
        statuses,
        written,
        skipped_at_start,
        shift_ns,
        delta_ns,
        delta_range_ns: delta_range,
        latency_ns: latency_ms * 1_000_000,
        t0_boot_s: t0,
        gps_exit,
        daemon_exit,
    }
}
