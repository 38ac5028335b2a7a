//! The real sensor processes replaying a drive folder's logs.

use std::path::Path;
use std::process::{Child, Command, Stdio};

use crate::{TestBus, workspace_exe};

/// `gpsdr-can --replay DRIVE/can.log --speed SPEED` on `bus` with the drive's mapping
/// (the pace of a replayed drive); its output discarded.
pub fn can_replay(bus: &TestBus, drive: &Path, speed: &str) -> Child {
    can_replay_cmd(bus, drive, speed).spawn().unwrap()
}

/// The command [`can_replay`] runs.
fn can_replay_cmd(bus: &TestBus, drive: &Path, speed: &str) -> Command {
    let can_cfg = bus.write(
        "gpsdr-can.toml",
        &format!("[can]\nmapping = {:?}\n", drive.join("mapping.toml")),
    );
    let mut cmd = bus.cmd(workspace_exe("gpsdr-can", "gpsdr-can"));
    cmd.arg("--config")
        .arg(&can_cfg)
        .arg("--replay")
        .arg(drive.join("can.log"))
        .args(["--speed", speed])
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    cmd
}

/// `gpsdr-gps --replay LOG --speed SPEED` on `bus` (speed 0: its fixes ahead of the
/// poses, paced by them); its output discarded.
pub fn gps_replay(bus: &TestBus, log: &Path, speed: &str) -> Child {
    gps_replay_cmd(bus, log, speed).spawn().unwrap()
}

/// The command [`gps_replay`] runs.
fn gps_replay_cmd(bus: &TestBus, log: &Path, speed: &str) -> Command {
    let mut cmd = bus.cmd(workspace_exe("gpsdr-gps", "gpsdr-gps"));
    cmd.arg("--replay")
        .arg(log)
        .args(["--speed", speed])
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    cmd
}

/// Both sensor processes replaying `drive`: CAN at `can_speed` (the pace), GPS at 0.
/// Returns (CAN, GPS).
pub fn sensor_replays(bus: &TestBus, drive: &Path, can_speed: &str) -> (Child, Child) {
    let can = can_replay(bus, drive, can_speed);
    (can, gps_replay(bus, &drive.join("gps.tnmea"), "0"))
}

/// Both sensor processes replaying `drive` at `speed` on one drive clock (`--sync
/// SYNC`), GPS started first, as the two replays of a field drive are run by hand.
/// Returns (CAN, GPS).
pub fn synced_replays(bus: &TestBus, drive: &Path, speed: &str, sync: &Path) -> (Child, Child) {
    let gps = gps_replay_cmd(bus, &drive.join("gps.tnmea"), speed)
        .arg("--sync")
        .arg(sync)
        .spawn()
        .unwrap();
    let can = can_replay_cmd(bus, drive, speed)
        .arg("--sync")
        .arg(sync)
        .spawn()
        .unwrap();
    (can, gps)
}
