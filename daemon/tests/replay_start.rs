//! A replay paced by the poses alone (`--speed 0`) publishes nothing before `gpsdrd`
//! hears it (issue 30 item 3). Its wait for a subscriber is met by any reader of the
//! service, and `gpsdr nmea-out` reads the fixes too: started before `gpsdrd`, the GPS
//! replay published its first fixes for nmea-out alone, then waited for a pose, which
//! `gpsdrd` in exact order held until the GPS's first message came: a circular wait until
//! the pacer's timeout, after which the replay dumped the log unpaced and the daemon's
//! queue kept 16 of the drive's fixes (about 100 TPVs in the gpsd test instead of 800).

mod common;

use std::io::{BufRead, BufReader};
use std::process::Stdio;
use std::time::Duration;

use common::procs::gpsdr_exe;
use gpsdr_test_support::{TestBus, can_replay, num, signal};

#[test]
fn a_pose_paced_gps_replay_started_before_gpsdrd_loses_no_fix() {
    let drive = common::rav4();
    let bus = TestBus::new("replaystart");
    // Another reader of the fixes, there first (as `gpsdr nmea-out` is).
    let mut reader = bus
        .cmd(gpsdr_exe())
        .args([
            "sub",
            "sensor/gps/fix",
            "--format",
            "json",
            "--timeout-s",
            "300",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Its lines as they come, so the test can see whether a fix reached it first.
    let (tx, rx) = std::sync::mpsc::channel();
    let out = BufReader::new(reader.stdout.take().unwrap());
    std::thread::spawn(move || {
        for l in out.lines().map_while(Result::ok) {
            if tx.send(l).is_err() {
                break;
            }
        }
    });
    std::thread::sleep(Duration::from_secs(2));
    let mut gps = bus
        .cmd(gpsdr_test_support::workspace_exe("gpsdr-gps", "gpsdr-gps"))
        .arg("--replay")
        .arg(drive.join("gps.tnmea"))
        .args(["--speed", "0"])
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    // Before the fix the replay published to the reader alone at once; now it waits for
    // gpsdrd (up to its pose timeout, 5 s). Either way gpsdrd starts after this.
    let early = rx.recv_timeout(Duration::from_secs(2)).is_ok();
    println!("a fix reached the other reader before gpsdrd started: {early}");
    let cfg = bus.write(
        "gpsdrd.toml",
        &format!(
            "[vehicle]\nid = \"rav4\"\nmapping = {:?}\n[core]\nyaw_lsb_dps = 0.244\n\
             [merge]\nexact_order = true\n[calibration]\npath = \"\"\n",
            drive.join("mapping.toml")
        ),
    );
    let mut daemon = bus
        .cmd(std::path::Path::new(env!("CARGO_BIN_EXE_gpsdrd")))
        .arg("--config")
        .arg(&cfg)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut can = can_replay(&bus, &drive, "4");
    assert!(can.wait().unwrap().success(), "CAN replay");
    let _ = gps.wait();
    signal(daemon.id(), "TERM");
    let err = BufReader::new(daemon.stderr.take().unwrap());
    let exit = err
        .lines()
        .map_while(Result::ok)
        .find(|l| l.contains("exit on SIGTERM"))
        .expect("gpsdrd's exit line");
    assert!(daemon.wait().unwrap().success());
    let _ = reader.kill();
    let _ = reader.wait();
    // The RAV4 minute's 60 fixes, every one heard and used (before the fix 16: the
    // replay's timeout, then the log dumped into the daemon's 16-fix queue).
    let gps = num(&exit, "gps");
    println!("{gps} of 60 fixes reached the core");
    assert_eq!(gps, 60, "{exit}");
}
