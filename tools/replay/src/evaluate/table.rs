//! The percentile table: every figure over all drives' windows, by kind of window,
//! and the whole drives' consistency.

use serde::Serialize;

use super::mode_run::{FILTERS, MODE_NAMES};
use super::stop_bias::StopBias;
use super::{Window, window_kinds};
use crate::eval::{Consistency, OutageReport, TruthCalibration, percentile};

/// One row of the percentile table: a figure over all windows of one kind.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    /// A [`super::WindowKind`]'s name, or `whole drive`.
    pub kind: &'static str,
    pub figure: &'static str,
    /// A mode's name, or empty for a figure comparing both.
    pub mode: &'static str,
    pub n: usize,
    pub p10: Option<f64>,
    pub p50: Option<f64>,
    pub p68: Option<f64>,
    pub p90: Option<f64>,
    pub p95: Option<f64>,
}

impl Row {
    /// `[p10, p50, p68, p90, p95]`.
    pub fn percentiles(&self) -> [Option<f64>; 5] {
        [self.p10, self.p50, self.p68, self.p90, self.p95]
    }
}

fn row(kind: &'static str, figure: &'static str, mode: &'static str, v: &[f64]) -> Row {
    Row {
        kind,
        figure,
        mode,
        n: v.len(),
        p10: percentile(v, 10.0),
        p50: percentile(v, 50.0),
        p68: percentile(v, 68.0),
        p90: percentile(v, 90.0),
        p95: percentile(v, 95.0),
    }
}

type Figure = (&'static str, fn(&OutageReport) -> Option<f64>);

/// The per-mode figures of a window, in the table's order.
const FIGURES: [Figure; 4] = [
    ("end error, % of distance", |r| Some(r.end_error_pct)),
    ("end error, m", |r| Some(r.end_error_m)),
    ("max error, m", |r| Some(r.max_error_m)),
    ("heading max, deg", |r| r.heading_max_deg),
];

type DriveFigure = fn(&Consistency) -> f64;

/// The whole drives' figures, in the table's order.
const WHOLE_DRIVE: [(&str, DriveFigure); 3] = [
    ("true error within 1 x DRMS, %", |c| c.within_1_drms),
    ("true error within 3 x DRMS, %", |c| c.within_3_drms),
    ("heading within 1 sigma, %", |c| c.heading_within_1_sigma),
];

/// The percentile table over every drive's windows, by kind of window, then the
/// drives' consistency (`cons`, one per drive).
pub fn table(windows: &[&Window], cons: &[[Consistency; FILTERS]]) -> Vec<Row> {
    let mut rows = Vec::new();
    for kind in window_kinds(windows) {
        let ws: Vec<&Window> = windows.iter().copied().filter(|w| w.kind == kind).collect();
        kind_rows(kind.as_str(), &ws, &mut rows);
    }
    for (m, mode) in MODE_NAMES[..FILTERS].iter().enumerate() {
        // Drives whose truth does not know a figure (no heading) are left out of it.
        let v = |f: DriveFigure| -> Vec<f64> {
            cons.iter()
                .map(|c| 100.0 * f(&c[m]))
                .filter(|x| x.is_finite())
                .collect()
        };
        for (name, f) in WHOLE_DRIVE {
            let v = v(f);
            if !v.is_empty() {
                rows.push(row("whole drive", name, mode, &v));
            }
        }
    }
    rows
}

/// The gyro bias at the end of every stop of 10 s or more, over all drives (`stops`:
/// per drive, per mode): the estimate's error and the stop's own mean rate's, absolute,
/// and the share of stops within 2 reported sigmas (the filters only).
pub fn stop_rows(stops: &[&[Vec<StopBias>; 3]]) -> Vec<Row> {
    let mut rows = Vec::new();
    let kind = "stops >= 10 s";
    for (m, mode) in MODE_NAMES.iter().enumerate() {
        let all: Vec<&StopBias> = stops.iter().flat_map(|s| s[m].iter()).collect();
        if all.is_empty() {
            continue;
        }
        let est: Vec<f64> = all.iter().map(|s| s.estimate_error_dps.abs()).collect();
        rows.push(row(
            kind,
            "gyro bias error at the stop's end, deg/s",
            mode,
            &est,
        ));
        if m == 0 {
            let own: Vec<f64> = all.iter().map(|s| s.stop_mean_error_dps.abs()).collect();
            rows.push(row(
                kind,
                "the stop's own mean rate's error, deg/s",
                "",
                &own,
            ));
        }
        let with_sigma: Vec<&&StopBias> = all.iter().filter(|s| s.sigma_dps.is_finite()).collect();
        if m < FILTERS && !with_sigma.is_empty() {
            let inside = with_sigma
                .iter()
                .filter(|s| s.estimate_error_dps.abs() <= 2.0 * s.sigma_dps)
                .count();
            let share = 100.0 * inside as f64 / with_sigma.len() as f64;
            rows.push(row(kind, "stops within 2 bias sigmas, %", mode, &[share]));
        }
    }
    rows
}

/// The rows of the windows `ws`, all of kind `kind`.
fn kind_rows(kind: &'static str, ws: &[&Window], rows: &mut Vec<Row>) {
    for (name, f) in FIGURES {
        for (m, mode) in MODE_NAMES.iter().enumerate() {
            let v: Vec<f64> = ws.iter().filter_map(|w| f(w.report(m))).collect();
            rows.push(row(kind, name, mode, &v));
        }
    }
    // Paired per window: motion-aided against each other mode.
    for (m, ratio_name, better_name) in [
        (
            1,
            "end error ratio aided / conventional",
            "windows where aided is better, %",
        ),
        (
            2,
            "end error ratio aided / naive",
            "windows where aided beats naive, %",
        ),
    ] {
        let ratio: Vec<f64> = ws
            .iter()
            .filter(|w| w.report(m).end_error_m > 0.0)
            .map(|w| w.motion_aided.end_error_m / w.report(m).end_error_m)
            .collect();
        rows.push(row(kind, ratio_name, "", &ratio));
        let better = ws
            .iter()
            .filter(|w| w.motion_aided.end_error_m < w.report(m).end_error_m)
            .count();
        let share = if ws.is_empty() {
            vec![]
        } else {
            vec![100.0 * better as f64 / ws.len() as f64]
        };
        rows.push(row(kind, better_name, "", &share));
    }
    let mut push_nonempty = |figure: &'static str, mode: &'static str, v: Vec<f64>| {
        if !v.is_empty() {
            rows.push(row(kind, figure, mode, &v));
        }
    };
    // The smoother (`--smooth`): its largest error inside the window, and that against
    // the causal end error (issue 25's mark: at most a third).
    let smoothed: Vec<(&OutageReport, &OutageReport)> = ws
        .iter()
        .filter_map(|w| Some((w.smoothed.as_ref()?, &w.motion_aided)))
        .collect();
    push_nonempty(
        "end error, m",
        "aided smoothed",
        smoothed.iter().map(|(s, _)| s.end_error_m).collect(),
    );
    push_nonempty(
        "max error, m",
        "aided smoothed",
        smoothed.iter().map(|(s, _)| s.max_error_m).collect(),
    );
    push_nonempty(
        "smoothed max / causal end error",
        "",
        smoothed
            .iter()
            .filter(|(_, c)| c.end_error_m > 0.0)
            .map(|(s, c)| s.max_error_m / c.end_error_m)
            .collect(),
    );
    for (m, mode) in MODE_NAMES.iter().enumerate() {
        let lc = ws
            .iter()
            .filter_map(|w| w.loop_closure.as_ref()?[m].as_ref().map(|l| l.max_m));
        push_nonempty("loop closure (max of the drive), m", mode, lc.collect());
    }
    for (m, mode) in MODE_NAMES.iter().enumerate() {
        let sf = ws.iter().filter_map(|w| {
            Some(100.0 * (w.at_entry[m].gyro_sf? - w.truth_at_entry.gyro_sf?).abs())
        });
        push_nonempty("gyro scale error at entry, %", mode, sf.collect());
    }
    for (m, mode) in MODE_NAMES.iter().enumerate() {
        type Ends = fn(&Window, usize) -> (&TruthCalibration, &TruthCalibration);
        let ends: [(&str, Ends); 2] = [
            ("gyro bias error at entry, deg/s", |w, m| {
                (&w.at_entry[m], &w.truth_at_entry)
            }),
            ("gyro bias error at exit, deg/s", |w, m| {
                (&w.at_exit[m], &w.truth_at_exit)
            }),
        ];
        for (name, f) in ends {
            let b = ws.iter().filter_map(|w| {
                let (e, t) = f(w, m);
                Some((e.gyro_bias_dps? - t.gyro_bias_dps?).abs())
            });
            push_nonempty(name, mode, b.collect());
        }
    }
}
