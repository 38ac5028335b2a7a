//! Every `tests/data/nmea/*.log` through the epoch assembler, each epoch compared with
//! the last TPV gpsd printed for it in the `.chk` beside it.
//!
//! Tolerances: time of day 1 ms, lat/lon 1e-7 deg, speed 0.005 m/s, track 0.01 deg,
//! mode exact, HDOP 0.005 against the last SKY gpsd printed in that epoch. Every
//! disagreement must be listed, with its reason, in `gpsd-differences.toml`; a listed
//! difference that no longer occurs fails too.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use gpsdr_decode::gps_epoch::{EpochAssembler, EpochConfig};
use gpsdr_decode::gps_fix::ReceiverFix;
use gpsdr_units::time::MonoTime;
use serde_json::Value;

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/nmea")
}

/// gpsd's view of one epoch: its last TPV and the last SKY before the next epoch.
#[derive(Default, Debug)]
struct GpsdEpoch {
    tpv: Option<Value>,
    hdop: Option<f64>,
    tpvs: usize,
}

fn tod_ms(iso: &str) -> u32 {
    // "2034-11-01T17:19:26.000Z"
    let t = &iso[11..iso.len() - 1];
    let h: u32 = t[0..2].parse().unwrap();
    let m: u32 = t[3..5].parse().unwrap();
    let s: f64 = t[6..].parse().unwrap();
    (h * 3600 + m * 60) * 1000 + (s * 1000.0).round() as u32
}

/// Time of day (ms) of an echoed sentence that carries one.
fn sentence_tod_ms(line: &str) -> Option<u32> {
    let f: Vec<&str> = line.split([',', '*']).collect();
    let field = match f.first()?.get(3..)? {
        "GGA" | "RMC" | "ZDA" | "GST" => f.get(1)?,
        "GLL" => f.get(5)?,
        _ => return None,
    };
    if field.len() < 6 {
        return None;
    }
    let h: u32 = field[0..2].parse().ok()?;
    let m: u32 = field[2..4].parse().ok()?;
    let s: f64 = field[4..].parse().ok()?;
    Some((h * 3600 + m * 60) * 1000 + (s * 1000.0).round() as u32)
}

/// gpsd's output grouped by epoch: the .chk echoes each sentence before what gpsd
/// printed for it, so a TPV or SKY belongs to the epoch of the last timed sentence.
fn read_chk(path: &Path) -> BTreeMap<u32, GpsdEpoch> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut out: BTreeMap<u32, GpsdEpoch> = BTreeMap::new();
    let mut current: Option<u32> = None;
    for line in text.lines() {
        if line.starts_with('$') {
            if let Some(t) = sentence_tod_ms(line) {
                current = Some(t);
            }
            continue;
        }
        let Ok(v) = serde_json::from_str::<Value>(line) else {
            continue;
        };
        let Some(k) = current else { continue };
        match v["class"].as_str() {
            Some("TPV") => {
                let e = out.entry(k).or_default();
                e.tpvs += 1;
                e.tpv = Some(v.clone());
            }
            Some("SKY") => {
                if let Some(h) = v["hdop"].as_f64() {
                    out.entry(k).or_default().hdop = Some(h);
                }
            }
            _ => {}
        }
    }
    out
}

fn assemble(path: &Path) -> (Vec<ReceiverFix>, EpochAssembler) {
    let bytes = std::fs::read(path).unwrap();
    let mut a = EpochAssembler::new(EpochConfig::default());
    let mut fixes = Vec::new();
    for (i, line) in bytes.split(|b| *b == b'\n').enumerate() {
        // gpsd's captures have no receive times: one line a millisecond.
        a.push_line(line, MonoTime::from_ns(i as i64 * 1_000_000));
        while let Some(f) = a.next_fix() {
            fixes.push(f);
        }
    }
    a.finish();
    while let Some(f) = a.next_fix() {
        fixes.push(f);
    }
    (fixes, a)
}

#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
struct Diff {
    capture: String,
    time: String,
    field: String,
}

fn fmt_tod(ms: u32) -> String {
    format!(
        "{:02}:{:02}:{:02}.{:03}",
        ms / 3_600_000,
        ms / 60_000 % 60,
        ms / 1000 % 60,
        ms % 1000
    )
}

fn compare(
    capture: &str,
    fixes: &[ReceiverFix],
    gpsd: &BTreeMap<u32, GpsdEpoch>,
) -> (Vec<Diff>, usize) {
    let mut diffs = Vec::new();
    let mut checked = 0;
    let ours: BTreeMap<u32, &ReceiverFix> = fixes
        .iter()
        .filter_map(|f| Some((f.time_of_day_ms()?, f)))
        .collect();
    let d = |t: u32, field: &str| Diff {
        capture: capture.to_owned(),
        time: fmt_tod(t),
        field: field.to_owned(),
    };
    for (&t, g) in gpsd {
        let Some(tpv) = &g.tpv else { continue };
        let Some(f) = ours.get(&t) else {
            diffs.push(d(t, "epoch"));
            continue;
        };
        checked += 1;
        let near = |ours: Option<f64>, theirs: Option<f64>, tol: f64| match (ours, theirs) {
            (Some(a), Some(b)) => (a - b).abs() <= tol,
            (None, None) => true,
            _ => false,
        };
        if let Some(iso) = tpv["time"].as_str()
            && tod_ms(iso).abs_diff(f.time_of_day_ms().unwrap_or(0)) > 1
        {
            diffs.push(d(t, "time"));
        }
        if let (Some(iso), Some(date)) = (tpv["time"].as_str(), f.utc_date)
            && iso[..10] != date.to_string()
        {
            diffs.push(d(t, "date"));
        }
        let mode = tpv["mode"].as_i64().unwrap_or(0);
        if f.mode as i64 != mode {
            diffs.push(d(t, "mode"));
        }
        // gpsd prints position, speed and track only with a fix.
        let fix = mode >= 2;
        let ours_if = |x: Option<f64>| if fix { x } else { None };
        for (field, ours, tol) in [
            ("lat", f.lat_deg, 1e-7),
            ("lon", f.lon_deg, 1e-7),
            ("speed", f.speed_mps, 0.005),
            ("track", f.course_deg, 0.01),
        ] {
            if !near(ours_if(ours), tpv[field].as_f64(), tol) {
                diffs.push(d(t, field));
            }
        }
        if g.hdop.is_some() && !near(f.hdop, g.hdop, 0.005) {
            diffs.push(d(t, "hdop"));
        }
    }
    for &t in ours.keys() {
        if !gpsd.contains_key(&t) {
            diffs.push(d(t, "epoch_not_in_gpsd"));
        }
    }
    (diffs, checked)
}

#[derive(serde::Deserialize)]
struct Listed {
    difference: Vec<ListedDiff>,
}

#[derive(serde::Deserialize)]
struct ListedDiff {
    capture: String,
    times: Vec<String>,
    field: String,
    reason: String,
}

#[test]
fn every_capture_matches_gpsd_up_to_the_listed_differences() {
    let mut logs: Vec<PathBuf> = std::fs::read_dir(data_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "log"))
        .collect();
    logs.sort();
    assert_eq!(logs.len(), 5, "the five gpsd captures");

    let mut found = BTreeSet::new();
    let mut report = String::new();
    for log in &logs {
        let name = log.file_name().unwrap().to_string_lossy().into_owned();
        let (fixes, asm) = assemble(log);
        let gpsd = read_chk(&PathBuf::from(format!("{}.chk", log.display())));
        let (diffs, checked) = compare(&name, &fixes, &gpsd);
        let c = asm.counts();
        report += &format!(
            "{name}: {} fixes, {checked} compared with gpsd, {} differences, rejected {}, skipped {:?}\n",
            fixes.len(),
            diffs.len(),
            c.rejected.total(),
            c.skipped
        );
        assert!(checked >= 5, "{name}: only {checked} epochs compared");
        found.extend(diffs);
    }
    let listed: Listed =
        toml::from_str(&std::fs::read_to_string(data_dir().join("gpsd-differences.toml")).unwrap())
            .unwrap();
    let mut expected = BTreeSet::new();
    for l in &listed.difference {
        assert!(!l.reason.trim().is_empty());
        let all = l.times.iter().any(|t| t == "all");
        if all {
            let hits: Vec<Diff> = found
                .iter()
                .filter(|d| d.capture == l.capture && d.field == l.field)
                .cloned()
                .collect();
            assert!(
                !hits.is_empty(),
                "listed for all epochs, found in none: {} {}",
                l.capture,
                l.field
            );
            expected.extend(hits);
        }
        for t in l.times.iter().filter(|t| *t != "all") {
            expected.insert(Diff {
                capture: l.capture.clone(),
                time: t.clone(),
                field: l.field.clone(),
            });
        }
    }
    let unlisted: Vec<_> = found.difference(&expected).collect();
    let stale: Vec<_> = expected.difference(&found).collect();
    println!("{report}");
    assert!(
        unlisted.is_empty() && stale.is_empty(),
        "{report}\nunlisted differences: {unlisted:#?}\nlisted but not found: {stale:#?}"
    );
}
