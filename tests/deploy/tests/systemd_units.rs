//! The systemd units and their companions in `systemd/`, checked with systemd's own
//! tools (PID 1 here is not systemd, so nothing is started; the notify protocol is
//! tested on each binary directly, e.g. daemon/tests/notify.rs):
//!
//! - `systemd-analyze verify` on a copy of the units whose ExecStart points at the
//!   built binaries: no error and no warning;
//! - `systemd-analyze security --offline=true`: each unit's exposure at most 2.0;
//! - sysusers.d and tmpfiles.d applied to a scratch root: the gpsdr user and group
//!   exist and /run/gpsdr/iox2 is 0750 gpsdr:gpsdr;
//! - the udev rule: only a syntax check here (no udev on this machine).
//!
//! Without systemd-analyze: a failure under `CI=true` (tests/run installs systemd),
//! a loud named skip elsewhere.
#![allow(clippy::disallowed_macros)]

use std::path::PathBuf;
use std::process::Command;

use gpsdr_test_support::{repo, runs_or_skips, target_dir, workspace_exes};

const UNITS: [&str; 3] = ["gpsdr-gps.service", "gpsdr-can.service", "gpsdrd.service"];
const MAX_EXPOSURE: f64 = 2.0;

fn systemd_dir() -> PathBuf {
    repo().join("systemd")
}

fn scratch(name: &str) -> PathBuf {
    gpsdr_test_support::scratch(&format!("deploy-{name}"))
}

/// Whether `tool` runs here; a failure under CI=true, a named skip elsewhere.
fn have(tool: &str, test: &str) -> bool {
    let ok = Command::new(tool).arg("--version").output().is_ok();
    runs_or_skips(ok, "DEPLOY-SKIP", test, &format!("{tool} is not installed"))
}

/// The three binaries' folder (target/debug), built if this test run did not build them.
fn binaries() -> PathBuf {
    workspace_exes(&[
        ("gpsdr-gps", "gpsdr-gps"),
        ("gpsdr-can", "gpsdr-can"),
        ("gpsdr-daemon", "gpsdrd"),
    ]);
    target_dir()
}

#[test]
fn units_verify_cleanly_with_exec_start_at_the_built_binaries() {
    if !have("systemd-analyze", "units_verify") {
        return;
    }
    let bin = binaries();
    let dir = scratch("verify");
    for f in UNITS.iter().chain(&["gpsdr.target"]) {
        let text = std::fs::read_to_string(systemd_dir().join(f)).unwrap();
        let text = text.replace("/usr/bin/", &format!("{}/", bin.display()));
        std::fs::write(dir.join(f), text).unwrap();
    }
    let out = Command::new("systemd-analyze")
        .arg("verify")
        .args(UNITS.iter().map(|u| dir.join(u)))
        .arg(dir.join("gpsdr.target"))
        .output()
        .unwrap();
    let said = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    println!(
        "systemd-analyze verify: exit {:?}, output {said:?}",
        out.status.code()
    );
    assert!(
        out.status.success(),
        "systemd-analyze verify failed:\n{said}"
    );
    // It only warns about unknown keys and the like: any output is a finding.
    assert!(
        said.trim().is_empty(),
        "systemd-analyze verify said:\n{said}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn each_unit_is_exposed_at_most_2_0() {
    if !have("systemd-analyze", "each_unit_is_exposed") {
        return;
    }
    for u in UNITS {
        let out = Command::new("systemd-analyze")
            .args(["security", "--offline=true", "--no-pager"])
            .arg(systemd_dir().join(u))
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        let line = text
            .lines()
            .find(|l| l.contains("Overall exposure level"))
            .unwrap_or_else(|| panic!("{u}: no exposure in {text}"));
        let score: f64 = line
            .split(':')
            .nth(1)
            .and_then(|s| s.split_whitespace().next())
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| panic!("{u}: {line}"));
        println!("{u}: exposure {score}");
        assert!(
            score <= MAX_EXPOSURE,
            "{u}: exposure {score} > {MAX_EXPOSURE}\n{text}"
        );
    }
}

#[test]
fn sysusers_and_tmpfiles_make_the_user_and_the_bus_directory() {
    if !have("systemd-tmpfiles", "sysusers_and_tmpfiles") {
        return;
    }
    let root = scratch("root");
    for (sub, file) in [("sysusers.d", "gpsdr.conf"), ("tmpfiles.d", "gpsdr.conf")] {
        let d = root.join("usr/lib").join(sub);
        std::fs::create_dir_all(&d).unwrap();
        std::fs::copy(systemd_dir().join(sub).join(file), d.join(file)).unwrap();
    }
    std::fs::create_dir_all(root.join("etc")).unwrap();
    let root_arg = format!("--root={}", root.display());
    let st = Command::new("systemd-sysusers")
        .arg(&root_arg)
        .status()
        .unwrap();
    assert!(st.success(), "systemd-sysusers");
    let passwd = std::fs::read_to_string(root.join("etc/passwd")).unwrap();
    let user = passwd
        .lines()
        .find(|l| l.starts_with("gpsdr:"))
        .unwrap_or_else(|| panic!("no gpsdr user in {passwd}"));
    let uid: u32 = user.split(':').nth(2).unwrap().parse().unwrap();
    assert!(uid != 0 && uid < 1000, "a system user: {user}");
    let group = std::fs::read_to_string(root.join("etc/group")).unwrap();
    assert!(
        group
            .lines()
            .any(|l| l.starts_with("dialout:") && l.ends_with("gpsdr")),
        "gpsdr is in dialout: {group}"
    );
    let st = Command::new("systemd-tmpfiles")
        .args(["--create", &root_arg])
        .status()
        .unwrap();
    assert!(st.success(), "systemd-tmpfiles --create");
    use std::os::unix::fs::MetadataExt;
    for d in ["run/gpsdr", "run/gpsdr/iox2"] {
        let m = std::fs::metadata(root.join(d)).unwrap();
        assert!(m.is_dir(), "{d}");
        assert_eq!(m.mode() & 0o7777, 0o750, "{d} mode");
        assert_eq!(m.uid(), uid, "{d} owner");
    }
    std::fs::remove_dir_all(&root).unwrap();
}

/// The udev rule's syntax, as far as it can be checked without udev: every line a
/// comment or comma-separated `KEY op "value"` pairs with known keys and operators,
/// at least one match and one assignment, and the stable name the GPS config uses.
#[test]
fn udev_rule_is_well_formed_and_names_dev_gps0() {
    let text = std::fs::read_to_string(systemd_dir().join("udev/60-gpsdr-gps.rules")).unwrap();
    let gps_cfg = std::fs::read_to_string(systemd_dir().join("gpsdr-gps.toml")).unwrap();
    assert!(
        gps_cfg.contains("device = \"/dev/gps0\""),
        "gpsdr-gps.toml names /dev/gps0"
    );
    let mut rules = 0;
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        rules += 1;
        let (mut matches, mut assigns) = (0, 0);
        for pair in line.split(", ") {
            let op_at = pair
                .find(['=', '!', '+', ':'])
                .unwrap_or_else(|| panic!("line {}: no operator in {pair:?}", n + 1));
            let key = &pair[..op_at];
            let rest = &pair[op_at..];
            let op = ["==", "!=", "+=", ":=", "="]
                .into_iter()
                .find(|o| rest.starts_with(o))
                .unwrap_or_else(|| panic!("line {}: operator in {pair:?}", n + 1));
            let value = &rest[op.len()..];
            assert!(
                value.len() >= 2 && value.starts_with('"') && value.ends_with('"'),
                "line {}: value {value:?} is not quoted",
                n + 1
            );
            let base = key.split('{').next().unwrap();
            let known_match = [
                "SUBSYSTEM",
                "SUBSYSTEMS",
                "KERNEL",
                "KERNELS",
                "ATTR",
                "ATTRS",
                "ACTION",
                "ENV",
            ];
            let known_assign = ["SYMLINK", "GROUP", "MODE", "OWNER", "TAG", "ENV"];
            if op == "==" || op == "!=" {
                assert!(
                    known_match.contains(&base),
                    "line {}: match key {key}",
                    n + 1
                );
                matches += 1;
            } else {
                assert!(
                    known_assign.contains(&base),
                    "line {}: assignment key {key}",
                    n + 1
                );
                assigns += 1;
            }
        }
        assert!(
            matches > 0 && assigns > 0,
            "line {}: a rule matches and assigns",
            n + 1
        );
        assert!(
            line.contains("SYMLINK+=\"gps0\""),
            "line {}: names gps0",
            n + 1
        );
    }
    assert!(rules > 0, "no rule");
    println!("{rules} udev rules: syntax checked only (no udev here to load them)");
}
