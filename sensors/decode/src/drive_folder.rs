//! A drive folder (docs/FORMATS.md): `can.log`, `gps.tnmea` (or `gps.nmea`),
//! `mapping.toml`, and when known `truth.csv` and `scenario.toml`.
//!
//! [`DriveFolder::open`] is the one place in this crate that opens files by path (the
//! folder's own); [`DriveInputs`] then merges the decoded CAN samples and the GPS fixes
//! in receive order, exactly as the live sensors see them, over any `BufRead`:
//!
//! - a CAN sample is available at its frame's stamp;
//! - a GPS fix is available when its epoch closed: at the line that ended it, or
//!   [`EpochConfig::silence_timeout`] after its last line (as a live reader's timeout);
//! - on a tie the CAN sample comes first.
//!
//! Timestamped NMEA gives each fix its first byte's receive time and, through
//! [`ValidityClock`], its time of validity on the same clock. Plain NMEA has only UTC:
//! it is accepted only beside a `can.log` on `# clock=realtime`, and its fixes get
//! `t_valid = UTC` and `t_receive = t_available = UTC + latency`.

use std::fs::File;
use std::io::{self, BufRead, BufReader};
use std::path::{Path, PathBuf};

use gpsdr_units::time::MonoTime;
use thiserror::Error;

use crate::can_mapping::{CanSample, CarMapping, FrameFit, MappingError};
use crate::can_monitor::{MonitorCounts, PulseCounts, PulseDelta};

/// [`crate::can_monitor::PulseTracker::max_pulses_per_s`] for drive folders (and `gpsdr decode can`).
pub const DEFAULT_MAX_PULSES_PER_S: f64 = 2000.0;
use crate::can_stream::CanStream;
use crate::candump::{CandumpCounts, CandumpReadError};
use crate::gps_epoch::{EpochConfig, NmeaCounts};
use crate::gps_fix::ReceiverFix;
use crate::gps_log::GpsLogFixes;
use crate::gps_time::{ValidityClock, ValidityConfig, ValidityCounts};
use crate::tnmea::TnmeaReadError;
use crate::truth::{TruthError, TruthRow, read_truth};

/// File names in a drive folder.
pub const CAN_LOG: &str = "can.log";
pub const GPS_TNMEA: &str = "gps.tnmea";
pub const GPS_NMEA: &str = "gps.nmea";
pub const MAPPING: &str = "mapping.toml";
pub const TRUTH: &str = "truth.csv";
pub const SCENARIO: &str = "scenario.toml";

#[derive(Debug, Error)]
pub enum DriveError {
    #[error("{path}: {source}")]
    File {
        path: PathBuf,
        #[source]
        source: io::Error,
    },
    #[error("{path}: {source}")]
    Mapping {
        path: PathBuf,
        #[source]
        source: MappingError,
    },
    /// A mapping or DBC too large or writable by every user (`crate::trusted_file`).
    #[error(transparent)]
    Untrusted(#[from] crate::trusted_file::TrustedFileError),
    #[error("{0} has neither gps.tnmea nor gps.nmea")]
    NoGps(PathBuf),
    #[error(
        "gps.nmea carries only UTC; it aligns with can.log only on clock=realtime (can.log says {can_clock:?}): write gps.tnmea"
    )]
    PlainNmeaNeedsRealtime { can_clock: Option<String> },
    #[error("gps.tnmea is on clock={gps:?} but can.log on clock={can:?}")]
    ClockMismatch { gps: String, can: String },
    #[error(transparent)]
    Can(#[from] CandumpReadError),
    #[error(transparent)]
    Gps(#[from] TnmeaReadError),
    #[error("{path}: {source}")]
    Truth {
        path: PathBuf,
        #[source]
        source: TruthError,
    },
    #[error("{path}: {source}")]
    Scenario {
        path: PathBuf,
        #[source]
        source: toml::de::Error,
    },
}

/// How a drive is decoded.
#[derive(Clone, Debug, Default)]
pub struct DriveConfig {
    pub epoch: EpochConfig,
    pub validity: ValidityConfig,
    /// Read only frames of this interface (e.g. `can0`); `None`: all.
    pub can_iface: Option<String>,
}

/// A GPS fix with its times on the receive clock.
#[derive(Clone, Debug, PartialEq)]
pub struct TimedFix {
    pub fix: ReceiverFix,
    /// Time of validity on the receive clock, once the UTC offset is estimated.
    pub t_valid: Option<MonoTime>,
    /// When the epoch closed: when a live reader would publish the fix.
    pub t_available: MonoTime,
}

/// One input, in receive order.
#[derive(Clone, Debug, PartialEq)]
pub enum DriveInput {
    /// A decoded CAN sample (its own `t` is the frame's stamp), and how the frame fit.
    Can {
        sample: CanSample,
        fit: FrameFit,
    },
    Gps(TimedFix),
    /// Signed pulse deltas, after the `WheelPulses` sample they come from.
    Pulses(PulseDelta),
}

impl DriveInput {
    /// The receive-order key.
    pub fn t_available(&self) -> MonoTime {
        match self {
            DriveInput::Can { sample, .. } => sample_time(sample),
            DriveInput::Gps(f) => f.t_available,
            DriveInput::Pulses(p) => p.t,
        }
    }
}

pub fn sample_time(s: &CanSample) -> MonoTime {
    match *s {
        CanSample::WheelSpeeds { t, .. }
        | CanSample::WheelPulses { t, .. }
        | CanSample::YawRate { t, .. }
        | CanSample::Direction { t, .. } => t,
    }
}

/// The `scenario.toml` fields gpsdr reads; the rest is in `raw`.
#[derive(Clone, Debug, PartialEq)]
pub struct ScenarioInfo {
    pub name: Option<String>,
    pub seed: Option<u64>,
    /// `[[zones]]`: kind (`outage`, `tunnel`, `underground`, `degraded`, `urban`) and
    /// `[from_s, to_s)` on the log clock.
    pub zones: Vec<(String, f64, f64)>,
    pub raw: toml::Table,
}

impl ScenarioInfo {
    pub fn parse(text: &str) -> Result<Self, toml::de::Error> {
        let raw: toml::Table = toml::from_str(text)?;
        let sc = raw.get("scenario").and_then(|v| v.as_table());
        let name = sc
            .and_then(|s| s.get("name"))
            .and_then(|v| v.as_str())
            .map(str::to_owned);
        let seed = sc
            .and_then(|s| s.get("seed"))
            .and_then(|v| v.as_integer())
            .and_then(|v| u64::try_from(v).ok());
        let zones = raw
            .get("zones")
            .and_then(|v| v.as_array())
            .map(|a| {
                a.iter()
                    .filter_map(|z| {
                        let num = |k: &str| {
                            z.get(k)
                                .and_then(|v| v.as_float().or(v.as_integer().map(|i| i as f64)))
                        };
                        Some((
                            z.get("kind")?.as_str()?.to_owned(),
                            num("from_s")?,
                            num("to_s")?,
                        ))
                    })
                    .collect()
            })
            .unwrap_or_default();
        Ok(ScenarioInfo {
            name,
            seed,
            zones,
            raw,
        })
    }
}

/// An opened drive folder: its mapping resolved, its files found.
#[derive(Debug)]
pub struct DriveFolder {
    pub dir: PathBuf,
    pub mapping: CarMapping,
    /// `gps.tnmea`, else `gps.nmea`.
    pub gps_path: PathBuf,
    pub gps_timestamped: bool,
    pub truth_path: Option<PathBuf>,
    pub scenario_path: Option<PathBuf>,
}

fn read(path: &Path) -> Result<String, DriveError> {
    std::fs::read_to_string(path).map_err(|source| DriveError::File {
        path: path.into(),
        source,
    })
}

/// A log of a drive folder, buffered for line reading; the error names the file.
pub fn open_log(path: &Path) -> Result<BufReader<File>, DriveError> {
    File::open(path)
        .map(|f| BufReader::with_capacity(1 << 16, f))
        .map_err(|source| DriveError::File {
            path: path.into(),
            source,
        })
}

/// Loads a `mapping.toml` and the DBC it names (relative to the mapping file).
pub fn load_mapping(path: &Path) -> Result<CarMapping, DriveError> {
    let text = crate::trusted_file::read_to_string(path, crate::trusted_file::MAX_CONFIG_BYTES)?;
    let cfg: crate::can_mapping::MappingConfig =
        toml::from_str(&text).map_err(|e| DriveError::Mapping {
            path: path.into(),
            source: MappingError::Toml(e),
        })?;
    let dbc_path = path.parent().unwrap_or(Path::new(".")).join(&cfg.dbc);
    let dbc = crate::trusted_file::read_to_string(&dbc_path, crate::trusted_file::MAX_DBC_BYTES)?;
    CarMapping::load(&text, &dbc).map_err(|source| DriveError::Mapping {
        path: path.into(),
        source,
    })
}

impl DriveFolder {
    pub fn open(dir: impl AsRef<Path>) -> Result<Self, DriveError> {
        let dir = dir.as_ref().to_path_buf();
        let mapping = load_mapping(&dir.join(MAPPING))?;
        let (gps_path, gps_timestamped) = if dir.join(GPS_TNMEA).is_file() {
            (dir.join(GPS_TNMEA), true)
        } else if dir.join(GPS_NMEA).is_file() {
            (dir.join(GPS_NMEA), false)
        } else {
            return Err(DriveError::NoGps(dir));
        };
        let can = dir.join(CAN_LOG);
        if !can.is_file() {
            return Err(DriveError::File {
                path: can,
                source: io::Error::new(io::ErrorKind::NotFound, "no can.log"),
            });
        }
        let opt = |n: &str| Some(dir.join(n)).filter(|p| p.is_file());
        Ok(DriveFolder {
            truth_path: opt(TRUTH),
            scenario_path: opt(SCENARIO),
            dir,
            mapping,
            gps_path,
            gps_timestamped,
        })
    }

    /// The inputs in receive order.
    pub fn inputs(
        &self,
        cfg: DriveConfig,
    ) -> Result<DriveInputs<'_, BufReader<File>, BufReader<File>>, DriveError> {
        DriveInputs::new(
            &self.mapping,
            open_log(&self.dir.join(CAN_LOG))?,
            open_log(&self.gps_path)?,
            cfg,
        )
    }

    pub fn truth(&self) -> Result<Option<Vec<TruthRow>>, DriveError> {
        let Some(p) = &self.truth_path else {
            return Ok(None);
        };
        read_truth(open_log(p)?)
            .map(Some)
            .map_err(|source| DriveError::Truth {
                path: p.clone(),
                source,
            })
    }

    pub fn scenario(&self) -> Result<Option<ScenarioInfo>, DriveError> {
        let Some(p) = &self.scenario_path else {
            return Ok(None);
        };
        ScenarioInfo::parse(&read(p)?)
            .map(Some)
            .map_err(|source| DriveError::Scenario {
                path: p.clone(),
                source,
            })
    }
}

/// Everything a drive's decoding counted.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DriveCounts {
    pub candump: CandumpCounts,
    pub nmea: NmeaCounts,
    pub validity: ValidityCounts,
    pub can: MonitorCounts,
    /// Frames of another interface than `DriveConfig::can_iface`.
    pub other_iface: u64,
    /// TNMEA lines with a malformed prefix.
    pub bad_prefixes: u64,
    pub pulses: PulseCounts,
    /// Mapped frames not used: stale alive counter or bad checksum.
    pub dropped_frames: u64,
}

/// The merged, decoded inputs of a drive; see the module docs.
pub struct DriveInputs<'m, C, G> {
    can: CanStream<'m, C>,
    gps: GpsLogFixes<G>,
    can_next: std::collections::VecDeque<DriveInput>,
    can_done: bool,
}

impl<'m, C: BufRead, G: BufRead> DriveInputs<'m, C, G> {
    /// Reads the first CAN record and GPS line, so the clock headers are known.
    pub fn new(
        mapping: &'m CarMapping,
        can: C,
        gps: G,
        cfg: DriveConfig,
    ) -> Result<Self, DriveError> {
        let mut d = DriveInputs {
            gps: GpsLogFixes::new(gps, cfg.epoch, cfg.validity),
            can: CanStream::new(mapping, can, cfg.can_iface),
            can_next: Default::default(),
            can_done: false,
        };
        d.fill_can()?;
        d.gps.fill()?;
        let can_clock = d.can.clock().map(str::to_owned);
        if d.gps.is_plain() == Some(true) && can_clock.as_deref() != Some("realtime") {
            return Err(DriveError::PlainNmeaNeedsRealtime { can_clock });
        }
        if let (Some(g), Some(c)) = (d.gps.clock(), can_clock)
            && g != c
        {
            return Err(DriveError::ClockMismatch {
                gps: g.to_owned(),
                can: c,
            });
        }
        Ok(d)
    }

    /// The `# clock=` of `can.log` (or of the GPS log when `can.log` has none).
    pub fn clock(&self) -> Option<&str> {
        self.can.clock().or(self.gps.clock())
    }

    pub fn counts(&self) -> DriveCounts {
        DriveCounts {
            candump: self.can.candump_counts(),
            nmea: self.gps.nmea_counts().clone(),
            validity: self.gps.validity_clock().counts(),
            can: self.can.monitor_counts(),
            other_iface: self.can.other_iface(),
            bad_prefixes: self.gps.bad_prefixes(),
            pulses: self.can.pulse_counts(),
            dropped_frames: self.can.dropped(),
        }
    }

    /// The UTC -> receive-clock estimator (its offset estimate and counts).
    pub fn validity_clock(&self) -> &ValidityClock {
        self.gps.validity_clock()
    }

    fn fill_can(&mut self) -> Result<(), DriveError> {
        while self.can_next.is_empty() && !self.can_done {
            self.can_done = !self.can.read_into(&mut self.can_next)?;
        }
        Ok(())
    }
}

impl<C: BufRead, G: BufRead> Iterator for DriveInputs<'_, C, G> {
    type Item = Result<DriveInput, DriveError>;

    fn next(&mut self) -> Option<Self::Item> {
        if let Err(e) = self.fill_can() {
            return Some(Err(e));
        }
        let gps_t = match self.gps.peek_available() {
            Ok(t) => t,
            Err(e) => return Some(Err(e.into())),
        };
        let can_t = self.can_next.front().map(DriveInput::t_available);
        let gps = |d: &mut Self| match d.gps.next_fix() {
            Ok(f) => f.map(|f| Ok(DriveInput::Gps(f))),
            Err(e) => Some(Err(e.into())),
        };
        match (can_t, gps_t) {
            (None, None) => None,
            (Some(c), Some(g)) if g < c => gps(self),
            (Some(_), _) => self.can_next.pop_front().map(Ok),
            (None, Some(_)) => gps(self),
        }
    }
}
