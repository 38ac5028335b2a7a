//! What gpsdr's integration tests share, so no test file copies its harness:
//!
//! - [`repo`] and [`data`]: the workspace root and a path under `tests/data/`, found from
//!   this crate's own place in the workspace; [`scratch`]: a fresh temporary folder;
//! - [`TestBus`]: a private iceoryx2 bus (prefix and root) and a scratch folder per test,
//!   both removed on drop, so parallel tests never share a bus;
//! - [`Proc`]: a spawned process with its standard error read line by line;
//! - [`workspace_exes`]: binaries of other workspace packages, built once per test process;
//! - [`sensor_replays`]: gpsdr-can and gpsdr-gps replaying a drive folder on a bus
//!   ([`synced_replays`]: both at one speed on one drive clock);
//! - small readers of log lines ([`field`], [`num`], [`wait_for_line`]), [`is_ci`] and
//!   [`runs_or_skips`].
//!
//! It depends on nothing by default; the `ipc` feature adds [`TestBus::bus_config`]
//! (gpsdr-ipc-types, so iceoryx2).

mod bus;
mod exes;
mod lines;
mod proc;
mod replays;

pub use bus::TestBus;
pub use exes::{built_exe, target_dir, workspace_exe, workspace_exes};
pub use lines::{field, first_line_containing, num, wait_for_line};
pub use proc::{Proc, signal};
pub use replays::{can_replay, gps_replay, sensor_replays, synced_replays};

use std::path::{Path, PathBuf};

/// The workspace root (this crate is `tests/support` in it).
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .nth(2)
        .expect("tests/support sits two levels below the workspace root")
        .to_path_buf()
}

/// A path under the workspace's `tests/data/`.
pub fn data(rel: &str) -> PathBuf {
    repo().join("tests/data").join(rel)
}

/// A fresh, empty scratch folder for the test `name` (this process's own: its id is in
/// the name) under the temporary directory; what was there is removed.
pub fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gpsdr-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The files a simulated drive folder holds (`gpsdr sim --out DIR`, `gpsdr_sim::run`).
pub const SIM_FOLDER_FILES: [&str; 8] = [
    "truth.csv",
    "scenario.toml",
    "gps.nmea",
    "gps.tnmea",
    "can.log",
    "mapping.toml",
    "hyundai_can.dbc",
    "LICENSE.opendbc",
];

/// True when the environment says this is CI (`CI=true` or `CI=1`): a test whose tool
/// is missing must then fail, not skip.
pub fn is_ci() -> bool {
    matches!(std::env::var("CI").as_deref(), Ok("true") | Ok("1"))
}

/// Whether a test that needs a tool (or a privilege) runs: `true` when `ok`. Otherwise
/// a failure under CI (where the tool must be there: tests/run installs it), and
/// elsewhere a loud named skip line `MARKER TEST: WHY` on stderr and `false`.
pub fn runs_or_skips(ok: bool, marker: &str, test: &str, why: &str) -> bool {
    if ok {
        return true;
    }
    let msg = format!("{marker} {test}: {why}");
    assert!(!is_ci(), "{msg} (under CI=true this fails)");
    eprintln!("{msg}");
    false
}
