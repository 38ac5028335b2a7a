//! A live gpsdr on a private iceoryx2 bus, as separate processes: a simulated drive with
//! a tunnel, `gpsdr-gps --replay` and `gpsdr-can --replay` for its GPS and CAN, `gpsdrd`, and `gpsdr sub fusion/pose
//! --format json` recording every pose. Shared by the consumer tests (nmea-out with gpsd,
//! the Python reader).
#![allow(dead_code)]

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::thread::JoinHandle;

pub use gpsdr_test_support::TestBus;
use gpsdr_test_support::{is_ci, synced_replays, wait_for_line, workspace_exes};

pub const GPSDR: &str = env!("CARGO_BIN_EXE_gpsdr");

/// The simulated window: `gpsdr sim --scenario demo --seed 1 --from 120 --duration 80`.
/// The demo's tunnel runs from 150.88 s to 190.88 s on the scenario's clock, 2024-05-02
/// from 00:00:00 UTC.
pub const SIM_FROM_S: &str = "120";
pub const SIM_DURATION_S: &str = "80";

/// `None` after a loud skip line naming the test; a panic with the same text under CI.
pub fn skip_or_fail(tag: &str, test: &str, why: &str) -> Option<std::convert::Infallible> {
    let msg = format!("{tag}: {test}: {why}");
    if is_ci() {
        panic!("{msg} (under CI=true this fails: tests/run installs it)");
    }
    eprintln!("!! {msg}");
    eprintln!("!! {tag}: {test} did NOT run");
    None
}

/// `gpsdrd`, `gpsdr-gps` and `gpsdr-can`, built once per test binary.
pub fn daemon_exes() -> (PathBuf, PathBuf, PathBuf) {
    let mut e = workspace_exes(&[
        ("gpsdr-daemon", "gpsdrd"),
        ("gpsdr-gps", "gpsdr-gps"),
        ("gpsdr-can", "gpsdr-can"),
    ])
    .into_iter();
    (e.next().unwrap(), e.next().unwrap(), e.next().unwrap())
}

/// Sends SIGTERM (the processes' clean exit) and waits.
pub fn terminate(child: &mut Child) -> std::process::ExitStatus {
    let _ = Command::new("kill")
        .arg("-TERM")
        .arg(child.id().to_string())
        .status();
    child.wait().unwrap()
}

/// Starts a process that reads the pose bus (after its ports are open), e.g. a consumer.
pub struct Recorder {
    pub child: Child,
    lines: JoinHandle<Vec<String>>,
}

impl Recorder {
    /// Starts `cmd` with stdout recorded line by line; returns once stderr shows `ready`.
    pub fn start(mut cmd: Command, ready: &str) -> Recorder {
        let mut child = cmd
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("spawning {cmd:?}: {e}"));
        wait_for_line(child.stderr.take().unwrap(), ready);
        let out = BufReader::new(child.stdout.take().unwrap());
        let lines = std::thread::spawn(move || out.lines().map_while(Result::ok).collect());
        Recorder { child, lines }
    }

    /// SIGTERM, then every line it printed.
    pub fn stop(mut self) -> (std::process::ExitStatus, Vec<String>) {
        let st = terminate(&mut self.child);
        (st, self.lines.join().unwrap())
    }
}

/// The simulated drive, gpsdrd and the two publishers.
pub struct Drive {
    pub folder: PathBuf,
    daemon: Child,
    gps: Child,
    can: Child,
}

impl Drive {
    /// Simulates the drive into the bus's folder (consumers start after this, before `run`).
    pub fn simulate(bus: &TestBus) -> PathBuf {
        let folder = bus.dir.join("drive");
        let out = Command::new(GPSDR)
            .args(["sim", "--scenario", "demo", "--seed", "1", "--from"])
            .arg(SIM_FROM_S)
            .arg("--duration")
            .arg(SIM_DURATION_S)
            .arg("--out")
            .arg(&folder)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "gpsdr sim: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        folder
    }

    /// Starts gpsdrd, `gpsdr-can --replay` at `speed` times real time and
    /// `gpsdr-gps --replay`.
    pub fn start(bus: &TestBus, folder: &Path, speed: &str) -> Drive {
        let (gpsdrd, _, _) = daemon_exes();
        let cfg = bus.dir.join("gpsdrd.toml");
        // The Hyundai's yaw rate comes on a 0.01 deg/s grid (ESP12). The default merge
        // (arrival order), as a car's daemon runs.
        std::fs::write(
            &cfg,
            format!(
                "[vehicle]\nid = \"sim\"\nmapping = {:?}\n[core]\nyaw_lsb_dps = 0.01\n\
                 [calibration]\npath = \"\"\n",
                folder.join("mapping.toml")
            ),
        )
        .unwrap();
        let daemon = bus
            .cmd(&gpsdrd)
            .arg("--config")
            .arg(&cfg)
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        // The real sensor processes replaying the folder's logs at `speed` on one drive
        // clock, as a car's sensors share one time. (GPS paced by the poses, `--speed 0`,
        // ran up to 4 fixes ahead of the gyro, more than the core holds a fix for:
        // docs/RELIABILITY.md, issue 30 item 3.)
        let (can, gps) = synced_replays(bus, folder, speed, &bus.dir.join("drive.clock"));
        Drive {
            folder: folder.to_owned(),
            daemon,
            gps,
            can,
        }
    }

    /// Waits for the drive's end (the CAN publisher exits), then stops gpsdrd.
    pub fn finish(mut self) {
        assert!(self.can.wait().unwrap().success(), "CAN publisher");
        let _ = self.gps.wait();
        // Leave the consumers time to take the last poses.
        std::thread::sleep(std::time::Duration::from_millis(500));
        assert!(terminate(&mut self.daemon).success(), "gpsdrd on SIGTERM");
    }
}

/// `gpsdr sub fusion/pose --format json`, recording.
pub fn start_pose_recorder(bus: &TestBus) -> Recorder {
    let mut c = bus.cmd(GPSDR);
    c.args(["sub", "fusion/pose", "--format", "json"]);
    Recorder::start(c, "waiting on")
}

/// Parses JSON lines.
pub fn json_lines(lines: &[String]) -> Vec<serde_json::Value> {
    lines
        .iter()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("not JSON ({e}): {l}")))
        .collect()
}
