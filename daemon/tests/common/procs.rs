//! Real processes on a private iceoryx2 bus, for the multi-process tests (the bus, the
//! binaries and the sensor replays are gpsdr-test-support's).

use std::path::{Path, PathBuf};
use std::process::{Child, Stdio};

use gpsdr_test_support::{TestBus, wait_for_line, workspace_exe};

/// A gpsdrd config in the bus's scratch folder for the drive's car (vehicle `rav4`, no
/// calibration file): its path.
pub fn gpsdrd_config(bus: &TestBus, drive: &Path) -> PathBuf {
    bus.write(
        "gpsdrd.toml",
        &format!(
            "[vehicle]\nid = \"rav4\"\nmapping = {:?}\n[calibration]\npath = \"\"\n",
            drive.join("mapping.toml")
        ),
    )
}

/// `gpsdr` from gpsdr-cli.
pub fn gpsdr_exe() -> PathBuf {
    workspace_exe("gpsdr-cli", "gpsdr")
}

/// `gpsdr sub fusion/pose --format FORMAT` on `bus` (300 s at most, `-n N` if given),
/// returned once it waits on the service; its standard output is piped.
pub fn pose_sub(bus: &TestBus, format: &str, n: Option<usize>) -> Child {
    let mut cmd = bus.cmd(gpsdr_exe());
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
    wait_for_line(sub.stderr.take().unwrap(), "waiting on");
    sub
}
