//! `gpsdr eval`: both modes on drives with truth, per-outage errors, percentiles over
//! seeds, and (with --report) an HTML page of plots.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, bail};
use clap::Args;
use gpsdr_fusion::AidingMode;
use gpsdr_fusion::geodesy::Geodetic;
use gpsdr_replay::eval::{
    Calibration, Collector, Consistency, LoopClosure, OutageReport, Sample, TracePoint, Tracer,
    Truth, consistency, loop_closure, outage_report, percentile,
};
use gpsdr_replay::replay::nav_config;
use gpsdr_replay::report::{
    AIDED, CONVENTIONAL, Line, Series, TRUTH, class_svg, time_svg, to_local, track_svg,
};
use gpsdr_replay::{Outage, ReplayOptions, replay};
use serde::Serialize;
use serde_json::json;

/// Both modes against truth: per-outage errors, percentiles over seeds, HTML report.
///
/// Run both modes (motion-aided and conventional) on drives that have truth
/// (truth.csv) and report, per GPS outage and mode: the horizontal error at the end of
/// the outage, its maximum and RMS, the end error as a percentage of the distance
/// driven in the outage (at least 200 m), and the heading error; plus how often the
/// true error lay within the reported 1-sigma and 3-sigma. With --scenario and
/// --seeds, simulates the scenario for each seed first and reports percentiles.
/// Underground sections also get a loop-closure error (the DR displacement between
/// successive passes of the same place against the truth's).
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// Drive folders with truth.csv
    pub dirs: Vec<PathBuf>,
    /// Simulate this scenario (see `gpsdr sim`) instead of reading folders
    #[arg(long, value_name = "NAME", requires = "seeds")]
    pub scenario: Option<String>,
    /// Seeds to simulate, A..B inclusive (e.g. 1000..1029)
    #[arg(long, value_name = "A..B")]
    pub seeds: Option<SeedRange>,
    /// Simulate with the yaw sensor mounted tilted (the table's 20 deg variant)
    #[arg(long)]
    pub tilted: bool,
    /// Simulate with this sensor table instead of the committed tools/sim/sensors.toml
    /// (e.g. a mismatch run with every error magnitude doubled; the filters never read
    /// it)
    #[arg(long, value_name = "FILE")]
    pub sensor_table: Option<PathBuf>,
    /// Where simulated folders go
    #[arg(long, value_name = "DIR", default_value = "target/eval")]
    pub work: PathBuf,
    /// GPS outages, START:END seconds from the drive's start (repeatable)
    /// [default: the `outage` zones of each scenario.toml]. Its tunnels and underground
    /// sections, where the drive itself has no GPS, are always evaluated too.
    #[arg(long = "outage", value_name = "START:END")]
    pub outages: Vec<Outage>,
    /// One JSON object on standard output (schema: docs/FORMATS.md)
    #[arg(long)]
    pub json: bool,
    /// Write an HTML page with plots (track, errors, motion class, calibration), the
    /// percentile table and, over several drives, the end error's distribution to
    /// DIR/index.html
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
}

#[derive(Clone, Copy, Debug)]
pub struct SeedRange(pub u64, pub u64);

impl std::str::FromStr for SeedRange {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (a, b) = s
            .split_once("..")
            .ok_or_else(|| format!("seeds `{s}`: expected A..B"))?;
        let n = |x: &str| x.parse::<u64>().map_err(|e| format!("seeds `{s}`: {e}"));
        let (a, b) = (n(a)?, n(b)?);
        if a > b {
            return Err(format!("seeds `{s}`: A must not exceed B"));
        }
        Ok(SeedRange(a, b))
    }
}

const MODES: [AidingMode; 2] = [AidingMode::MotionAided, AidingMode::Conventional];
const MODE_NAMES: [&str; 2] = ["motion-aided", "conventional"];

/// One evaluated window in both modes.
#[derive(Clone, Debug, Serialize)]
pub struct Window {
    /// `outage` (software cut), `tunnel` or `underground`.
    pub kind: String,
    pub motion_aided: OutageReport,
    pub conventional: OutageReport,
    /// Underground sections: loop closure per mode.
    pub loop_closure: Option<[Option<LoopClosure>; 2]>,
    /// The calibration at the window's start, per mode, and the truth's.
    pub at_entry: [Calibration; 2],
    pub truth_at_entry: Calibration,
    /// The same at the window's end.
    pub at_exit: [Calibration; 2],
    pub truth_at_exit: Calibration,
}

/// One run of the core on a drive, kept for the plots.
pub struct ModeRun {
    pub samples: Vec<Sample>,
    pub trace: Vec<TracePoint>,
}

/// One drive, both modes.
pub struct DriveEval {
    pub dir: PathBuf,
    pub windows: Vec<Window>,
    pub consistency: [Consistency; 2],
    /// Seconds on the drive's clock of "0 s" (the first input).
    pub t0_s: f64,
    pub runs: Vec<ModeRun>,
    pub truth_m: Vec<(f64, f64)>,
    pub origin: Geodetic,
}

pub fn eval_drive(dir: &Path, outages: &[Outage]) -> anyhow::Result<DriveEval> {
    let folder = gpsdr_decode::drive_folder::DriveFolder::open(dir)
        .with_context(|| format!("opening {}", dir.display()))?;
    let Some(rows) = folder.truth()? else {
        bail!(
            "{}: no truth.csv, nothing to evaluate against",
            dir.display()
        )
    };
    let origin = rows.first().map_or(
        Geodetic {
            lat_deg: 0.0,
            lon_deg: 0.0,
            h_m: 0.0,
        },
        |r| Geodetic {
            lat_deg: r.lat_deg,
            lon_deg: r.lon_deg,
            h_m: 0.0,
        },
    );
    let mut last = f64::NEG_INFINITY;
    let truth_pts: Vec<Geodetic> = rows
        .iter()
        .filter(|r| {
            let keep = r.t_s - last >= 1.0 - 1e-9;
            if keep {
                last = r.t_s;
            }
            keep
        })
        .map(|r| Geodetic {
            lat_deg: r.lat_deg,
            lon_deg: r.lon_deg,
            h_m: 0.0,
        })
        .collect();
    let truth = Truth::new(rows);
    let mut per_mode = Vec::new();
    let mut runs = Vec::new();
    let mut cons = [Consistency::default(); 2];
    let mut t0_s = 0.0;
    for (i, mode) in MODES.into_iter().enumerate() {
        let opts = ReplayOptions {
            mode,
            outages: (!outages.is_empty()).then(|| outages.to_vec()),
            ..ReplayOptions::default()
        };
        let nominal = nav_config(&folder, &opts, 0.0)
            .odometer
            .kind
            .nominal_scale();
        let mut c = Collector::new(&truth);
        let mut tr = Tracer::new(&truth, nominal, 1.0);
        let s = replay(dir, &opts, |p| {
            c.push(p);
            tr.push(p);
        })
        .with_context(|| format!("replaying {}", dir.display()))?;
        t0_s = s.t0.as_secs_f64();
        let windows: Vec<(String, Outage)> = s
            .outages
            .iter()
            .map(|&o| ("outage".to_string(), o))
            .chain(s.gps_zones.iter().cloned())
            .collect();
        let reports: Vec<_> = windows
            .iter()
            .filter_map(|(kind, o)| {
                let r = outage_report(&c.samples, &truth, *o, s.t0)?;
                let (a, b) = (t0_s + r.start_s, t0_s + r.end_s);
                let lc = (kind == "underground").then(|| loop_closure(&tr.points, a, b, 5.0, 30.0));
                let entry = tr
                    .points
                    .iter()
                    .take_while(|p| p.t_s <= a)
                    .last()
                    .map_or(Calibration::default(), |p| p.estimated);
                let exit = tr
                    .points
                    .iter()
                    .take_while(|p| p.t_s <= b)
                    .last()
                    .map_or(Calibration::default(), |p| p.estimated);
                Some((
                    kind.clone(),
                    r,
                    lc,
                    [entry, exit],
                    [truth.calibration_at(a), truth.calibration_at(b)],
                ))
            })
            .collect();
        cons[i] = consistency(&c.samples);
        per_mode.push(reports);
        runs.push(ModeRun {
            samples: c.samples,
            trace: tr.points,
        });
    }
    let conv = per_mode.pop().expect("two modes");
    let aided = per_mode.pop().expect("two modes");
    let windows = aided
        .into_iter()
        .zip(conv)
        .map(|(a, c)| Window {
            kind: a.0,
            motion_aided: a.1,
            conventional: c.1,
            loop_closure: a.2.map(|x| [x, c.2.flatten()]),
            at_entry: [a.3[0], c.3[0]],
            truth_at_entry: a.4[0],
            at_exit: [a.3[1], c.3[1]],
            truth_at_exit: a.4[1],
        })
        .collect();
    Ok(DriveEval {
        dir: dir.to_path_buf(),
        windows,
        consistency: cons,
        t0_s,
        runs,
        truth_m: to_local(origin, truth_pts.into_iter()),
        origin,
    })
}

fn deg(v: Option<f64>) -> String {
    v.map_or("-".to_string(), |x| format!("{x:.2} deg"))
}

fn print_table(e: &DriveEval) {
    println!("{}", e.dir.display());
    if e.windows.is_empty() {
        println!("  no outage inside the truth's span (give one with --outage START:END)");
    }
    for w in &e.windows {
        let a = &w.motion_aided;
        println!(
            "  {} {:.0}..{:.0} s, {:.0} m driven",
            w.kind, a.start_s, a.end_s, a.distance_m
        );
        println!(
            "    {:<13} {:>9} {:>9} {:>9} {:>9} {:>11} {:>11}",
            "mode", "end m", "end %", "max m", "rms m", "hdg max", "hdg rms"
        );
        for (name, r) in MODE_NAMES.iter().zip([a, &w.conventional]) {
            println!(
                "    {:<13} {:>9.2} {:>9.2} {:>9.2} {:>9.2} {:>11} {:>11}",
                name,
                r.end_error_m,
                r.end_error_pct,
                r.max_error_m,
                r.rms_error_m,
                deg(r.heading_max_deg),
                deg(r.heading_rms_deg)
            );
        }
        if let Some(lc) = &w.loop_closure {
            for (name, l) in MODE_NAMES.iter().zip(lc) {
                if let Some(l) = l {
                    println!(
                        "    {name}: loop closure over {} passes: mean {:.2} m, max {:.2} m",
                        l.pairs, l.mean_m, l.max_m
                    );
                }
            }
        }
    }
    for (name, c) in MODE_NAMES.iter().zip(e.consistency) {
        println!(
            "  {name}: true error within 1 x DRMS {:.0} % and 3 x DRMS {:.0} % of the time; heading within 1 sigma {:.0} %, 3 sigma {:.0} % ({} samples)",
            100.0 * c.within_1_drms,
            100.0 * c.within_3_drms,
            100.0 * c.heading_within_1_sigma,
            100.0 * c.heading_within_3_sigma,
            c.samples
        );
    }
}

/// One row of the percentile table: a figure over all windows of one kind.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    pub kind: String,
    pub figure: &'static str,
    pub mode: &'static str,
    pub n: usize,
    pub p10: Option<f64>,
    pub p50: Option<f64>,
    pub p68: Option<f64>,
    pub p90: Option<f64>,
    pub p95: Option<f64>,
}

fn row(kind: &str, figure: &'static str, mode: &'static str, v: &[f64]) -> Row {
    Row {
        kind: kind.to_string(),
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

/// The kinds of the windows (`outage`, `tunnel`, `underground`), each once, sorted.
pub fn window_kinds<'a>(windows: &[&'a Window]) -> Vec<&'a str> {
    let mut kinds: Vec<&str> = windows.iter().map(|w| w.kind.as_str()).collect();
    kinds.sort_unstable();
    kinds.dedup();
    kinds
}

/// The percentile table over every drive's windows, by kind of window.
pub fn table(windows: &[&Window], cons: &[[Consistency; 2]]) -> Vec<Row> {
    let mut rows = Vec::new();
    for kind in window_kinds(windows) {
        let ws: Vec<&&Window> = windows.iter().filter(|w| w.kind == kind).collect();
        let by = |f: &dyn Fn(&OutageReport) -> Option<f64>, m: usize| -> Vec<f64> {
            ws.iter()
                .filter_map(|w| {
                    f(if m == 0 {
                        &w.motion_aided
                    } else {
                        &w.conventional
                    })
                })
                .collect()
        };
        type Fig = (&'static str, fn(&OutageReport) -> Option<f64>);
        let figs: [Fig; 4] = [
            ("end error, % of distance", |r| Some(r.end_error_pct)),
            ("end error, m", |r| Some(r.end_error_m)),
            ("max error, m", |r| Some(r.max_error_m)),
            ("heading max, deg", |r| r.heading_max_deg),
        ];
        for (name, f) in figs {
            for (m, mode) in MODE_NAMES.iter().enumerate() {
                rows.push(row(kind, name, mode, &by(&f, m)));
            }
        }
        let ratio: Vec<f64> = ws
            .iter()
            .filter(|w| w.conventional.end_error_m > 0.0)
            .map(|w| w.motion_aided.end_error_m / w.conventional.end_error_m)
            .collect();
        rows.push(row(
            kind,
            "end error ratio aided / conventional",
            "",
            &ratio,
        ));
        let better = ws
            .iter()
            .filter(|w| w.motion_aided.end_error_m < w.conventional.end_error_m)
            .count();
        let share = if ws.is_empty() {
            vec![]
        } else {
            vec![100.0 * better as f64 / ws.len() as f64]
        };
        rows.push(row(kind, "windows where aided is better, %", "", &share));
        for (m, mode) in MODE_NAMES.iter().enumerate() {
            let lc: Vec<f64> = ws
                .iter()
                .filter_map(|w| w.loop_closure.as_ref()?[m].as_ref().map(|l| l.max_m))
                .collect();
            if !lc.is_empty() {
                rows.push(row(kind, "loop closure (max of the drive), m", mode, &lc));
            }
        }
        for (m, mode) in MODE_NAMES.iter().enumerate() {
            let sf: Vec<f64> = ws
                .iter()
                .filter_map(|w| {
                    Some(100.0 * (w.at_entry[m].gyro_sf? - w.truth_at_entry.gyro_sf?).abs())
                })
                .collect();
            if !sf.is_empty() {
                rows.push(row(kind, "gyro scale error at entry, %", mode, &sf));
            }
        }
        for (m, mode) in MODE_NAMES.iter().enumerate() {
            for (name, f) in [
                ("gyro bias error at entry, deg/s", 0),
                ("gyro bias error at exit, deg/s", 1),
            ] {
                let b: Vec<f64> = ws
                    .iter()
                    .filter_map(|w| {
                        let (e, t) = if f == 0 {
                            (&w.at_entry[m], &w.truth_at_entry)
                        } else {
                            (&w.at_exit[m], &w.truth_at_exit)
                        };
                        Some((e.gyro_bias_dps? - t.gyro_bias_dps?).abs())
                    })
                    .collect();
                if !b.is_empty() {
                    rows.push(row(kind, name, mode, &b));
                }
            }
        }
    }
    for (m, mode) in MODE_NAMES.iter().enumerate() {
        let v = |f: fn(&Consistency) -> f64| -> Vec<f64> {
            cons.iter().map(|c| 100.0 * f(&c[m])).collect()
        };
        rows.push(row(
            "whole drive",
            "true error within 1 x DRMS, %",
            mode,
            &v(|c| c.within_1_drms),
        ));
        rows.push(row(
            "whole drive",
            "true error within 3 x DRMS, %",
            mode,
            &v(|c| c.within_3_drms),
        ));
        rows.push(row(
            "whole drive",
            "heading within 1 sigma, %",
            mode,
            &v(|c| c.heading_within_1_sigma),
        ));
    }
    rows
}

fn fmt(v: Option<f64>) -> String {
    v.map_or("-".into(), |x| format!("{x:.2}"))
}

fn print_rows(rows: &[Row]) {
    println!(
        "\n{:<12} {:<38} {:<13} {:>4} {:>8} {:>8} {:>8} {:>8} {:>8}",
        "windows", "figure", "mode", "n", "p10", "p50", "p68", "p90", "p95"
    );
    for r in rows {
        println!(
            "{:<12} {:<38} {:<13} {:>4} {:>8} {:>8} {:>8} {:>8} {:>8}",
            r.kind,
            r.figure,
            r.mode,
            r.n,
            fmt(r.p10),
            fmt(r.p50),
            fmt(r.p68),
            fmt(r.p90),
            fmt(r.p95)
        );
    }
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

fn html_rows(rows: &[Row]) -> String {
    let mut s = String::from(
        "<table><tr><th>windows</th><th>figure</th><th>mode</th><th>n</th><th>p10</th><th>p50</th><th>p68</th><th>p90</th><th>p95</th></tr>\n",
    );
    for r in rows {
        let _ = writeln!(
            s,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(&r.kind),
            esc(r.figure),
            r.mode,
            r.n,
            fmt(r.p10),
            fmt(r.p50),
            fmt(r.p68),
            fmt(r.p90),
            fmt(r.p95)
        );
    }
    s.push_str("</table>\n");
    s
}

fn plot_err(e: impl std::fmt::Display) -> anyhow::Error {
    anyhow::anyhow!("plotting: {e}")
}

/// One drive's plots into `out`, names prefixed `prefix`; returns its HTML section.
fn drive_section(e: &DriveEval, out: &Path, prefix: &str) -> anyhow::Result<String> {
    let t0 = e.t0_s;
    let windows: Vec<Outage> = e
        .windows
        .iter()
        .map(|w| Outage {
            start_s: w.motion_aided.start_s,
            end_s: w.motion_aided.end_s,
        })
        .collect();
    let colors = [AIDED, CONVENTIONAL];
    let series: Vec<Series<'_>> = e
        .runs
        .iter()
        .zip(MODE_NAMES)
        .zip(colors)
        .map(|((r, name), color)| Series {
            name,
            color,
            track_m: to_local(e.origin, r.trace.iter().map(|p| p.position)),
            samples: &r.samples,
        })
        .collect();
    let file = |n: &str| format!("{prefix}{n}.svg");
    track_svg(
        &out.join(file("track")),
        "Track: truth, conventional, motion-aided (east/north from the start)",
        &e.truth_m,
        &series,
    )
    .map_err(plot_err)?;
    // The first window close up: on a 50 km drive the whole track hides the error.
    if let Some(w) = windows.first() {
        let (a, b) = (t0 + w.start_s - 20.0, t0 + w.end_s + 20.0);
        let near = |r: &ModeRun| -> Vec<Geodetic> {
            r.trace
                .iter()
                .filter(|p| p.t_s >= a && p.t_s <= b)
                .map(|p| p.position)
                .collect()
        };
        let zoom: Vec<Series<'_>> = e
            .runs
            .iter()
            .zip(MODE_NAMES)
            .zip(colors)
            .map(|((r, name), color)| Series {
                name,
                color,
                track_m: to_local(e.origin, near(r).into_iter()),
                samples: &r.samples,
            })
            .collect();
        let truth_near: Vec<Geodetic> = e.runs[0]
            .trace
            .iter()
            .filter(|p| p.t_s >= a && p.t_s <= b)
            .filter_map(|p| p.truth_position)
            .collect();
        track_svg(
            &out.join(file("track_window")),
            &format!(
                "Track of the first window, {:.0} to {:.0} s (and 20 s either side)",
                w.start_s, w.end_s
            ),
            &to_local(e.origin, truth_near.into_iter()),
            &zoom,
        )
        .map_err(plot_err)?;
    }
    // Errors at 1 Hz: enough for the eye, and small files on hour-long drives.
    let every_second = |r: &ModeRun, f: fn(&Sample) -> Option<f64>| -> Vec<(f64, f64)> {
        let mut last = f64::NEG_INFINITY;
        r.samples
            .iter()
            .filter(|s| {
                let keep = s.t_s - last >= 1.0 - 1e-9;
                if keep {
                    last = s.t_s;
                }
                keep
            })
            .filter_map(|s| f(s).map(|v| (s.t_s - t0, v)))
            .collect()
    };
    let lines = |f: fn(&Sample) -> Option<f64>| -> Vec<Line<'_>> {
        e.runs
            .iter()
            .zip(MODE_NAMES)
            .zip(colors)
            .map(|((r, name), color)| Line {
                name,
                color,
                thin: false,
                points: every_second(r, f),
            })
            .collect()
    };
    time_svg(
        &out.join(file("position_error")),
        "Horizontal position error (windows without GPS shaded)",
        "error, m",
        &windows,
        &lines(|s| Some(s.h_err_m)),
        1.0,
    )
    .map_err(plot_err)?;
    time_svg(
        &out.join(file("heading_error")),
        "Heading error, estimate - truth (windows without GPS shaded)",
        "error, deg",
        &windows,
        &lines(|s| s.heading_err_deg),
        0.5,
    )
    .map_err(plot_err)?;
    let classes: Vec<_> = e.runs[0]
        .trace
        .iter()
        .map(|p| (p.t_s - t0, p.class))
        .collect();
    class_svg(
        &out.join(file("motion_class")),
        "Motion class (motion-aided run)",
        &windows,
        &classes,
    )
    .map_err(plot_err)?;
    type Cal = fn(&Calibration) -> Option<f64>;
    let cal_plots: [(&str, &str, &str, Cal, f64); 3] = [
        ("gyro_bias", "Gyro bias", "deg/s", |c| c.gyro_bias_dps, 0.02),
        (
            "gyro_scale",
            "Gyro scale error (measured / true rate - 1)",
            "%",
            |c| c.gyro_sf.map(|x| 100.0 * (x - 1.0)),
            0.5,
        ),
        (
            "odo_scale",
            "Odometer scale error (wheel / true distance - 1)",
            "%",
            |c| c.odo_sf.map(|x| 100.0 * (x - 1.0)),
            0.5,
        ),
    ];
    for (name, title, unit, f, floor) in cal_plots {
        let mut ls: Vec<Line<'_>> = e
            .runs
            .iter()
            .zip(MODE_NAMES)
            .zip(colors)
            .map(|((r, name), color)| Line {
                name,
                color,
                thin: false,
                points: r
                    .trace
                    .iter()
                    .filter_map(|p| f(&p.estimated).map(|v| (p.t_s - t0, v)))
                    .collect(),
            })
            .collect();
        let truth: Vec<(f64, f64)> = e.runs[0]
            .trace
            .iter()
            .filter_map(|p| f(&p.truth).map(|v| (p.t_s - t0, v)))
            .collect();
        if !truth.is_empty() {
            ls.push(Line {
                name: "truth",
                color: TRUTH,
                thin: true,
                points: truth,
            });
        }
        time_svg(
            &out.join(file(name)),
            &format!("{title}: estimated and true"),
            unit,
            &windows,
            &ls,
            floor,
        )
        .map_err(plot_err)?;
    }

    let mut s = String::new();
    let _ = writeln!(s, "<h2>{}</h2>", esc(&e.dir.display().to_string()));
    s.push_str("<table><tr><th>window</th><th>s</th><th>m driven</th><th>mode</th><th>end, m</th><th>end, %</th><th>max, m</th><th>RMS, m</th><th>heading max, deg</th><th>loop closure max, m</th></tr>\n");
    for w in &e.windows {
        for (m, r) in [&w.motion_aided, &w.conventional].into_iter().enumerate() {
            let lc = w
                .loop_closure
                .as_ref()
                .and_then(|l| l[m].as_ref())
                .map_or("-".into(), |l| format!("{:.2}", l.max_m));
            let _ = writeln!(
                s,
                "<tr><td>{}</td><td>{:.0}-{:.0}</td><td>{:.0}</td><td>{}</td><td>{:.2}</td><td>{:.2}</td><td>{:.2}</td><td>{:.2}</td><td>{}</td><td>{}</td></tr>",
                w.kind,
                r.start_s,
                r.end_s,
                r.distance_m,
                MODE_NAMES[m],
                r.end_error_m,
                r.end_error_pct,
                r.max_error_m,
                r.rms_error_m,
                fmt(r.heading_max_deg),
                lc
            );
        }
    }
    s.push_str("</table>\n");
    for (m, c) in e.consistency.iter().enumerate() {
        let _ = writeln!(
            s,
            "<p>{}: true error within 1 x DRMS {:.0} %, 3 x DRMS {:.0} % of the time; heading within 1 sigma {:.0} %.</p>",
            MODE_NAMES[m],
            100.0 * c.within_1_drms,
            100.0 * c.within_3_drms,
            100.0 * c.heading_within_1_sigma
        );
    }
    let zoomed = (!e.windows.is_empty()).then_some("track_window");
    for n in ["track"].into_iter().chain(zoomed).chain([
        "position_error",
        "heading_error",
        "motion_class",
        "gyro_bias",
        "gyro_scale",
        "odo_scale",
    ]) {
        let _ = writeln!(s, "<p><img src=\"{}\" alt=\"{n}\"></p>", file(n));
    }
    Ok(s)
}

/// Simulate one drive folder: the committed table through `gpsdr sim`'s own call, or
/// another table through the same simulate and write steps.
fn simulate(
    name: &str,
    seed: u64,
    tilted: bool,
    table: Option<&gpsdr_sim::SensorTable>,
    out: &Path,
) -> anyhow::Result<()> {
    let Some(table) = table else {
        gpsdr_sim::run(&gpsdr_sim::SimArgs {
            scenario: name.to_string(),
            seed,
            out: out.to_path_buf(),
            car: gpsdr_sim::Car::Hyundai,
            tilted,
            from_s: None,
            duration_s: None,
        })?;
        return Ok(());
    };
    let scenario = gpsdr_sim::scenario::by_name(name)?;
    let opt = gpsdr_sim::SimOptions {
        seed,
        car: gpsdr_sim::Car::Hyundai,
        tilted,
        from_s: None,
        duration_s: None,
    };
    let drive = gpsdr_sim::simulate(&scenario, table, opt)?;
    gpsdr_sim::output::write_folder(&drive, table, out)?;
    Ok(())
}

fn page(title: &str, table: &str, sections: &str) -> String {
    format!(
        r#"<!doctype html><html><head><meta charset="utf-8"><title>{t}</title>
<style>body{{font-family:sans-serif;max-width:1000px;margin:2em auto}}table{{border-collapse:collapse;margin:1em 0}}td,th{{border:1px solid #ccc;padding:3px 8px;text-align:right}}td:first-child,td:nth-child(2){{text-align:left}}img{{max-width:100%}}</style></head><body>
<h1>{t}</h1>
<p>Motion-aided: the paper's method (the gyro is corrected while stopped or driving straight, with or without GPS). Conventional: the same core whose only heading reference is GPS. Windows: software GPS outages (<code>outage</code>) and the drive's own tunnels and underground sections; errors against truth.csv. End error % is of the distance driven in the window (at least 200 m).</p>
<h2>Percentiles over all drives</h2>
{table}
{sections}
</body></html>
"#,
        t = esc(title)
    )
}

pub fn run(a: &EvalArgs) -> anyhow::Result<()> {
    let started = Instant::now();
    let mut dirs = a.dirs.clone();
    let sensor_table = match &a.sensor_table {
        Some(f) => {
            let text =
                std::fs::read_to_string(f).with_context(|| format!("reading {}", f.display()))?;
            Some(
                gpsdr_sim::SensorTable::from_toml_str(&text)
                    .with_context(|| format!("sensor table {}", f.display()))?,
            )
        }
        None => None,
    };
    if let (Some(name), Some(SeedRange(lo, hi))) = (&a.scenario, a.seeds) {
        for seed in lo..=hi {
            let tilt = match (a.tilted, &a.sensor_table) {
                (true, None) => "-tilted".to_string(),
                (t, Some(f)) => format!(
                    "{}-{}",
                    if t { "-tilted" } else { "" },
                    f.file_stem().and_then(|x| x.to_str()).unwrap_or("table")
                ),
                (false, None) => String::new(),
            };
            let out = a.work.join(format!("{name}{tilt}-{seed}"));
            {
                eprintln!(
                    "gpsdr eval: simulating {name} seed {seed} ({} of {}, {:.0} s so far)",
                    seed - lo + 1,
                    hi - lo + 1,
                    started.elapsed().as_secs_f64()
                );
            }
            simulate(name, seed, a.tilted, sensor_table.as_ref(), &out)
                .with_context(|| format!("simulating {name} seed {seed}"))?;
            dirs.push(out);
        }
    }
    if dirs.is_empty() {
        bail!("nothing to evaluate: give drive folders, or --scenario NAME --seeds A..B");
    }
    if let Some(r) = &a.report {
        std::fs::create_dir_all(r).with_context(|| format!("creating {}", r.display()))?;
    }
    let mut evals = Vec::new();
    let mut sections = String::new();
    for (i, d) in dirs.iter().enumerate() {
        if dirs.len() > 1 {
            eprintln!(
                "gpsdr eval: {} ({} of {}, {:.0} s so far)",
                d.display(),
                i + 1,
                dirs.len(),
                started.elapsed().as_secs_f64()
            );
        }
        let mut e = eval_drive(d, &a.outages)?;
        if !a.json {
            print_table(&e);
        }
        if let Some(r) = &a.report {
            sections.push_str(&drive_section(&e, r, &format!("d{i}-"))?);
        }
        // The samples are only for the plots: drop them, a sweep keeps 30 drives.
        e.runs.clear();
        evals.push(e);
    }
    let windows: Vec<&Window> = evals.iter().flat_map(|e| e.windows.iter()).collect();
    let cons: Vec<[Consistency; 2]> = evals.iter().map(|e| e.consistency).collect();
    let rows = table(&windows, &cons);
    let pct = |k: usize| -> Vec<f64> {
        windows
            .iter()
            .map(|w| {
                if k == 0 {
                    w.motion_aided.end_error_pct
                } else {
                    w.conventional.end_error_pct
                }
            })
            .collect()
    };
    if a.json {
        let percentiles = |v: Vec<f64>| json!({"p50": percentile(&v, 50.0), "p68": percentile(&v, 68.0), "p95": percentile(&v, 95.0), "windows": v.len()});
        let drives: Vec<_> = evals
            .iter()
            .map(|e| {
                json!({
                    "dir": e.dir.display().to_string(),
                    "outages": e.windows,
                    "consistency": {"motion_aided": e.consistency[0], "conventional": e.consistency[1]},
                })
            })
            .collect();
        let out = json!({
            "drives": drives,
            "end_error_pct": {"motion_aided": percentiles(pct(0)), "conventional": percentiles(pct(1))},
            "table": rows,
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else if evals.len() > 1 {
        print_rows(&rows);
    }
    if let Some(r) = &a.report {
        let title = match (&a.scenario, a.seeds) {
            (Some(n), Some(SeedRange(lo, hi))) => format!("gpsdr eval: {n}, seeds {lo} to {hi}"),
            _ => "gpsdr eval".to_string(),
        };
        let index = r.join("index.html");
        let table_html = html_rows(&rows) + &super::eval_distribution::section(&windows, r)?;
        std::fs::write(&index, page(&title, &table_html, &sections))
            .with_context(|| format!("writing {}", index.display()))?;
        eprintln!("gpsdr eval: open {} in a browser", index.display());
    }
    eprintln!(
        "gpsdr eval: {} drives in {:.1} s",
        evals.len(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}
