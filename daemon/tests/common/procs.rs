//! Real processes on a private iceoryx2 bus, for the multi-process tests.

use std::io::BufRead;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

/// One test's bus: its own iceoryx2 prefix and root, and a scratch directory.
pub struct TestBus {
    pub prefix: String,
    pub root: PathBuf,
    pub dir: PathBuf,
}

impl TestBus {
    pub fn new(name: &str) -> Self {
        let pid = std::process::id();
        let dir = std::env::temp_dir().join(format!("gpsdrd-test-{name}-{pid}"));
        std::fs::create_dir_all(&dir).unwrap();
        TestBus {
            prefix: format!("gpsdrt{pid}{}_", &name[..3]),
            root: dir.join("iox2"),
            dir,
        }
    }

    /// A gpsdrd config in the scratch directory for the drive's car (vehicle `rav4`, no
    /// calibration file): its path.
    pub fn gpsdrd_config(&self, drive: &Path) -> PathBuf {
        let cfg = self.dir.join("gpsdrd.toml");
        std::fs::write(
            &cfg,
            format!(
                "[vehicle]\nid = \"rav4\"\nmapping = {:?}\n[calibration]\npath = \"\"\n",
                drive.join("mapping.toml")
            ),
        )
        .unwrap();
        cfg
    }

    /// `exe` on this bus, standard input closed.
    pub fn cmd(&self, exe: &Path) -> Command {
        let mut c = Command::new(exe);
        c.env("GPSDR_IOX2_PREFIX", &self.prefix)
            .env("GPSDR_IOX2_ROOT", &self.root)
            .stdin(Stdio::null());
        c
    }
}

impl Drop for TestBus {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
        if let Ok(entries) = std::fs::read_dir("/dev/shm") {
            for e in entries.flatten() {
                if e.file_name().to_string_lossy().starts_with(&self.prefix) {
                    let _ = std::fs::remove_file(e.path());
                }
            }
        }
    }
}

/// A binary of another package of the workspace, built (if this test run did not
/// build it) into the same target directory as gpsdrd.
pub fn workspace_exe(package: &str, bin: &str) -> PathBuf {
    let debug = PathBuf::from(env!("CARGO_BIN_EXE_gpsdrd"))
        .parent()
        .unwrap()
        .to_path_buf();
    let exe = debug.join(bin);
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let st = Command::new(cargo)
        .args(["build", "-q", "-p", package, "--bin", bin])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .status()
        .unwrap();
    assert!(st.success() && exe.is_file(), "building {bin}");
    exe
}

/// `gpsdr` from gpsdr-cli.
pub fn gpsdr_exe() -> PathBuf {
    workspace_exe("gpsdr-cli", "gpsdr")
}

/// `gpsdr-can --replay LOG --speed SPEED` on `bus` with the drive's mapping (the pace of
/// a replayed drive); its output discarded.
pub fn can_replay(bus: &TestBus, drive: &Path, speed: &str) -> Child {
    let can_cfg = bus.dir.join("gpsdr-can.toml");
    std::fs::write(
        &can_cfg,
        format!("[can]\nmapping = {:?}\n", drive.join("mapping.toml")),
    )
    .unwrap();
    bus.cmd(&workspace_exe("gpsdr-can", "gpsdr-can"))
        .arg("--config")
        .arg(&can_cfg)
        .arg("--replay")
        .arg(drive.join("can.log"))
        .args(["--speed", speed])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

/// `gpsdr-gps --replay LOG --speed SPEED` on `bus` (speed 0: its fixes ahead of the
/// poses, paced by them); its output discarded.
pub fn gps_replay(bus: &TestBus, log: &Path, speed: &str) -> Child {
    bus.cmd(&workspace_exe("gpsdr-gps", "gpsdr-gps"))
        .arg("--replay")
        .arg(log)
        .args(["--speed", speed])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

/// The real sensor processes replaying a drive folder's logs on `bus`: CAN at
/// `can_speed` (the pace), GPS at 0. Returns (CAN, GPS).
pub fn sensor_replays(bus: &TestBus, drive: &Path, can_speed: &str) -> (Child, Child) {
    let can = can_replay(bus, drive, can_speed);
    (can, gps_replay(bus, &drive.join("gps.tnmea"), "0"))
}

/// `gpsdr sub fusion/pose --format FORMAT` on `bus` (300 s at most, `-n N` if given),
/// returned once it waits on the service; its standard output is piped.
pub fn pose_sub(bus: &TestBus, format: &str, n: Option<usize>) -> Child {
    let mut cmd = bus.cmd(&gpsdr_exe());
    cmd.args([
        "sub",
        "fusion/pose",
        "--format",
        format,
        "--timeout-s",
        "300",
    ]);
    if let Some(n) = n {
        cmd.arg("-n").arg(n.to_string());
    }
    let mut sub = cmd
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    first_line_containing(
        &mut std::io::BufReader::new(sub.stderr.take().unwrap()),
        "waiting on",
    );
    sub
}

/// Reads lines until one contains `what`.
pub fn first_line_containing(r: &mut impl BufRead, what: &str) {
    let mut line = String::new();
    loop {
        line.clear();
        assert!(r.read_line(&mut line).unwrap() > 0, "EOF before {what:?}");
        if line.contains(what) {
            return;
        }
    }
}

/// Sends `sig` (TERM, INT, KILL) to `pid` with kill(1).
pub fn kill(pid: u32, sig: &str) {
    let st = Command::new("kill")
        .arg(format!("-{sig}"))
        .arg(pid.to_string())
        .status()
        .unwrap();
    assert!(st.success());
}
