//! Issue 30, item 5, on the host: the live pose is no worse against truth than replay's.
//!
//! A simulated drive through the real processes on a private bus (`gpsdr-gps --replay`
//! and `gpsdr-can --replay` at 5 times real time on one drive clock, `--sync FILE`,
//! started one after the other, and `gpsdrd --record` with the default merge, not exact
//! order): the recording replayed
//! gives the daemon's own poses; `gpsdr replay` of the drive folder gives replay's. Each
//! pose's position error against truth.csv; per pose (paired by time of validity, one
//! per gyro sample in both), live minus replay at p99 within 0.5 m (the mark).
//! Each replay paced from its own start instead, gpsdr-can's slower start put its stream
//! more than the core's one-second hold behind the GPS's in a debug build, and the live
//! error was 150 m at p99 (docs/RELIABILITY.md, item 5).
//!
//! The test runs a 100 s excerpt of the `demo` scenario with its tunnel (26 s here);
//! `GPSDR_LIVE_FULL=1` runs the whole drive (78 s), the figure of docs/RELIABILITY.md.

mod common;

use std::collections::HashMap;
use std::path::Path;
use std::process::{Command, Stdio};

use common::live_gps::{Truth, distance_m};
use common::procs::gpsdr_exe;
use gpsdr_daemon::convert::{InputAges, pose_message};
use gpsdr_daemon::record::Recording;
use gpsdr_ipc_types::pose::pose_valid;
use gpsdr_ipc_types::{GyroSampleV1, PoseV1};
use gpsdr_replay::ReplayOptions;
use gpsdr_test_support::{Proc, TestBus, scratch, synced_replays};

/// The mark: live minus replay error at p99, m.
const MARK_P99_M: f64 = 0.5;

fn simulate(dir: &Path, full: bool) {
    let mut cmd = Command::new(gpsdr_exe());
    cmd.args(["sim", "--scenario", "demo", "--seed", "3"]);
    if !full {
        // From just before the stop to past the tunnel's exit.
        cmd.args(["--from", "120", "--duration", "100"]);
    }
    let st = cmd.arg("--out").arg(dir).stdout(Stdio::null()).status();
    assert!(st.unwrap().success(), "gpsdr sim");
}

/// Position of a pose that has one.
fn position(m: &PoseV1) -> Option<(f64, f64)> {
    (m.valid_mask & pose_valid::POSITION != 0).then_some((m.lat_deg, m.lon_deg))
}

fn percentile(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * p).round() as usize]
}

/// The live pipeline on `drive`, recorded into `rec`.
fn run_live(bus: &TestBus, drive: &Path, rec: &Path) {
    let mut cfg = format!(
        "[vehicle]\nid = \"sim\"\nmapping = {:?}\n[calibration]\npath = \"\"\n",
        drive.join("mapping.toml")
    );
    // The drive's own noise table, as `gpsdr replay` reads it.
    if let Ok(nav) = std::fs::read_to_string(drive.join("nav.toml")) {
        cfg.push_str(&nav);
    }
    let cfg = bus.write("gpsdrd.toml", &cfg);
    let daemon = Proc::spawn(
        "gpsdrd",
        bus.cmd(Path::new(env!("CARGO_BIN_EXE_gpsdrd")))
            .arg("--config")
            .arg(&cfg)
            .arg("--record")
            .arg(rec),
    );
    daemon.wait_log("gpsdrd started");
    // One after the other, as a person starts them, on one drive clock.
    let (mut can, mut gps) = synced_replays(bus, drive, "5", &bus.dir.join("drive.clock"));
    assert!(can.wait().unwrap().success(), "gpsdr-can --replay");
    assert!(gps.wait().unwrap().success(), "gpsdr-gps --replay");
    // The last samples through the daemon before it stops.
    std::thread::sleep(std::time::Duration::from_millis(500));
    daemon.stop();
}

#[test]
fn the_live_pose_is_no_worse_than_replay_against_truth() {
    let full = std::env::var("GPSDR_LIVE_FULL").is_ok_and(|v| v == "1");
    let work = scratch("live_vs_replay");
    let drive = work.join("drive");
    simulate(&drive, full);
    let truth = Truth::load(&drive);

    let opts = ReplayOptions {
        outages: Some(Vec::new()),
        ..ReplayOptions::default()
    };
    let mut replay: Vec<PoseV1> = Vec::new();
    gpsdr_replay::replay(&drive, &opts, |p| {
        replay.push(pose_message(
            p,
            &GyroSampleV1::default(),
            &InputAges::default(),
        ))
    })
    .unwrap();

    let bus = TestBus::new("live_vs_replay");
    let rec = work.join("rec");
    run_live(&bus, &drive, &rec);
    let mut live: HashMap<i64, PoseV1> = HashMap::new();
    Recording::open(&rec)
        .unwrap()
        .replay(|p| {
            live.insert(p.header.t_valid_ns, *p);
        })
        .unwrap();

    let (mut diff, mut e_live, mut e_replay, mut unpaired) = (vec![], vec![], vec![], 0);
    for r in &replay {
        let Some(l) = live.get(&r.header.t_valid_ns) else {
            unpaired += 1;
            continue;
        };
        let (Some(pr), Some(pl)) = (position(r), position(l)) else {
            continue;
        };
        let Some(t) = truth.at(r.header.t_valid_ns as f64 * 1e-9) else {
            continue;
        };
        let (er, el) = (
            distance_m(t.0, t.1, pr.0, pr.1),
            distance_m(t.0, t.1, pl.0, pl.1),
        );
        diff.push(el - er);
        e_live.push(el);
        e_replay.push(er);
    }
    let n = diff.len();
    let p99 = percentile(&mut diff, 0.99);
    let (p50, max) = (percentile(&mut diff, 0.5), diff[n - 1]);
    let (l99, r99) = (
        percentile(&mut e_live, 0.99),
        percentile(&mut e_replay, 0.99),
    );
    eprintln!(
        "live vs replay ({}): {} replay poses, {} live, {unpaired} unpaired, {n} compared; \
         live minus replay error p50 {p50:.3} p99 {p99:.3} max {max:.3} m; \
         error p99 live {l99:.2} m, replay {r99:.2} m",
        if full {
            "whole demo drive"
        } else {
            "demo excerpt"
        },
        replay.len(),
        live.len()
    );
    // Every gyro sample the daemon was sent is a pose in both.
    assert!(
        unpaired * 100 <= replay.len(),
        "{unpaired} of {} replay poses have no live pose",
        replay.len()
    );
    assert!(n * 2 > replay.len(), "only {n} poses with a position");
    assert!(
        p99 <= MARK_P99_M,
        "live minus replay error p99 {p99:.3} m > {MARK_P99_M} m"
    );
    let _ = std::fs::remove_dir_all(&work);
}
