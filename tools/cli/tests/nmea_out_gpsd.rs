//! `gpsdr nmea-out` read by the real gpsd (Debian's package): gpsdrd on a simulated
//! drive with a 40 s tunnel, two `gpsdr nmea-out --pty` (RMC status V and A during dead
//! reckoning), each read by its own gpsd on a private port and control socket, and
//! `gpsdr sub` recording the poses. gpsd's TPV reports are matched to the poses by UTC.
//! What it measures is in docs/CONSUMERS.md; this test holds gpsd to it.

mod live;

use std::collections::{BTreeMap, HashMap};
use std::io::{BufRead, BufReader, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use live::{Drive, GPSDR, Recorder, TestBus};

/// gpsd's status values (gps.h, 3.22): TPV carries `status` only when it is not 1 (fix).
const GPSD_STATUS_DR: u64 = 5;
const FUSION_GPS_DR: u64 = 1;
const FUSION_DR_ONLY: u64 = 2;
const FUSION_GPS_ONLY: u64 = 3;

fn gpsd_exe() -> Option<PathBuf> {
    let path = std::env::var_os("PATH").unwrap_or_default();
    std::env::split_paths(&path)
        .chain([PathBuf::from("/usr/sbin"), PathBuf::from("/sbin")])
        .map(|d| d.join("gpsd"))
        .find(|p| p.is_file())
}

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// One gpsd on a private port and control socket, and a client watching its JSON.
struct Gpsd {
    child: Child,
    stop: Arc<AtomicBool>,
    reports: JoinHandle<Vec<serde_json::Value>>,
}

impl Gpsd {
    fn start(exe: &Path, dir: &Path, name: &str, device: &Path) -> Gpsd {
        let port = free_port();
        // -N foreground, -n poll the device without waiting for a client, -b read-only
        // (never writes configuration to the "receiver"); no -G: localhost only.
        let child = Command::new(exe)
            .args(["-N", "-n", "-b", "-S", &port.to_string(), "-F"])
            .arg(dir.join(format!("gpsd-{name}.sock")))
            .arg(device)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("spawning gpsd");
        let t0 = Instant::now();
        let stream = loop {
            match TcpStream::connect(("127.0.0.1", port)) {
                Ok(s) => break s,
                Err(e) => {
                    assert!(
                        t0.elapsed() < Duration::from_secs(10),
                        "gpsd on {port}: {e}"
                    );
                    std::thread::sleep(Duration::from_millis(50));
                }
            }
        };
        (&stream)
            .write_all(b"?WATCH={\"enable\":true,\"json\":true}\n")
            .unwrap();
        stream
            .set_read_timeout(Some(Duration::from_millis(200)))
            .unwrap();
        let stop = Arc::new(AtomicBool::new(false));
        let stop_reader = stop.clone();
        let reports = std::thread::spawn(move || {
            let mut r = BufReader::new(stream);
            let mut out = Vec::new();
            let mut line = String::new();
            while !stop_reader.load(Ordering::Relaxed) {
                match r.read_line(&mut line) {
                    Ok(0) => break,
                    Ok(_) => {
                        out.push(serde_json::from_str(&line).expect("gpsd sends JSON lines"));
                        line.clear();
                    }
                    // A timeout keeps the partial line in `line`.
                    Err(_) => {}
                }
            }
            out
        });
        Gpsd {
            child,
            stop,
            reports,
        }
    }

    fn stop(mut self) -> Vec<serde_json::Value> {
        self.stop.store(true, Ordering::Relaxed);
        let reports = self.reports.join().unwrap();
        live::terminate(&mut self.child);
        reports
    }
}

/// Days since 1970-01-01 of a Gregorian date (counted forwards, independently of gpsdr).
fn days_from_civil(y: i64, m: i64, d: i64) -> i64 {
    let leap = |y: i64| (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
    let mut days: i64 = (1970..y).map(|y| if leap(y) { 366 } else { 365 }).sum();
    let months = [
        31,
        if leap(y) { 29 } else { 28 },
        31,
        30,
        31,
        30,
        31,
        31,
        30,
        31,
        30,
        31,
    ];
    days += months[..(m - 1) as usize].iter().sum::<i64>();
    days + d - 1
}

/// gpsd's ISO 8601 time (`2024-05-02T00:01:59.986Z`) as Unix milliseconds.
fn iso_ms(t: &str) -> i64 {
    let n = |a: usize, b: usize| t[a..b].parse::<i64>().unwrap();
    let (secs, frac) = t[17..t.len() - 1]
        .split_once('.')
        .unwrap_or((&t[17..19], "0"));
    let ms = (format!("0.{frac}").parse::<f64>().unwrap() * 1000.0).round() as i64;
    let day = days_from_civil(n(0, 4), n(5, 7), n(8, 10));
    ((day * 24 + n(11, 13)) * 60 + n(14, 16)) * 60_000 + secs.parse::<i64>().unwrap() * 1000 + ms
}

/// Horizontal distance, metres (local flat earth on WGS-84's radii: fine below a km).
fn distance_m(lat1: f64, lon1: f64, lat2: f64, lon2: f64) -> f64 {
    let (a, e2) = (6_378_137.0_f64, 6.694_379_990_14e-3_f64);
    let phi = lat1.to_radians();
    let w = (1.0 - e2 * phi.sin().powi(2)).sqrt();
    let north = (lat2 - lat1).to_radians() * a * (1.0 - e2) / w.powi(3);
    let east = (lon2 - lon1).to_radians() * a / w * phi.cos();
    north.hypot(east)
}

/// What one gpsd reported for the poses of one fusion mode.
#[derive(Debug, Default)]
struct ModeSummary {
    tpvs: usize,
    /// (TPV mode, TPV status, has a position) -> count
    kinds: BTreeMap<(u64, u64, bool), usize>,
    max_err_m: f64,
    with_position: usize,
}

struct Report {
    tpvs_timed: usize,
    unmatched: usize,
    /// Epochs (UTC) for which gpsd sent more than one TPV.
    repeated_epochs: usize,
    by_mode: BTreeMap<u64, ModeSummary>,
}

fn summarise(tpvs: &[serde_json::Value], poses: &HashMap<i64, &serde_json::Value>) -> Report {
    let mut by_mode: BTreeMap<u64, ModeSummary> = BTreeMap::new();
    let mut per_epoch: HashMap<i64, usize> = HashMap::new();
    let (mut timed, mut unmatched) = (0, 0);
    for t in tpvs.iter().filter(|v| v["class"] == "TPV") {
        let Some(time) = t["time"].as_str() else {
            continue; // the first report, before any sentence
        };
        timed += 1;
        let ms = iso_ms(time);
        *per_epoch.entry(ms).or_default() += 1;
        let Some(p) = poses.get(&ms) else {
            unmatched += 1;
            continue;
        };
        let s = by_mode
            .entry(p["fusion_mode"].as_u64().unwrap())
            .or_default();
        s.tpvs += 1;
        let mode = t["mode"].as_u64().unwrap();
        let status = t["status"].as_u64().unwrap_or(1);
        let has_pos = t.get("lat").is_some();
        *s.kinds.entry((mode, status, has_pos)).or_default() += 1;
        if has_pos {
            s.with_position += 1;
            let err = distance_m(
                p["lat_deg"].as_f64().unwrap(),
                p["lon_deg"].as_f64().unwrap(),
                t["lat"].as_f64().unwrap(),
                t["lon"].as_f64().unwrap(),
            );
            s.max_err_m = s.max_err_m.max(err);
        }
    }
    Report {
        tpvs_timed: timed,
        unmatched,
        repeated_epochs: per_epoch.values().filter(|&&n| n > 1).count(),
        by_mode,
    }
}

fn print_report(name: &str, r: &Report) {
    eprintln!(
        "gpsd with RMC status {name} in DR: {} timed TPVs, {} without a recorded pose, {} epochs with more than one TPV",
        r.tpvs_timed, r.unmatched, r.repeated_epochs
    );
    for (mode, s) in &r.by_mode {
        eprintln!(
            "  fusion_mode {mode}: {} TPVs, (mode, status, position) {:?}, {} with a position, max error {:.3} m",
            s.tpvs, s.kinds, s.with_position, s.max_err_m
        );
    }
}

#[test]
fn gpsd_reads_nmea_out_and_reports_the_pose_and_dead_reckoning_in_a_tunnel() {
    let test = "gpsd_reads_nmea_out_and_reports_the_pose_and_dead_reckoning_in_a_tunnel";
    let Some(gpsd) = gpsd_exe() else {
        live::skip_or_fail(
            "GPSD-SKIP",
            test,
            "gpsd is not installed (apt-get install gpsd)",
        );
        return;
    };

    let bus = TestBus::new("nmeagpsd");
    let folder = Drive::simulate(&bus);
    let poses_rec = live::start_pose_recorder(&bus);
    let mut outs = Vec::new();
    let mut gpsds = Vec::new();
    for status in ["V", "A"] {
        let link = bus.dir.join(format!("gps-{status}"));
        let mut c = bus.cmd(GPSDR);
        c.args([
            "nmea-out",
            "--rate",
            "10",
            "--rmc-status-in-dr",
            status,
            "--pty",
        ])
        .arg(&link);
        outs.push(Recorder::start(c, "gpsdr nmea-out: writing to"));
        gpsds.push(Gpsd::start(&gpsd, &bus.dir, status, &link));
    }
    // Twice real time: 40 s. gpsd does not mind the pace (sentence times are the data's).
    Drive::start(&bus, &folder, "2").finish();
    std::thread::sleep(Duration::from_millis(500));
    let reports: Vec<Vec<serde_json::Value>> = gpsds.into_iter().map(Gpsd::stop).collect();
    for o in outs {
        let (st, _) = o.stop();
        assert!(st.success(), "gpsdr nmea-out exit status {st}");
    }
    let (st, pose_lines) = poses_rec.stop();
    assert!(st.success(), "gpsdr sub");
    let pose_values = live::json_lines(&pose_lines);
    assert!(pose_values.len() > 7_000, "{} poses", pose_values.len());
    let poses: HashMap<i64, &serde_json::Value> = pose_values
        .iter()
        .map(|p| ((p["utc_ns"].as_i64().unwrap() + 500_000) / 1_000_000, p))
        .collect();

    let v = summarise(&reports[0], &poses);
    let a = summarise(&reports[1], &poses);
    print_report("V", &v);
    print_report("A", &a);

    for (name, r) in [("V", &v), ("A", &a)] {
        // 80 s at 10 Hz: about 800 epochs; a subscriber that fell behind under load may
        // have missed some poses, so some TPVs go unmatched, but not many.
        assert!(r.tpvs_timed >= 700, "{name}: {} TPVs", r.tpvs_timed);
        assert!(
            r.unmatched * 10 <= r.tpvs_timed,
            "{name}: {} of {} TPVs match no pose",
            r.unmatched,
            r.tpvs_timed
        );
        for (mode, s) in &r.by_mode {
            assert!(
                s.max_err_m < 0.5,
                "{name}, fusion mode {mode}: gpsd's position is {:.3} m from the pose",
                s.max_err_m
            );
        }
        // With GPS (before, and after, the tunnel): a 3D fix with the pose's position.
        for m in [FUSION_GPS_ONLY, FUSION_GPS_DR] {
            let s = &r.by_mode[&m];
            assert!(
                s.kinds.contains_key(&(3, 1, true)),
                "{name}, mode {m}: {s:?}"
            );
            assert!(
                s.kinds.keys().all(|k| k.1 == 1),
                "{name}, mode {m}: status is GPS: {s:?}"
            );
        }
        // In the tunnel: ~38 s of dead reckoning, and gpsd says dead reckoning.
        let dr = &r.by_mode[&FUSION_DR_ONLY];
        assert!(dr.tpvs >= 300, "{name}: {} TPVs in the tunnel", dr.tpvs);
        assert!(
            dr.kinds.keys().all(|k| k.1 == GPSD_STATUS_DR),
            "{name}: status during DR: {dr:?}"
        );
    }
    // RMC A: gpsd keeps the position through the tunnel, as a 3D fix with status DR.
    let dr = &a.by_mode[&FUSION_DR_ONLY];
    assert_eq!(dr.with_position, dr.tpvs, "A: {dr:?}");
    assert!(dr.kinds.keys().all(|k| k.0 == 3), "A: {dr:?}");
    // RMC V (docs/CONSUMERS.md): gpsd 3.22 says "no fix" (mode 1) and drops the position,
    // status DR; after it, gpsd sends two TPVs per epoch (no fix, then the fix).
    let dr = &v.by_mode[&FUSION_DR_ONLY];
    assert_eq!(dr.with_position, 0, "V: {dr:?}");
    assert!(dr.kinds.keys().all(|k| k.0 == 1), "V: {dr:?}");
    assert!(
        v.repeated_epochs > 30,
        "V: {} repeated epochs",
        v.repeated_epochs
    );
    assert!(
        a.repeated_epochs <= 2,
        "A: {} repeated epochs",
        a.repeated_epochs
    );
}
