//! `gpsdr play-nmea` on the host (no CAN): a real pseudo-terminal, read through its
//! symlink as a GPS reader would; the lines come whole, in order, at their recorded
//! spacing (a lower bound only: a loaded machine may be late, never early). The vcan
//! end-to-end test covers `--start-at-first-frame`.

use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn gpsdr() -> PathBuf {
    env!("CARGO_BIN_EXE_gpsdr").into()
}

fn scratch(name: &str) -> PathBuf {
    gpsdr_test_support::scratch(&format!("play-nmea-{name}"))
}

const LINES: [&str; 3] = [
    "$GNGGA,161448.299,3743.2599,N,12228.3383,W,1,09,0.9,33.4,M,-32.0,M,,*40",
    "$GNRMC,161448.299,A,3743.2599,N,12228.3383,W,15.207,2.14,020818,,,A*6F",
    "$GNGGA,161449.099,3743.2636,N,12228.3381,W,1,09,0.9,33.2,M,-32.0,M,,*41",
];

#[test]
fn plays_the_lines_to_the_pty_at_their_recorded_spacing() {
    let dir = scratch("pace");
    let log = dir.join("gps.tnmea");
    std::fs::write(
        &log,
        format!(
            "# clock=boot\n(100.000000) {}\nnot a stamped line\n(100.400000) {}\n(100.800000) {}\n",
            LINES[0], LINES[1], LINES[2]
        ),
    )
    .unwrap();
    let link = dir.join("gps0");
    let mut child = Command::new(gpsdr())
        .arg("play-nmea")
        .arg(&log)
        .arg("--pty")
        .arg(&link)
        .args(["--linger-s", "0.5"])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut err = BufReader::new(child.stderr.take().unwrap());
    let mut banner = String::new();
    err.read_line(&mut banner).unwrap();
    assert!(banner.contains("3 lines (1 skipped)"), "banner: {banner}");
    // The pty exists before `ready:` is printed, and nothing is written before it.
    let mut ready = String::new();
    err.read_line(&mut ready).unwrap();
    assert!(ready.starts_with("ready:"), "{ready}");
    let t_ready = Instant::now();
    let tty = std::fs::File::open(&link).expect("the pty link");
    let mut rd = BufReader::new(tty);
    let mut got = Vec::new();
    let mut at = vec![t_ready];
    for _ in 0..3 {
        let mut l = String::new();
        rd.read_line(&mut l).unwrap();
        at.push(Instant::now());
        got.push(l.trim_end().to_owned());
    }
    assert_eq!(got, LINES);
    // The clock starts at `ready:`; line 0 may wait in the pty until the open above, so
    // line 1 is timed from `ready:` and line 2 from line 1 (400 ms each in the log).
    for (what, gap) in [
        ("ready: to line 1", at[2] - at[0]),
        ("line 1 to 2", at[3] - at[2]),
    ] {
        assert!(gap >= Duration::from_millis(300), "{what}: {gap:?}");
    }
    let mut rest = String::new();
    for l in err.lines().map_while(Result::ok) {
        rest.push_str(&l);
        rest.push('\n');
    }
    assert!(child.wait().unwrap().success(), "{rest}");
    assert!(
        rest.contains("lines=3 written=3 dropped=0"),
        "summary: {rest}"
    );
    assert!(!link.exists(), "the link is removed at exit");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn plain_nmea_and_a_missing_candump_are_clear_errors() {
    let dir = scratch("errors");
    let log = dir.join("gps.nmea");
    std::fs::write(&log, format!("{}\n", LINES[0])).unwrap();
    let out = Command::new(gpsdr())
        .arg("play-nmea")
        .arg(&log)
        .arg("--pty")
        .arg(dir.join("gps0"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains("no timestamped line"), "{err}");

    let out = Command::new(gpsdr())
        .arg("play-nmea")
        .arg(&log)
        .arg("--pty")
        .arg(dir.join("gps0"))
        .args(["--start-at-first-frame", "vcan0"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains("--candump"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}
