//! `replay`: a drive folder through the decoder, the adapter and the core, in receive
//! order, with software GPS outages.

use gpsdr_core_input::{Adapter, AdapterCounts, CoreInput, NavToml, NoiseSettings, Preset};
use gpsdr_decode::drive_folder::{
    DriveConfig, DriveCounts, DriveError, DriveFolder, DriveInput, load_mapping,
};
use gpsdr_fusion::{
    AidingMode, MonoTime, NaiveDeadReckoner, NavConfig, Navigator, Pose,
    config::Estimator as FilterEstimator,
};
use std::path::{Path, PathBuf};

/// A software GPS outage: fixes valid in `[start_s, end_s)` seconds after the drive's
/// first input are not given to the core.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outage {
    pub start_s: f64,
    pub end_s: f64,
}

impl std::str::FromStr for Outage {
    type Err = String;
    /// `START:END`, seconds from the start of the drive.
    fn from_str(s: &str) -> Result<Self, String> {
        let (a, b) = s
            .split_once(':')
            .ok_or_else(|| format!("outage `{s}`: expected START:END in seconds"))?;
        let num = |x: &str| {
            x.trim()
                .parse::<f64>()
                .map_err(|e| format!("outage `{s}`: `{x}` is not a number ({e})"))
        };
        let (start_s, end_s) = (num(a)?, num(b)?);
        if !(start_s.is_finite() && end_s.is_finite() && start_s < end_s) {
            return Err(format!("outage `{s}`: START must be before END"));
        }
        Ok(Outage { start_s, end_s })
    }
}

#[derive(Clone, Debug)]
pub struct ReplayOptions {
    pub mode: AidingMode,
    /// The filters behind the classifier: the cascade (default) or the joint filter.
    pub estimator: FilterEstimator,
    /// Outages; `None`: the `outage` zones of the folder's scenario.toml, if any.
    pub outages: Option<Vec<Outage>>,
    /// Use this mapping instead of the folder's.
    pub mapping: Option<PathBuf>,
    /// Metres per wheel pulse assumed at start (the paper's 0.4203).
    pub metres_per_pulse: f64,
    /// Run the naive reference ([`gpsdr_fusion::naive`]) instead of the filters:
    /// the bias from stops, heading and position reset by every fix. `mode` is then
    /// unused.
    pub naive: bool,
    /// The rear track width, m: use the rear wheels' speed difference as a second yaw
    /// rate (confirms straight, checks the gyro scale without GPS). `None`: off.
    pub track_m: Option<f64>,
    /// A named configuration of the core instead of its defaults
    /// ([`gpsdr_core_input::preset`]); `None`: the folder's nav.toml's, if any.
    pub preset: Option<Preset>,
    pub drive: DriveConfig,
}

impl Default for ReplayOptions {
    fn default() -> Self {
        ReplayOptions {
            mode: AidingMode::MotionAided,
            estimator: FilterEstimator::Cascade,
            outages: None,
            mapping: None,
            metres_per_pulse: 0.4203,
            naive: false,
            track_m: None,
            preset: None,
            drive: DriveConfig::default(),
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    #[error(transparent)]
    Drive(#[from] DriveError),
    #[error(
        "the drive has no yaw-rate samples: gpsdr needs a gyro (check the mapping's [yaw_rate])"
    )]
    NoGyro,
    #[error("{path}: {source}")]
    NavToml {
        path: PathBuf,
        source: gpsdr_core_input::noise::NavTomlError,
    },
    #[error("the smoother runs on the joint estimator only (`--estimator joint`)")]
    SmoothingNeedsJoint,
    #[error("{path}: {source}")]
    NavTomlRead {
        path: PathBuf,
        source: std::io::Error,
    },
}

#[derive(Clone, Debug, Default)]
pub struct ReplaySummary {
    pub poses: u64,
    /// The drive's first input, on its own clock: "seconds from the start" count from here.
    pub t0: MonoTime,
    pub t_end: MonoTime,
    pub outages: Vec<Outage>,
    /// The scenario's zones without GPS (tunnel, underground), relative to `t0`: where
    /// the drive itself lost GPS. Evaluation windows besides the software outages.
    pub gps_zones: Vec<(String, Outage)>,
    pub gps_cut: u64,
    /// The yaw-rate quantisation step seen in the data, deg/s (0: none seen).
    pub yaw_lsb_dps: f64,
    pub adapter: AdapterCounts,
    pub decode: DriveCounts,
}

fn open(dir: &Path, opts: &ReplayOptions) -> Result<DriveFolder, ReplayError> {
    let mut folder = DriveFolder::open(dir)?;
    if let Some(m) = &opts.mapping {
        folder.mapping = load_mapping(m)?;
    }
    Ok(folder)
}

/// The yaw input's quantisation step: the smallest difference between distinct
/// values among the first 2,000 samples (0 if they look continuous).
pub(crate) fn yaw_lsb(folder: &DriveFolder, cfg: &DriveConfig) -> Result<f64, ReplayError> {
    let mut values = Vec::new();
    let mut inputs = folder.inputs(cfg.clone())?;
    while values.len() < 2_000 {
        match inputs.next() {
            Some(Ok(DriveInput::Can {
                sample:
                    gpsdr_decode::can_mapping::CanSample::YawRate {
                        yaw_rate_ccw_dps, ..
                    },
                ..
            })) => values.push(yaw_rate_ccw_dps),
            Some(Ok(_)) => {}
            Some(Err(e)) => return Err(e.into()),
            None => break,
        }
    }
    if values.is_empty() {
        return Err(ReplayError::NoGyro);
    }
    values.sort_by(f64::total_cmp);
    values.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    let step = values
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(f64::INFINITY, f64::min);
    // A continuous signal has tiny random differences; only a clear step counts.
    Ok(if step.is_finite() && step >= 1e-3 {
        (step * 1e6).round() / 1e6
    } else {
        0.0
    })
}

/// The core's configuration for this car (`opts.preset`'s, or the defaults), with the
/// drive's `nav.toml` noise settings.
pub fn nav_config(
    folder: &DriveFolder,
    opts: &ReplayOptions,
    yaw_lsb_dps: f64,
    noise: &NoiseSettings,
) -> NavConfig {
    let mut cfg = gpsdr_core_input::preset_nav_config(
        opts.preset,
        opts.mode,
        yaw_lsb_dps,
        folder.mapping.pulse_modulus,
        opts.metres_per_pulse,
        noise,
    );
    cfg.wheel_yaw = opts.track_m.map(gpsdr_fusion::config::WheelYawConfig::new);
    cfg.estimator = opts.estimator;
    cfg
}

/// The drive folder's `nav.toml` (docs/FORMATS.md), or the defaults without one.
pub fn nav_toml(dir: &Path) -> Result<NavToml, ReplayError> {
    let path = dir.join("nav.toml");
    match std::fs::read_to_string(&path) {
        Ok(text) => NavToml::parse(&text).map_err(|source| ReplayError::NavToml { path, source }),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(NavToml::default()),
        Err(source) => Err(ReplayError::NavTomlRead { path, source }),
    }
}

/// What a replay runs: one of the filters, or the naive reference.
enum Estimator {
    Filter(Box<Navigator>),
    Naive(Box<NaiveDeadReckoner>),
}

impl Estimator {
    fn new(cfg: NavConfig, naive: bool) -> Self {
        if naive {
            Estimator::Naive(Box::new(NaiveDeadReckoner::new(&cfg)))
        } else {
            Estimator::Filter(Box::new(Navigator::new(cfg)))
        }
    }

    fn push(&mut self, input: CoreInput) -> Option<Pose> {
        match (self, input) {
            (Estimator::Filter(n), CoreInput::Gyro(g)) => return Some(n.on_gyro(g)),
            (Estimator::Filter(n), CoreInput::Odometer(o)) => n.on_odometer(o),
            (Estimator::Filter(n), CoreInput::RearWheels(t, l, r)) => n.on_rear_wheels(t, l, r),
            (Estimator::Filter(n), CoreInput::Gps(f)) => n.on_gps(f),
            (Estimator::Naive(n), CoreInput::Gyro(g)) => return Some(n.on_gyro(g)),
            (Estimator::Naive(n), CoreInput::Odometer(o)) => n.on_odometer(o),
            // The reference uses the filters' own odometer input, not the rear wheels.
            (Estimator::Naive(_), CoreInput::RearWheels(..)) => {}
            (Estimator::Naive(n), CoreInput::Gps(f)) => n.on_gps(f),
        }
        None
    }
}

/// Replay the folder at `dir`, calling `on_pose` for every pose (one per gyro sample).
pub fn replay(
    dir: &Path,
    opts: &ReplayOptions,
    on_pose: impl FnMut(&Pose),
) -> Result<ReplaySummary, ReplayError> {
    replay_with(dir, opts, Smoothing::Off, on_pose).map(|(s, _)| s)
}

/// What a replay does for the fixed-interval smoother ([`crate::smooth`]).
pub(crate) enum Smoothing<'a> {
    Off,
    /// Log what the joint filter does (the first pass).
    Record,
    /// Correct every pose by the smoothed track (the second pass).
    Apply(&'a gpsdr_fusion::joint::SmoothedTrack),
}

/// [`replay`], with the smoother's first or second pass; the log when recording.
pub(crate) fn replay_with(
    dir: &Path,
    opts: &ReplayOptions,
    smoothing: Smoothing<'_>,
    mut on_pose: impl FnMut(&Pose),
) -> Result<(ReplaySummary, Option<gpsdr_fusion::joint::SmootherLog>), ReplayError> {
    let folder = open(dir, opts)?;
    let lsb = yaw_lsb(&folder, &opts.drive)?;
    let nav_toml = nav_toml(dir)?;
    let preset = opts.preset.or(nav_toml.preset);
    let opts = &ReplayOptions {
        preset,
        ..opts.clone()
    };
    let mut est = Estimator::new(nav_config(&folder, opts, lsb, &nav_toml.noise), opts.naive);
    if matches!(smoothing, Smoothing::Record) {
        let recording = match &mut est {
            Estimator::Filter(n) => n.record_for_smoothing(),
            Estimator::Naive(_) => false,
        };
        if !recording {
            return Err(ReplayError::SmoothingNeedsJoint);
        }
    }
    let mut adapter = Adapter::new(folder.mapping.pulse_modulus.is_some())
        .with_rear_wheels(opts.track_m.is_some())
        .with_gyro_units(preset.map(Preset::gyro_model));
    let mut inputs = folder.inputs(opts.drive.clone())?;
    let mut summary = ReplaySummary {
        yaw_lsb_dps: lsb,
        ..ReplaySummary::default()
    };
    // scenario.toml is read once: its `outage` zones are the default cuts, its tunnel
    // and underground zones the evaluation windows.
    let scenario_zones = folder.scenario()?.map(|s| s.zones).unwrap_or_default();
    let mut outages: Option<Vec<Outage>> = opts.outages.clone();
    let mut t0: Option<MonoTime> = None;
    let mut batch = Vec::new();
    for input in inputs.by_ref() {
        let input = input?;
        let t = input.t_available();
        let origin = *t0.get_or_insert(t);
        let cuts = outages.get_or_insert_with(|| {
            // scenario.toml's zones are on the log clock: make them relative to the start.
            scenario_zones
                .iter()
                .filter(|(kind, _, _)| kind == "outage")
                .map(|&(_, a, b)| Outage {
                    start_s: a - origin.as_secs_f64(),
                    end_s: b - origin.as_secs_f64(),
                })
                .collect()
        });
        batch.clear();
        adapter.push(&input, &mut batch);
        for ci in batch.drain(..) {
            if let CoreInput::Gps(f) = &ci {
                let s = f.t_valid.secs_since(origin);
                if cuts.iter().any(|o| s >= o.start_s && s < o.end_s) {
                    summary.gps_cut += 1;
                    continue;
                }
            }
            if let Some(mut pose) = est.push(ci) {
                if let Smoothing::Apply(track) = smoothing
                    && let Some(c) = track.get(summary.poses as usize)
                {
                    c.apply(&mut pose);
                }
                summary.poses += 1;
                on_pose(&pose);
            }
        }
        summary.t_end = t;
    }
    summary.t0 = t0.unwrap_or_default();
    summary.outages = outages.unwrap_or_default();
    let origin_s = summary.t0.as_secs_f64();
    summary.gps_zones = scenario_zones
        .into_iter()
        .filter(|(kind, _, _)| kind == "tunnel" || kind == "underground")
        .map(|(kind, a, b)| {
            (
                kind,
                Outage {
                    start_s: a - origin_s,
                    end_s: b - origin_s,
                },
            )
        })
        .collect();
    summary.adapter = adapter.counts();
    summary.decode = inputs.counts();
    let log = match (&smoothing, &mut est) {
        (Smoothing::Record, Estimator::Filter(n)) => n.take_smoother_log(),
        _ => None,
    };
    Ok((summary, log))
}
