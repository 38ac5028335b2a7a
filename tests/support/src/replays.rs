//! The real sensor processes replaying a drive folder's logs.

use std::path::Path;
use std::process::{Child, Stdio};

use crate::{TestBus, workspace_exe};

/// `gpsdr-can --replay DRIVE/can.log --speed SPEED` on `bus` with the drive's mapping
/// (the pace of a replayed drive); its output discarded.
pub fn can_replay(bus: &TestBus, drive: &Path, speed: &str) -> Child {
    let can_cfg = bus.write(
        "gpsdr-can.toml",
        &format!("[can]\nmapping = {:?}\n", drive.join("mapping.toml")),
    );
    bus.cmd(workspace_exe("gpsdr-can", "gpsdr-can"))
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
    bus.cmd(workspace_exe("gpsdr-gps", "gpsdr-gps"))
        .arg("--replay")
        .arg(log)
        .args(["--speed", speed])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

/// Both sensor processes replaying `drive`: CAN at `can_speed` (the pace), GPS at 0.
/// Returns (CAN, GPS).
pub fn sensor_replays(bus: &TestBus, drive: &Path, can_speed: &str) -> (Child, Child) {
    let can = can_replay(bus, drive, can_speed);
    (can, gps_replay(bus, &drive.join("gps.tnmea"), "0"))
}
