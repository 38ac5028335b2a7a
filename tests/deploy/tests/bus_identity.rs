//! Who may publish on gpsdr's bus (docs/SECURITY.md), with real processes under real
//! uids (`setpriv --reuid --regid --clear-groups`; numeric ids, nothing is added to
//! /etc/passwd):
//!
//! - `gpsdrd` runs as the gpsdr identity; a process of another uid cannot publish into
//!   any of the five services, nor can one in gpsdr's group, and it cannot overwrite the
//!   bus's iceoryx2 management file in /dev/shm (which iceoryx2 makes 0666);
//! - a consumer with the gpsdr identity subscribes;
//! - an untrusted reader gets the NMEA of `gpsdr nmea-out --pty-group`, and only with
//!   that group.
//!
//! Needs root to switch uids: under `CI=true` not being root fails, elsewhere a named skip.
#![allow(clippy::disallowed_macros)]

use std::io::Read;
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use gpsdr_test_support::{TestBus, data, runs_or_skips, workspace_exes};

const GPSDR_UID: u32 = 64_550;
const OTHER_UID: u32 = 64_551;
const NMEA_GID: u32 = 64_552;
const SERVICES: [&str; 5] = [
    "gps/fix",
    "can/wheel",
    "can/gyro",
    "fusion/pose",
    "fusion/status",
];

fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
}

fn may_run(test: &str) -> bool {
    let ok = is_root() && Command::new("setpriv").arg("--version").output().is_ok();
    runs_or_skips(
        ok,
        "IDENTITY-SKIP",
        test,
        "not root (or no setpriv): uids cannot be switched",
    )
}

/// gpsdrd and gpsdr, built if needed; copied where every uid may run them.
fn binaries(dir: &Path) -> (PathBuf, PathBuf) {
    let built = workspace_exes(&[("gpsdr-daemon", "gpsdrd"), ("gpsdr-cli", "gpsdr")]);
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let copied: Vec<PathBuf> = built
        .iter()
        .map(|b| {
            let to = bin.join(b.file_name().unwrap());
            std::fs::copy(b, &to).unwrap();
            to
        })
        .collect();
    (copied[0].clone(), copied[1].clone())
}

/// A test's bus (gpsdr-test-support's) with its root as systemd/tmpfiles.d makes it.
struct Setup {
    bus: TestBus,
    dir: PathBuf,
}

impl Setup {
    fn new(name: &str) -> Setup {
        let bus = TestBus::new(&format!("identity{name}"));
        let dir = bus.dir.clone();
        std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o755)).unwrap();
        // The bus's root: the gpsdr identity's, 0750, as systemd/tmpfiles.d makes it.
        let root = Path::new(&bus.root);
        std::fs::create_dir_all(root).unwrap();
        std::os::unix::fs::chown(root, Some(GPSDR_UID), Some(GPSDR_UID)).unwrap();
        std::fs::set_permissions(root, std::fs::Permissions::from_mode(0o750)).unwrap();
        Setup { bus, dir }
    }

    /// `exe args` as `uid` (primary group `gid`, supplementary `groups`), on this bus.
    fn cmd_as(&self, uid: u32, gid: u32, groups: &[u32], exe: &Path) -> Command {
        let mut c = Command::new("setpriv");
        c.arg(format!("--reuid={uid}"))
            .arg(format!("--regid={gid}"));
        if groups.is_empty() {
            c.arg("--clear-groups");
        } else {
            let g: Vec<String> = groups.iter().map(u32::to_string).collect();
            c.arg(format!("--groups={}", g.join(",")));
        }
        c.arg(exe);
        self.bus.env(&mut c).stdin(Stdio::null());
        c
    }
}

fn said(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
    .trim()
    .to_owned()
}

fn wait_for_file(pred: impl Fn() -> bool, limit: Duration) -> bool {
    let end = Instant::now() + limit;
    while Instant::now() < end {
        if pred() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    false
}

fn gpsdrd(s: &Setup, gpsdrd: &Path) -> Child {
    let state = s.dir.join("state");
    std::fs::create_dir_all(&state).unwrap();
    std::os::unix::fs::chown(&state, Some(GPSDR_UID), Some(GPSDR_UID)).unwrap();
    let cfg = s.dir.join("gpsdrd.toml");
    std::fs::write(
        &cfg,
        format!(
            "[vehicle]\nid = \"rav4\"\nmapping = {:?}\n[calibration]\npath = {:?}\n",
            data("rav4/drive/mapping.toml"),
            state.join("calibration.toml")
        ),
    )
    .unwrap();
    s.cmd_as(GPSDR_UID, GPSDR_UID, &[], gpsdrd)
        .arg("--config")
        .arg(&cfg)
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

#[test]
fn another_uid_cannot_publish_into_any_service_and_the_gpsdr_identity_subscribes() {
    if !may_run("another_uid_cannot_publish") {
        return;
    }
    let s = Setup::new("publish");
    let (gpsdrd_exe, gpsdr) = binaries(&s.dir);
    let mut daemon = gpsdrd(&s, &gpsdrd_exe);
    let mgmt = || -> Option<PathBuf> {
        s.bus.shm_files().into_iter().find(|p| {
            p.file_name()
                .unwrap()
                .to_string_lossy()
                .ends_with(".global_mgmt")
        })
    };
    assert!(
        wait_for_file(|| mgmt().is_some(), Duration::from_secs(20)),
        "gpsdrd made its bus"
    );
    // The gpsdr identity subscribes: the daemon's status comes once a second.
    let sub = s
        .cmd_as(GPSDR_UID, GPSDR_UID, &[], &gpsdr)
        .args([
            "sub",
            "fusion/status",
            "-n",
            "1",
            "--timeout-s",
            "20",
            "--format",
            "json",
        ])
        .output()
        .unwrap();
    assert!(
        sub.status.success(),
        "gpsdr sub as the gpsdr identity: {}",
        said(&sub)
    );
    assert!(String::from_utf8_lossy(&sub.stdout).contains("\"header\""));

    // Another uid, alone and as a member of gpsdr's group: no service takes its messages.
    let mut refused = Vec::new();
    for (who, gid, groups) in [
        ("another uid", OTHER_UID, vec![]),
        ("another uid in gpsdr's group", OTHER_UID, vec![GPSDR_UID]),
    ] {
        for svc in SERVICES {
            let o = s
                .cmd_as(OTHER_UID, gid, &groups, &gpsdr)
                .args(["pub-test", "--service", svc])
                .output()
                .unwrap();
            assert!(
                !o.status.success(),
                "{who} published into {svc}: {}",
                said(&o)
            );
            refused.push(format!(
                "{who}, {svc}: {}",
                said(&o).lines().last().unwrap_or("")
            ));
        }
    }
    for r in &refused {
        println!("refused: {r}");
    }
    // The management file iceoryx2 makes 0666: closed to others (ipc-types shm_guard).
    let m = mgmt().unwrap();
    let mode = std::fs::metadata(&m).unwrap().permissions().mode() & 0o777;
    let o = s
        .cmd_as(OTHER_UID, OTHER_UID, &[], Path::new("/bin/sh"))
        .arg("-c")
        .arg(format!("printf 'xxxxxxxxxxxxxxxx' > {}", m.display()))
        .output()
        .unwrap();
    println!(
        "{} is mode {mode:o}; another uid writing it: {}",
        m.display(),
        said(&o)
    );
    assert_eq!(
        mode, 0o600,
        "the management file is the gpsdr identity's alone"
    );
    assert!(
        !o.status.success(),
        "another uid overwrote the management file"
    );
    // The bus still works for the gpsdr identity.
    let sub = s
        .cmd_as(GPSDR_UID, GPSDR_UID, &[], &gpsdr)
        .args(["sub", "fusion/status", "-n", "1", "--timeout-s", "20"])
        .output()
        .unwrap();
    assert!(sub.status.success(), "after the attempts: {}", said(&sub));
    let _ = daemon.kill();
    let _ = daemon.wait();
}

#[test]
fn an_untrusted_reader_gets_nmea_through_the_bridge_and_only_with_its_group() {
    if !may_run("an_untrusted_reader") {
        return;
    }
    let s = Setup::new("bridge");
    let (_, gpsdr) = binaries(&s.dir);
    // The link where untrusted software looks: a directory every uid may enter.
    let public = s.dir.join("public");
    std::fs::create_dir_all(&public).unwrap();
    std::os::unix::fs::chown(&public, Some(GPSDR_UID), Some(GPSDR_UID)).unwrap();
    std::fs::set_permissions(&public, std::fs::Permissions::from_mode(0o755)).unwrap();
    let link = public.join("nmea0");
    let mut bridge = s
        .cmd_as(GPSDR_UID, GPSDR_UID, &[NMEA_GID], &gpsdr)
        .args(["nmea-out", "--rate", "5", "--pty-group"])
        .arg(NMEA_GID.to_string())
        .arg("--pty")
        .arg(&link)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    assert!(
        wait_for_file(|| link.exists(), Duration::from_secs(20)),
        "nmea-out made its pty"
    );
    // Poses for it to write (the test publisher stands in for gpsdrd here).
    let mut poses = s
        .cmd_as(GPSDR_UID, GPSDR_UID, &[], &gpsdr)
        .args(["pub-test", "-n", "400", "--interval-ms", "10"])
        .spawn()
        .unwrap();
    let read_as = |groups: &[u32]| -> Output {
        s.cmd_as(OTHER_UID, OTHER_UID, groups, Path::new("/usr/bin/timeout"))
            .arg("2")
            .arg("cat")
            .arg(&link)
            .output()
            .unwrap()
    };
    let with_group = read_as(&[NMEA_GID]);
    let without = read_as(&[]);
    let _ = poses.wait();
    let _ = bridge.kill();
    let _ = bridge.wait();
    let mut log = String::new();
    let _ = bridge.stderr.take().unwrap().read_to_string(&mut log);
    let text = String::from_utf8_lossy(&with_group.stdout);
    println!(
        "reader in the group: {} bytes, {} GGA; reader without: {}",
        text.len(),
        text.matches("GGA,").count(),
        said(&without)
    );
    assert!(
        text.contains("GGA,"),
        "the reader in the group got NMEA: {text:?}\n{log}"
    );
    assert!(
        said(&without).contains("Permission denied"),
        "the reader without the group was refused: {}",
        said(&without)
    );
}
