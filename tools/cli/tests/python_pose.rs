//! The Python reader (tools/python/gpsdr_pose.py, iceoryx2's Python package pinned to the
//! Rust crate's version) against a live gpsdrd on a simulated drive, compared pose by pose
//! with `gpsdr sub --format json`; and its ctypes layout against the generated C header.
//!
//! The interpreter is `$GPSDR_PYTHON`, else the venv tests/run makes, target/py-venv.

mod live;

use std::collections::HashMap;
use std::path::PathBuf;
use std::process::Command;

use gpsdr_test_support::repo;
use live::{Drive, Recorder, TestBus};

fn script() -> PathBuf {
    repo().join("tools/python/gpsdr_pose.py")
}

/// The interpreter with iceoryx2 importable, or a loud skip (a failure under CI=true).
fn python(test: &str) -> Option<PathBuf> {
    let py = std::env::var_os("GPSDR_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| repo().join("target/py-venv/bin/python"));
    let ok = Command::new(&py)
        .args(["-c", "import iceoryx2"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        live::skip_or_fail(
            "PYTHON-SKIP",
            test,
            &format!(
                "{} cannot import iceoryx2 (python3 -m venv target/py-venv && \
                 target/py-venv/bin/pip install -r tools/python/requirements.txt)",
                py.display()
            ),
        );
        return None;
    }
    Some(py)
}

#[test]
fn the_python_layout_matches_the_c_header_and_a_changed_header_is_caught() {
    let Some(py) = python("the_python_layout_matches_the_c_header_and_a_changed_header_is_caught")
    else {
        return;
    };
    let header = repo().join("ipc-types/include/gpsdr.h");
    let out = Command::new(&py)
        .arg(script())
        .arg("--check-header")
        .arg(&header)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The same header with one pose offset moved: the check must fail and name the field.
    let text = std::fs::read_to_string(&header).unwrap();
    let moved = text.replace(
        "offsetof(gpsdr_pose_v1, lat_deg) == 56",
        "offsetof(gpsdr_pose_v1, lat_deg) == 64",
    );
    assert_ne!(text, moved, "the header pins lat_deg at 56");
    let changed = std::env::temp_dir().join(format!("gpsdr-h-moved-{}.h", std::process::id()));
    std::fs::write(&changed, moved).unwrap();
    let out = Command::new(&py)
        .arg(script())
        .arg("--check-header")
        .arg(&changed)
        .output()
        .unwrap();
    std::fs::remove_file(&changed).unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("gpsdr_pose_v1.lat_deg"), "{err}");
}

/// Equal JSON, numbers compared as numbers (`0` and `0.0`, `-0.0` and `0` are equal).
fn same(a: &serde_json::Value, b: &serde_json::Value, path: &str) -> Result<(), String> {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let (kx, ky): (Vec<_>, Vec<_>) = (x.keys().collect(), y.keys().collect());
            if kx != ky {
                return Err(format!("{path}: keys {kx:?} and {ky:?}"));
            }
            x.iter()
                .try_for_each(|(k, v)| same(v, &y[k], &format!("{path}.{k}")))
        }
        (Value::Number(x), Value::Number(y)) => {
            let equal = match (x.as_i64(), y.as_i64(), x.as_u64(), y.as_u64()) {
                (Some(i), Some(j), _, _) => i == j,
                (_, _, Some(i), Some(j)) => i == j,
                _ => x.as_f64() == y.as_f64(),
            };
            equal.then_some(()).ok_or(format!("{path}: {x} and {y}"))
        }
        _ => (a == b).then_some(()).ok_or(format!("{path}: {a} and {b}")),
    }
}

#[test]
fn the_python_reader_prints_the_poses_gpsdr_sub_prints_from_a_live_gpsdrd() {
    let Some(py) = python("the_python_reader_prints_the_poses_gpsdr_sub_prints_from_a_live_gpsdrd")
    else {
        return;
    };
    let bus = TestBus::new("python");
    let folder = Drive::simulate(&bus);
    let sub = live::start_pose_recorder(&bus);
    let mut c = bus.cmd(&py);
    c.arg(script()).args(["--format", "json"]);
    let reader = Recorder::start(c, "gpsdr_pose: waiting on gpsdr/fusion/pose");
    // Stopped and continued (Ctrl-Z, fg) before the drive, it reads on: the wait's EINTR
    // is not a SIGINT.
    gpsdr_test_support::signal(reader.child.id(), "STOP");
    std::thread::sleep(std::time::Duration::from_millis(200));
    gpsdr_test_support::signal(reader.child.id(), "CONT");
    // The status with the noise learnt, by both readers.
    let mut c = bus.cmd(&py);
    c.arg(script())
        .args(["--service", "fusion/status/v2", "--format", "json"]);
    let py_status = Recorder::start(c, "gpsdr_pose: waiting on gpsdr/fusion/status/v2");
    let mut c = bus.cmd(live::GPSDR);
    c.args(["sub", "fusion/status/v2", "--format", "json"]);
    let sub_status = Recorder::start(c, "waiting on");
    // Four times real time: 20 s.
    Drive::start(&bus, &folder, "4").finish();
    let (st, py_lines) = reader.stop();
    let (_, py_status) = py_status.stop();
    let (_, sub_status) = sub_status.stop();
    assert!(st.success(), "gpsdr_pose.py exit status {st}");
    let (st, sub_lines) = sub.stop();
    assert!(st.success(), "gpsdr sub exit status {st}");

    let by_seq = |lines: &[String]| -> HashMap<u64, serde_json::Value> {
        live::json_lines(lines)
            .into_iter()
            .map(|v| (v["header"]["seq"].as_u64().unwrap(), v))
            .collect()
    };
    let (from_py, from_sub) = (by_seq(&py_lines), by_seq(&sub_lines));
    // 80 s of a 100 Hz gyro: 8,000 poses. Under a loaded parallel run either subscriber
    // may fall behind and lose some (the publisher never waits); most are in both.
    let both: Vec<u64> = from_sub
        .keys()
        .filter(|s| from_py.contains_key(s))
        .copied()
        .collect();
    eprintln!(
        "poses: {} from gpsdr sub, {} from Python, {} in both",
        from_sub.len(),
        from_py.len(),
        both.len()
    );
    assert!(both.len() >= 7_200, "only {} poses in both", both.len());
    let dr = both
        .iter()
        .filter(|s| from_sub[s]["fusion_mode"] == 2)
        .count();
    assert!(dr > 3_000, "{dr} dead-reckoning poses (the tunnel)");
    for s in &both {
        if let Err(e) = same(&from_sub[s], &from_py[s], "pose") {
            panic!("pose seq {s} differs: {e}");
        }
    }
    // About one status a second; the ones both saw are equal, and the last says what
    // was learnt from the simulated Hyundai's 100 Hz yaw rate.
    let (st_py, st_sub) = (by_seq(&py_status), by_seq(&sub_status));
    let both: Vec<u64> = st_sub
        .keys()
        .filter(|s| st_py.contains_key(s))
        .copied()
        .collect();
    assert!(both.len() >= 10, "only {} statuses in both", both.len());
    for s in &both {
        if let Err(e) = same(&st_sub[s], &st_py[s], "status") {
            panic!("status seq {s} differs: {e}");
        }
    }
    let last = &st_sub[both.iter().max().unwrap()];
    let rate = last["noise"]["gyro_rate_hz"].as_f64().unwrap();
    assert!((rate - 100.0).abs() < 3.0, "gyro rate {rate}: {last}");
    let flags = last["noise"]["flags"].as_u64().unwrap();
    assert_eq!(flags, 1, "learning, nothing clamped: {last}");
}
