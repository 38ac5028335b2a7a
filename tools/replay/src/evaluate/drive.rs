//! One drive evaluated: both modes against the truth, every window without GPS (the
//! software outages and the drive's own tunnels and underground sections).

use std::path::{Path, PathBuf};

use gpsdr_fusion::geodesy::Geodetic;

use super::mode_run::{FILTERS, MODES, replay_against_truth};
use super::stop_bias::{StopBias, StopBiasCollector};
use super::truth_track::DriveTruth;
use super::{EvalError, Window, WindowKind};
use crate::eval::{
    Consistency, LoopClosure, OutageReport, Sample, TracePoint, Tracer, Truth, TruthCalibration,
    consistency, loop_closure, outage_report,
};
use crate::replay::nav_config;
use crate::report::to_local;
use crate::{Outage, ReplayOptions, ReplaySummary};
use gpsdr_core_input::Preset;

/// One run of the core on a drive, kept for the plots.
pub struct ModeRun {
    pub samples: Vec<Sample>,
    pub trace: Vec<TracePoint>,
}

/// One drive, every mode.
pub struct DriveEval {
    pub dir: PathBuf,
    pub windows: Vec<Window>,
    /// The filters' (the first [`super::FILTERS`] of [`MODES`]).
    pub consistency: [Consistency; FILTERS],
    /// Per mode, as [`MODES`]: the bias at the end of every stop of 10 s or more.
    pub stop_bias: [Vec<StopBias>; 3],
    /// Seconds on the drive's clock of "0 s" (the first input).
    pub t0_s: f64,
    /// Per mode, as [`MODES`]; empty once the plots are drawn (see [`DriveEval::drop_runs`]).
    pub runs: Vec<ModeRun>,
    /// The truth's track at 1 Hz, east/north metres from `origin`.
    pub truth_m: Vec<(f64, f64)>,
    pub origin: Geodetic,
}

impl DriveEval {
    /// Drops the samples, which only the plots need: a sweep keeps 30 drives.
    pub fn drop_runs(&mut self) {
        self.runs.clear();
    }
}

/// One window in one mode.
struct ModeWindow {
    kind: WindowKind,
    report: OutageReport,
    loop_closure: Option<Option<LoopClosure>>,
    /// The estimate at the window's entry and exit, and the truth's.
    estimated: [TruthCalibration; 2],
    truth: [TruthCalibration; 2],
}

/// Evaluates `dir` (which must have truth.csv) in both modes; `outages` empty: the
/// folder's scenario.toml `outage` zones.
pub fn eval_drive(dir: &Path, outages: &[Outage]) -> Result<DriveEval, EvalError> {
    eval_drive_with(dir, outages, gpsdr_fusion::Estimator::Cascade, None, false)
}

/// [`eval_drive`] with the filters' `estimator` (the naive reference is the same either
/// way) and a named configuration of the core (`None`: the folder's nav.toml's, or the
/// defaults); `smooth`: motion-aided smoothed too (the joint estimator's smoother: then
/// `estimator` must be the joint one, so that causal and smoothed are one filter).
pub fn eval_drive_with(
    dir: &Path,
    outages: &[Outage],
    estimator: gpsdr_fusion::Estimator,
    preset: Option<Preset>,
    smooth: bool,
) -> Result<DriveEval, EvalError> {
    let d = DriveTruth::open(dir, 1.0)?;
    // The folder's nav.toml may name one (the replay reads it too; its errors show there).
    let preset = preset.or_else(|| crate::replay::nav_toml(dir).ok().and_then(|n| n.preset));
    let mut per_mode = Vec::new();
    let mut runs = Vec::new();
    let mut cons = [Consistency::default(); FILTERS];
    let mut t0_s = 0.0;
    let mut stop_bias: [Vec<StopBias>; 3] = Default::default();
    for (i, mode) in MODES.into_iter().enumerate() {
        let opts = ReplayOptions {
            outages: (!outages.is_empty()).then(|| outages.to_vec()),
            preset,
            estimator,
            ..mode.options()
        };
        let cfg = nav_config(&d.folder, &opts, 0.0, &Default::default());
        let nominal = cfg.odometer.kind.nominal_scale();
        let gyro = preset.map(|_| cfg.gyro.model);
        let mut tr = Tracer::new(&d.truth, nominal, 1.0).with_nominal_gyro(gyro);
        let mut sb = StopBiasCollector::new(&d.truth).with_nominal_gyro(gyro);
        let run = replay_against_truth(dir, &d.truth, &opts, |p| {
            tr.push(p);
            sb.push(p);
        })?;
        sb.close();
        stop_bias[i] = sb.stops;
        t0_s = run.summary.t0.as_secs_f64();
        per_mode.push(mode_windows(
            &run.samples,
            &tr.points,
            &d.truth,
            &run.summary,
        ));
        if let Some(c) = cons.get_mut(i) {
            *c = consistency(&run.samples);
        }
        runs.push(ModeRun {
            samples: run.samples,
            trace: tr.points,
        });
    }
    let smoothed = if smooth {
        smoothed_windows(dir, &d.truth, outages, preset)?
    } else {
        Vec::new()
    };
    let naive = per_mode.pop().expect("three modes");
    let conv = per_mode.pop().expect("three modes");
    let aided = per_mode.pop().expect("three modes");
    let mut smoothed = smoothed.into_iter();
    let windows = aided
        .into_iter()
        .zip(conv)
        .zip(naive)
        .map(|((a, c), n)| Window {
            kind: a.kind,
            motion_aided: a.report,
            conventional: c.report,
            naive: n.report,
            smoothed: smoothed.next(),
            loop_closure: a
                .loop_closure
                .map(|x| [x, c.loop_closure.flatten(), n.loop_closure.flatten()]),
            at_entry: [a.estimated[0], c.estimated[0], n.estimated[0]],
            truth_at_entry: a.truth[0],
            at_exit: [a.estimated[1], c.estimated[1], n.estimated[1]],
            truth_at_exit: a.truth[1],
        })
        .collect();
    Ok(DriveEval {
        dir: dir.to_path_buf(),
        windows,
        consistency: cons,
        stop_bias,
        t0_s,
        runs,
        truth_m: to_local(d.origin, d.track.into_iter()),
        origin: d.origin,
    })
}

/// The motion-aided run smoothed ([`crate::smooth`]), its windows' figures in the order
/// of [`mode_windows`]'s (the same run: the same windows).
fn smoothed_windows(
    dir: &Path,
    truth: &Truth,
    outages: &[Outage],
    preset: Option<Preset>,
) -> Result<Vec<OutageReport>, EvalError> {
    let opts = ReplayOptions {
        outages: (!outages.is_empty()).then(|| outages.to_vec()),
        preset,
        estimator: gpsdr_fusion::Estimator::Joint,
        ..MODES[0].options()
    };
    let mut c = crate::eval::Collector::new(truth);
    let (s, _) = crate::smooth::replay_smoothed(dir, &opts, |p| c.push(p)).map_err(|source| {
        EvalError::Replay {
            dir: dir.to_path_buf(),
            source: Box::new(source),
        }
    })?;
    Ok(window_spans(&s)
        .filter_map(|(_, o)| outage_report(&c.samples, truth, o, s.t0))
        .collect())
}

/// The windows of a run: the software outages first, then the drive's zones without
/// GPS.
fn window_spans(s: &ReplaySummary) -> impl Iterator<Item = (WindowKind, Outage)> + '_ {
    s.outages.iter().map(|&o| (WindowKind::Outage, o)).chain(
        s.gps_zones
            .iter()
            .filter_map(|(k, o)| Some((WindowKind::from_zone(k)?, *o))),
    )
}

/// Every window of one run inside the truth's span: the software outages first, then
/// the drive's zones without GPS.
fn mode_windows(
    samples: &[Sample],
    trace: &[TracePoint],
    truth: &Truth,
    s: &ReplaySummary,
) -> Vec<ModeWindow> {
    let t0_s = s.t0.as_secs_f64();
    let at = |t_s: f64| {
        trace
            .iter()
            .take_while(|p| p.t_s <= t_s)
            .last()
            .map_or(TruthCalibration::default(), |p| p.estimated)
    };
    window_spans(s)
        .filter_map(|(kind, o)| {
            let report = outage_report(samples, truth, o, s.t0)?;
            let (a, b) = (t0_s + report.start_s, t0_s + report.end_s);
            let lc =
                (kind == WindowKind::Underground).then(|| loop_closure(trace, a, b, 5.0, 30.0));
            Some(ModeWindow {
                kind,
                report,
                loop_closure: lc,
                estimated: [at(a), at(b)],
                truth: [truth.calibration_at(a), truth.calibration_at(b)],
            })
        })
        .collect()
}
