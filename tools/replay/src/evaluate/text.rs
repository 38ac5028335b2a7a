//! The evaluation as text: per drive, a table of each window in both modes; over
//! several drives, the percentile table. Each line ends with a newline.

use std::fmt::Write as _;

use super::mode_run::MODE_NAMES;
use super::{DriveEval, Row};

fn deg(v: Option<f64>) -> String {
    v.map_or("-".to_string(), |x| format!("{x:.2} deg"))
}

/// A figure with two decimals, `-` when there is none.
pub fn two_decimals(v: Option<f64>) -> String {
    v.map_or("-".into(), |x| format!("{x:.2}"))
}

/// One drive: its folder, each window's figures per mode, the consistency.
pub fn drive_text(e: &DriveEval) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{}", e.dir.display());
    if e.windows.is_empty() {
        s.push_str("  no outage inside the truth's span (give one with --outage START:END)\n");
    }
    for w in &e.windows {
        let a = &w.motion_aided;
        let _ = writeln!(
            s,
            "  {} {:.0}..{:.0} s, {:.0} m driven",
            w.kind, a.start_s, a.end_s, a.distance_m
        );
        let _ = writeln!(
            s,
            "    {:<15} {:>9} {:>9} {:>9} {:>9} {:>11} {:>11}",
            "mode", "end m", "end %", "max m", "rms m", "hdg max", "hdg rms"
        );
        let smoothed = w.smoothed.as_ref().map(|r| ("aided smoothed", r));
        let rows = MODE_NAMES
            .iter()
            .copied()
            .zip([a, &w.conventional, &w.naive]);
        for (name, r) in rows.chain(smoothed) {
            let _ = writeln!(
                s,
                "    {:<15} {:>9.2} {:>9.2} {:>9.2} {:>9.2} {:>11} {:>11}",
                name,
                r.end_error_m,
                r.end_error_pct,
                r.max_error_m,
                r.rms_error_m,
                deg(r.heading_max_deg),
                deg(r.heading_rms_deg)
            );
        }
        let closures = w
            .loop_closure
            .iter()
            .flat_map(|lc| MODE_NAMES.iter().zip(lc));
        for (name, l) in closures {
            if let Some(l) = l {
                let _ = writeln!(
                    s,
                    "    {name}: loop closure over {} passes: mean {:.2} m, max {:.2} m",
                    l.pairs, l.mean_m, l.max_m
                );
            }
        }
    }
    for (name, c) in MODE_NAMES.iter().zip(e.consistency) {
        let _ = writeln!(
            s,
            "  {name}: true error within 1 x DRMS {} and 3 x DRMS {} of the time; heading within 1 sigma {}, 3 sigma {} ({} samples)",
            share(c.within_1_drms),
            share(c.within_3_drms),
            share(c.heading_within_1_sigma),
            share(c.heading_within_3_sigma),
            c.samples
        );
    }
    s
}

/// The percentile table, after an empty line.
pub fn rows_text(rows: &[Row]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "\n{:<12} {:<38} {:<13} {:>4} {:>8} {:>8} {:>8} {:>8} {:>8}",
        "windows", "figure", "mode", "n", "p10", "p50", "p68", "p90", "p95"
    );
    for r in rows {
        let [p10, p50, p68, p90, p95] = r.percentiles().map(two_decimals);
        let _ = writeln!(
            s,
            "{:<12} {:<38} {:<13} {:>4} {p10:>8} {p50:>8} {p68:>8} {p90:>8} {p95:>8}",
            r.kind, r.figure, r.mode, r.n,
        );
    }
    s
}

/// A share (0..1) as a percentage, or "not known" where the truth did not have it.
pub(crate) fn share(x: f64) -> String {
    if x.is_finite() {
        format!("{:.0} %", 100.0 * x)
    } else {
        "not known (no truth)".to_owned()
    }
}
