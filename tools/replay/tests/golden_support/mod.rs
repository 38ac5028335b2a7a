//! The machinery of the golden replays (tools/replay/tests/golden.rs).
//!
//! A golden file `tests/data/golden/NAME.csv` holds a case's inputs' SHA-256, the
//! SHA-256 and count of its full pose output (every field of every pose, `{:?}`), its
//! accuracy figures, and one pose row a second (`gpsdr replay`'s columns) to read a
//! change by. `tests/data/GOLDEN-CHANGES.md` lists every golden file's SHA-256 with
//! the reason it changed; a golden file whose hash is not listed there fails.
//!
//! Rewrite (after the physical bounds of each case pass, which the rewrite cannot
//! change): `GPSDR_BLESS=1 GPSDR_BLESS_REASON="why" cargo nextest run -p gpsdr-replay --test golden`
#![allow(clippy::disallowed_macros, dead_code)]

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use gpsdr_fusion::Pose;
use gpsdr_replay::eval::{Collector, OutageReport, Truth, outage_report};
use gpsdr_replay::pose_out::{CSV_HEADER, PoseRow, write_csv_row};
use gpsdr_replay::{ReplayOptions, replay};
use sha2::{Digest, Sha256};

pub fn golden_dir() -> PathBuf {
    gpsdr_test_support::data("golden")
}

pub fn changes_file() -> PathBuf {
    gpsdr_test_support::data("GOLDEN-CHANGES.md")
}

pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .fold(String::new(), |mut s, b| {
            let _ = write!(s, "{b:02x}");
            s
        })
}

/// The input files of a drive folder that a replay reads, with their SHA-256.
pub fn input_hashes(dir: &Path) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for name in [
        "can.log",
        "gps.tnmea",
        "gps.nmea",
        "mapping.toml",
        "truth.csv",
        "scenario.toml",
    ] {
        let p = dir.join(name);
        if let Ok(b) = std::fs::read(&p) {
            out.push((name.to_owned(), sha256_hex(&b)));
        }
    }
    out
}

/// What one replay of a case gives.
pub struct Outcome {
    pub inputs: Vec<(String, String)>,
    pub poses: usize,
    pub full_sha256: String,
    /// (window name, report), for the software outages and the drive's GPS-less zones.
    pub windows: Vec<(String, OutageReport)>,
    pub rows: String,
}

pub fn run(dir: &Path, opts: &ReplayOptions) -> Outcome {
    let folder = gpsdr_decode::drive_folder::DriveFolder::open(dir).unwrap();
    let truth = Truth::new(folder.truth().unwrap().expect("golden cases have truth"));
    let mut collector = Collector::new(&truth);
    let mut hasher = Sha256::new();
    let mut poses = 0usize;
    let mut rows = Vec::new();
    writeln!(rows, "{CSV_HEADER}").unwrap();
    let mut t0 = None;
    let mut next_row_s = 0.0;
    let summary = replay(dir, opts, |p: &Pose| {
        poses += 1;
        hasher.update(format!("{p:?}\n").as_bytes());
        collector.push(p);
        let t0 = *t0.get_or_insert(p.t);
        let t = p.t.secs_since(t0);
        if t >= next_row_s {
            write_csv_row(&mut rows, &PoseRow::new(p, t0)).unwrap();
            next_row_s = t.floor() + 1.0;
        }
    })
    .unwrap();
    let mut windows = Vec::new();
    for o in &summary.outages {
        if let Some(r) = outage_report(&collector.samples, &truth, *o, summary.t0) {
            windows.push(("outage".to_owned(), r));
        }
    }
    for (kind, o) in &summary.gps_zones {
        if let Some(r) = outage_report(&collector.samples, &truth, *o, summary.t0) {
            windows.push((kind.clone(), r));
        }
    }
    Outcome {
        inputs: input_hashes(dir),
        poses,
        full_sha256: sha256_hex(&hasher.finalize()),
        windows,
        rows: String::from_utf8(rows).unwrap(),
    }
}

/// One line per window: the figures the golden file records and the rewrite prints.
pub fn accuracy_lines(o: &Outcome) -> Vec<String> {
    o.windows
        .iter()
        .map(|(k, r)| {
            format!(
                "{k} {:.1}-{:.1} s: {:.0} m driven, end {:.2} m ({:.2} %), max {:.2} m, heading max {} deg",
                r.start_s,
                r.end_s,
                r.distance_m,
                r.end_error_m,
                r.end_error_pct,
                r.max_error_m,
                r.heading_max_deg.map_or("-".into(), |h| format!("{h:.2}"))
            )
        })
        .collect()
}

/// The golden file's text for `o`.
pub fn render(name: &str, o: &Outcome) -> String {
    let mut s = format!("# gpsdr golden replay: {name}\n");
    for (f, h) in &o.inputs {
        writeln!(s, "# input {f} sha256={h}").unwrap();
    }
    writeln!(
        s,
        "# poses {} full-output sha256={}",
        o.poses, o.full_sha256
    )
    .unwrap();
    for l in accuracy_lines(o) {
        writeln!(s, "# accuracy {l}").unwrap();
    }
    s.push_str(&o.rows);
    s
}

/// The `# accuracy` lines of a golden text.
fn recorded_accuracy(text: &str) -> Vec<&str> {
    text.lines()
        .filter_map(|l| l.strip_prefix("# accuracy "))
        .collect()
}

/// The `# input` lines of a golden text.
fn recorded_inputs(text: &str) -> Vec<&str> {
    text.lines().filter(|l| l.starts_with("# input ")).collect()
}

fn bless_requested() -> bool {
    std::env::var("GPSDR_BLESS").is_ok_and(|v| v == "1")
}

/// Compares `o` with the golden file `name`, or rewrites it under `GPSDR_BLESS=1`.
/// Call only after the case's physical bounds passed.
pub fn check_or_bless(name: &str, o: &Outcome) {
    let path = golden_dir().join(format!("{name}.csv"));
    let new = render(name, o);
    let old = std::fs::read_to_string(&path).ok();
    if bless_requested() {
        let reason = std::env::var("GPSDR_BLESS_REASON").unwrap_or_default();
        assert!(
            !reason.trim().is_empty(),
            "GPSDR_BLESS=1 needs GPSDR_BLESS_REASON=\"why the poses changed\""
        );
        if old.as_deref() == Some(new.as_str()) {
            println!("{name}: unchanged");
            return;
        }
        let old_acc = old.as_deref().map(recorded_accuracy).unwrap_or_default();
        println!(
            "{name}: rewritten\n  old accuracy: {old_acc:#?}\n  new accuracy: {:#?}",
            accuracy_lines(o)
        );
        std::fs::create_dir_all(golden_dir()).unwrap();
        std::fs::write(&path, &new).unwrap();
        let mut entry = format!(
            "\n## {name}.csv sha256={}\n\nReason: {}\n\n",
            sha256_hex(new.as_bytes()),
            reason.trim()
        );
        for l in &old_acc {
            writeln!(entry, "- was: {l}").unwrap();
        }
        for l in accuracy_lines(o) {
            writeln!(entry, "- now: {l}").unwrap();
        }
        // One write on an O_APPEND file: the cases run in parallel processes.
        let mut f = std::fs::OpenOptions::new()
            .append(true)
            .open(changes_file())
            .unwrap();
        f.write_all(entry.as_bytes()).unwrap();
        return;
    }
    let Some(old) = old else {
        panic!(
            "no golden file {}: write it with GPSDR_BLESS=1 GPSDR_BLESS_REASON=\"new case\" \
             cargo nextest run -p gpsdr-replay --test golden",
            path.display()
        );
    };
    if old == new {
        return;
    }
    let inputs_now: Vec<String> = o
        .inputs
        .iter()
        .map(|(f, h)| format!("# input {f} sha256={h}"))
        .collect();
    if recorded_inputs(&old) != inputs_now {
        panic!(
            "{name}: the inputs changed (a simulator or data change), so the poses cannot \
             be compared.\n  golden: {:#?}\n  now:    {inputs_now:#?}",
            recorded_inputs(&old)
        );
    }
    let first = old
        .lines()
        .zip(new.lines())
        .find(|(a, b)| a != b)
        .map(|(a, b)| format!("golden: {a}\n  now:    {b}"))
        .unwrap_or_else(|| "(one is a prefix of the other)".into());
    panic!(
        "{name}: the poses differ from {}.\n  first difference:\n  {first}\n  golden accuracy: {:#?}\n  now:             {:#?}\n\
         If the change is intended, rewrite with GPSDR_BLESS=1 GPSDR_BLESS_REASON=\"why\" \
         cargo nextest run -p gpsdr-replay --test golden",
        path.display(),
        recorded_accuracy(&old),
        accuracy_lines(o)
    );
}
