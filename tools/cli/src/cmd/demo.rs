//! `gpsdr demo`: the main job on data that needs no hardware: a drive with a GPS
//! outage, dead-reckoned three ways, measured against truth, plotted.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args;
use gpsdr_fusion::geodesy::Geodetic;
use gpsdr_replay::eval::Truth;
use gpsdr_replay::eval::{OutageReport, outage_report};
use gpsdr_replay::evaluate::html::write_page;
use gpsdr_replay::evaluate::text::two_decimals;
use gpsdr_replay::evaluate::{DriveTruth, EvalError, MODE_NAMES, MODES, replay_against_truth};
use gpsdr_replay::report::{AIDED, CONVENTIONAL, NAIVE, Series, error_svg, to_local, track_svg};
use gpsdr_replay::{Outage, ReplayOptions, ReplaySummary};

/// The demo: a real drive with GPS cut, dead-reckoned three ways, measured, plotted.
///
/// Replay a drive with a GPS outage three ways (motion-aided: the paper's method;
/// conventional: GPS-only gyro calibration; naive: the reference dead reckoner every
/// evaluation runs, its bias from stops, its heading and position reset by every fix),
/// compare each with the drive's truth, print the figures and write
/// plots and an HTML page. The default drive is the real RAV4 minute in
/// tests/data/rav4/drive (comma2k19: a Toyota's CAN bus and u-blox fixes).
///
/// Then the live run: the same drive through the real system, gpsdr-can and gpsdr-gps
/// replaying the logs (the GPS log without the outage's sentences) and gpsdrd fusing, as
/// separate processes on a private iceoryx2 bus, the pose shown as it comes; its error
/// is compared with the offline motion-aided run's (the receiver's silence is not quite
/// a software cut: the figures differ by centimetres). Needs gpsdr-gps, gpsdr-can and gpsdrd beside gpsdr (built on the
/// first run through cargo); `--offline` skips it.
#[derive(Debug, Args)]
pub struct DemoArgs {
    /// A drive folder with truth.csv [default: the RAV4 minute in this repository]
    #[arg(long, value_name = "DIR")]
    pub drive: Option<PathBuf>,
    /// The GPS outage, START:END seconds from the drive's start
    #[arg(long, value_name = "START:END", default_value = "20:50")]
    pub outage: Outage,
    /// Where the plots, the poses and index.html go
    #[arg(long, value_name = "DIR", default_value = "target/demo")]
    pub out: PathBuf,
    /// Only the offline replays: skip the live run through the real processes
    #[arg(long)]
    pub offline: bool,
    /// Pace of the live run, times real time (the CAN log's clock)
    #[arg(long, value_name = "X", default_value_t = 4.0)]
    pub speed: f64,
    /// Show the live run in a browser: `gpsdr view` of its bus (prints the URL, serves
    /// until SIGINT or SIGTERM after the run)
    #[arg(long, conflicts_with = "offline")]
    pub view: bool,
    /// The view's address and port (port 0: a free one)
    #[arg(
        long,
        value_name = "ADDR:PORT",
        default_value = "127.0.0.1:8080",
        requires = "view"
    )]
    pub listen: std::net::SocketAddr,
}

/// The RAV4 minute in the repository, as a clean path (the page shows it: not
/// `tools/cli/../../tests/data/...`).
fn default_drive() -> PathBuf {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/rav4/drive");
    p.canonicalize().unwrap_or(p)
}

struct Run {
    name: &'static str,
    report: OutageReport,
    samples: Vec<gpsdr_replay::eval::Sample>,
    track: Vec<Geodetic>,
}

pub fn run(a: &DemoArgs) -> anyhow::Result<()> {
    let dir = a.drive.clone().unwrap_or_else(default_drive);
    let drive = DriveTruth::open(&dir, 0.0).map_err(|e| match e {
        EvalError::NoTruth { dir } => {
            anyhow::anyhow!("{}: the demo needs truth.csv", dir.display())
        }
        e => e.into(),
    })?;
    let (truth, origin) = (&drive.truth, drive.origin);
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    println!(
        "gpsdr demo: {} with GPS cut from {} s to {} s",
        dir.display(),
        a.outage.start_s,
        a.outage.end_s
    );

    let (runs, first) = offline_runs(&dir, truth, a.outage)?;
    print_table(&runs);
    let t0 = first.t0.as_secs_f64();
    let (track, error) = plots(&a.out, origin, &drive.track, t0, a.outage, &runs)?;
    let page = a.out.join("index.html");
    write_page(&page, "gpsdr demo", STYLE, &body(&dir, a.outage, &runs))?;
    let mut view = None;
    if !a.offline {
        let (poses, lsb) = (first.poses, first.yaw_lsb_dps);
        let live = crate::cmd::demo_live::run(&crate::cmd::demo_live::LiveRun {
            drive: &dir,
            outage: a.outage,
            out: &a.out,
            speed: a.speed,
            lsb_dps: lsb,
            expected: usize::try_from(poses).unwrap_or(usize::MAX),
            truth,
            t0_s: t0,
            view: a.view.then_some(a.listen),
        })?;
        let offline_end = runs[0].report.end_error_m;
        println!(
            "  live pipeline: {} of {poses} poses in {:.1} s; at the end of the outage {} \
             (offline motion-aided: {offline_end:.2} m), max {:.2} m",
            live.poses,
            live.wall_s,
            live.end_error_m
                .map_or("no position".to_owned(), |e| format!("{e:.2} m")),
            live.max_error_m
        );
        view = live.view;
    }
    println!(
        "\nplots: {} and {}\nopen {} in a browser",
        track.display(),
        error.display(),
        page.display()
    );
    if let Some(v) = view {
        v.serve_until_signal()?;
    }
    Ok(())
}

/// The drive replayed three ways with GPS cut over `outage`, and the first run's summary.
fn offline_runs(
    dir: &Path,
    truth: &Truth,
    outage: Outage,
) -> anyhow::Result<(Vec<Run>, ReplaySummary)> {
    let mut runs = Vec::new();
    let mut first = None;
    for (name, mode) in MODE_NAMES.into_iter().zip(MODES) {
        let opts = ReplayOptions {
            outages: Some(vec![outage]),
            ..mode.options()
        };
        let mut track = Vec::new();
        let mut last_t = f64::NEG_INFINITY;
        let run = replay_against_truth(dir, truth, &opts, |p| {
            let t = p.t.as_secs_f64();
            if let (Some(pos), true) = (
                p.position.filter(|_| p.heading_deg.is_some()),
                t - last_t >= 0.1,
            ) {
                track.push(pos);
                last_t = t;
            }
        })?;
        let s = &run.summary;
        first.get_or_insert_with(|| s.clone());
        let report = outage_report(&run.samples, truth, outage, s.t0)
            .ok_or(EvalError::OutageOutsideTruth)?;
        runs.push(Run {
            name,
            report,
            samples: run.samples,
            track,
        });
    }
    Ok((runs, first.expect("three runs")))
}

fn print_table(runs: &[Run]) {
    println!(
        "\n  {:<28} {:>10} {:>12} {:>10} {:>14}",
        "", "end error", "% of dist.", "max error", "heading max"
    );
    for r in runs {
        let h = r
            .report
            .heading_max_deg
            .map_or("-".into(), |x| format!("{x:.2} deg"));
        println!(
            "  {:<28} {:>8.2} m {:>10.2} % {:>8.2} m {:>14}",
            r.name, r.report.end_error_m, r.report.end_error_pct, r.report.max_error_m, h
        );
    }
    println!(
        "  ({:.0} m driven during the outage)",
        runs[0].report.distance_m
    );
}

/// `track.svg` and `error.svg` into `out`; returns their paths.
fn plots(
    out: &Path,
    origin: Geodetic,
    truth_track: &[Geodetic],
    t0: f64,
    outage: Outage,
    runs: &[Run],
) -> anyhow::Result<(PathBuf, PathBuf)> {
    let series: Vec<Series<'_>> = runs
        .iter()
        .zip([AIDED, CONVENTIONAL, NAIVE])
        .map(|(r, color)| Series {
            name: r.name,
            color,
            track_m: to_local(origin, r.track.iter().copied()),
            samples: &r.samples,
        })
        .collect();
    let truth_m = to_local(origin, truth_track.iter().copied());
    let track = out.join("track.svg");
    let error = out.join("error.svg");
    track_svg(&track, "Track: truth and dead reckoning", &truth_m, &series)
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    error_svg(
        &error,
        "Horizontal error (GPS outage shaded)",
        t0,
        &[outage],
        &series,
    )
    .map_err(|e| anyhow::anyhow!("{e}"))?;
    Ok((track, error))
}

const STYLE: &str = "body{font-family:sans-serif;max-width:960px;margin:2em auto}table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:4px 10px;text-align:right}td:first-child{text-align:left}";

/// The page's body: the drive, the table of runs, the plots.
fn body(dir: &Path, o: Outage, runs: &[Run]) -> String {
    let mut rows = String::new();
    for r in runs {
        let _ = writeln!(
            rows,
            "<tr><td>{}</td><td>{:.2}</td><td>{:.2}</td><td>{:.2}</td><td>{:.2}</td><td>{}</td></tr>",
            r.name,
            r.report.end_error_m,
            r.report.end_error_pct,
            r.report.max_error_m,
            r.report.rms_error_m,
            two_decimals(r.report.heading_max_deg)
        );
    }
    format!(
        r#"<p>Drive: <code>{dir}</code>. GPS cut from {a} s to {b} s after the start; {d:.0} m driven without GPS.</p>
<table><tr><th>run</th><th>end error, m</th><th>% of distance</th><th>max, m</th><th>RMS, m</th><th>heading max, deg</th></tr>
{rows}</table>
<p><img src="track.svg" alt="track"></p><p><img src="error.svg" alt="error against time"></p>
"#,
        dir = dir.display(),
        a = o.start_s,
        b = o.end_s,
        d = runs[0].report.distance_m,
    )
}
