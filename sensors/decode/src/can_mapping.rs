//! A car's CAN mapping: which DBC messages and signals give wheel speeds or pulses,
//! yaw rate and direction. Raw TOML ([`MappingConfig`]) is resolved once against the
//! DBC ([`CarMapping::resolve`]) into layouts; decoding then touches no strings.
//!
//! ```toml
//! dbc = "toyota_2017_base.dbc"        # relative to the mapping file
//! [wheel_speed]                       # or [wheel_pulses], same keys
//! message = "WHEEL_SPEEDS"
//! fl = "WHEEL_SPEED_FL"               # 1 to 4 of fl, fr, rl, rr
//! [yaw_rate]
//! message = "KINEMATICS"
//! signal = "YAW_RATE"
//! sign = "ccw"                        # "ccw" or "cw" positive
//! [direction.gear]                    # or [direction.wheel] (message, fl.., forward, reverse)
//! message = "GEAR_PACKET"
//! signal = "GEAR"
//! reverse = ["R"]                     # value-table names from the DBC
//! ```

use gpsdr_units::time::MonoTime;
use gpsdr_units::units::{YawSign, kmh_to_mps};
use serde::Deserialize;
use thiserror::Error;

use crate::can_signal::{LayoutError, SignalLayout};

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MappingConfig {
    /// The DBC file, relative to the mapping file.
    pub dbc: String,
    pub wheel_speed: Option<WheelsConfig>,
    pub wheel_pulses: Option<WheelsConfig>,
    pub yaw_rate: Option<YawConfig>,
    pub direction: Option<DirectionConfig>,
    /// The checksum algorithm of the mapped messages' checksum signals, when known:
    /// `"honda"` (opendbc's nibble sum). Without it checksums are located, not checked.
    #[serde(default)]
    pub checksum: Option<String>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheelsConfig {
    pub message: String,
    pub fl: Option<String>,
    pub fr: Option<String>,
    pub rl: Option<String>,
    pub rr: Option<String>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct YawConfig {
    pub message: String,
    pub signal: String,
    /// "ccw" or "cw": which turn the raw signal calls positive.
    pub sign: String,
    /// "deg/s" or "rad/s", for a DBC signal that states no unit; must agree with the
    /// DBC's unit where it states one.
    pub unit: Option<String>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum DirectionConfig {
    Gear {
        message: String,
        signal: String,
        reverse: Vec<String>,
    },
    Wheel {
        message: String,
        fl: Option<String>,
        fr: Option<String>,
        rl: Option<String>,
        rr: Option<String>,
        forward: i64,
        reverse: i64,
    },
}

/// Loading or resolving a mapping.
#[derive(Debug, Error)]
pub enum MappingError {
    #[error("mapping TOML: {0}")]
    Toml(#[from] toml::de::Error),
    #[error("DBC: {0}")]
    Dbc(String),
    #[error("message {0:?} is not in the DBC")]
    NoMessage(String),
    #[error("signal {signal:?} is not in message {message:?}")]
    NoSignal { message: String, signal: String },
    #[error("signal {signal:?}: {source}")]
    Layout { signal: String, source: LayoutError },
    #[error("signal {signal:?} has unit {unit:?}; expected {expected}")]
    Unit {
        signal: String,
        unit: String,
        expected: &'static str,
    },
    #[error("yaw sign {0:?}: expected \"ccw\" or \"cw\"")]
    Sign(String),
    #[error("gear value {value:?} is not in {signal:?}'s value table")]
    NoGearValue { signal: String, value: String },
    #[error("[{0}] names no wheel")]
    NoWheel(&'static str),
    #[error("the mapping has no wheel source: give [wheel_speed] or [wheel_pulses]")]
    NoWheelSource,
    #[error("checksum {0:?}: gpsdr knows \"honda\"")]
    Checksum(String),
}

/// The wheels, front-left, front-right, rear-left, rear-right.
pub const WHEELS: [&str; 4] = ["fl", "fr", "rl", "rr"];

#[derive(Clone, Debug)]
struct Wheels {
    id: u32,
    signals: [Option<SignalLayout>; 4],
}

#[derive(Clone, Debug)]
struct Yaw {
    id: u32,
    signal: SignalLayout,
    sign: YawSign,
    to_dps: f64,
}

#[derive(Clone, Debug)]
enum Direction {
    Gear {
        id: u32,
        signal: SignalLayout,
        reverse_raw: Vec<i64>,
    },
    Wheel {
        id: u32,
        signals: [Option<SignalLayout>; 4],
        forward: i64,
        reverse: i64,
    },
}

/// Which way the car moves, as the bus says.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Travel {
    Forward,
    Reverse,
    /// Standstill or unknown (a wheel direction code that is neither).
    Unknown,
}

/// One decoded sample, stamped with its frame's time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CanSample {
    /// Wheel speeds, m/s, unsigned as sent (fl, fr, rl, rr; `None` where unmapped).
    WheelSpeeds {
        t: MonoTime,
        speed_mps: [Option<f64>; 4],
    },
    /// Wheel pulse counters, raw counts as sent (they wrap at `pulse_modulus`).
    WheelPulses {
        t: MonoTime,
        count: [Option<u64>; 4],
    },
    YawRate {
        t: MonoTime,
        yaw_rate_ccw_dps: f64,
    },
    Direction {
        t: MonoTime,
        travel: Travel,
    },
}

/// How a frame met its DBC message.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameFit {
    /// The id is not mapped; nothing decoded.
    NotMapped,
    /// Decoded; the frame had the DBC's length or more.
    Full,
    /// Decoded from a frame shorter than the DBC says, read as if zero-padded (as the
    /// comma2k19 decoder does; the RAV4 log has 7-byte wheel-speed frames). A signal
    /// with no bit at all in the frame is not decoded: zero bits would be an invented
    /// value (0x0AA cut to 0 bytes read as -67.67 km/h on every wheel). Count these: a
    /// short DLC may also be a fault.
    ZeroPadded { len: usize, dbc_len: usize },
}

/// A mapping resolved against its DBC.
#[derive(Clone, Debug)]
pub struct CarMapping {
    /// DBC length in bytes of each mapped message.
    sizes: Vec<(u32, usize)>,
    speeds: Option<Wheels>,
    pulses: Option<Wheels>,
    /// Pulse counters wrap at this count (2^bits of the counter signal).
    pub pulse_modulus: Option<u64>,
    yaw: Option<Yaw>,
    direction: Option<Direction>,
    /// What this mapping cannot give (e.g. "no yaw-rate source"), for the user to read.
    pub notes: Vec<String>,
    integrity: Vec<crate::can_monitor::MessageIntegrity>,
}

fn find_message<'d>(
    dbc: &'d can_dbc::Dbc,
    name: &str,
) -> Result<&'d can_dbc::Message, MappingError> {
    dbc.messages
        .iter()
        .find(|m| m.name == name)
        .ok_or_else(|| MappingError::NoMessage(name.to_owned()))
}

fn find_signal<'m>(
    m: &'m can_dbc::Message,
    name: &str,
) -> Result<&'m can_dbc::Signal, MappingError> {
    m.signals
        .iter()
        .find(|s| s.name == name)
        .ok_or_else(|| MappingError::NoSignal {
            message: m.name.clone(),
            signal: name.to_owned(),
        })
}

fn layout(m: &can_dbc::Message, s: &can_dbc::Signal) -> Result<SignalLayout, MappingError> {
    SignalLayout::from_dbc(s, m.size).map_err(|source| MappingError::Layout {
        signal: s.name.clone(),
        source,
    })
}

pub(crate) fn message_id(m: &can_dbc::Message) -> u32 {
    match m.id {
        can_dbc::MessageId::Standard(id) => u32::from(id),
        can_dbc::MessageId::Extended(id) => id,
    }
}

fn wheel_names(
    fl: &Option<String>,
    fr: &Option<String>,
    rl: &Option<String>,
    rr: &Option<String>,
) -> [Option<String>; 4] {
    [fl.clone(), fr.clone(), rl.clone(), rr.clone()]
}

/// A wheel-speed signal's layout with its unit folded into the scaling: `value()`
/// gives m/s.
fn speed_layout_mps(
    m: &can_dbc::Message,
    s: &can_dbc::Signal,
    name: String,
) -> Result<SignalLayout, MappingError> {
    let mut l = layout(m, s)?;
    let to_mps = match s.unit.to_ascii_lowercase().as_str() {
        "km/h" | "kph" | "kmh" => kmh_to_mps(1.0),
        "m/s" => 1.0,
        _ => {
            return Err(MappingError::Unit {
                signal: name,
                unit: s.unit.clone(),
                expected: "km/h, kph or m/s",
            });
        }
    };
    // Fold the unit into the scaling: value() gives m/s.
    l.factor *= to_mps;
    l.offset *= to_mps;
    Ok(l)
}

/// The mapping's checksum algorithm.
fn checksum_kind(
    name: Option<&str>,
) -> Result<Option<crate::can_monitor::ChecksumKind>, MappingError> {
    match name {
        None => Ok(None),
        Some("honda") => Ok(Some(crate::can_monitor::ChecksumKind::Honda)),
        Some(other) => Err(MappingError::Checksum(other.to_owned())),
    }
}

impl Wheels {
    /// `[what]` against the DBC; `speeds` checks each signal's unit and scales it to m/s.
    fn resolve(
        dbc: &can_dbc::Dbc,
        w: &WheelsConfig,
        what: &'static str,
        speeds: bool,
    ) -> Result<Self, MappingError> {
        let m = find_message(dbc, &w.message)?;
        let mut signals = [None; 4];
        for (slot, name) in signals
            .iter_mut()
            .zip(wheel_names(&w.fl, &w.fr, &w.rl, &w.rr))
        {
            let Some(name) = name else { continue };
            let s = find_signal(m, &name)?;
            if speeds {
                *slot = Some(speed_layout_mps(m, s, name)?);
            } else {
                *slot = Some(layout(m, s)?);
            }
        }
        if signals.iter().all(Option::is_none) {
            return Err(MappingError::NoWheel(what));
        }
        Ok(Wheels {
            id: message_id(m),
            signals,
        })
    }
}

impl Yaw {
    /// `[yaw_rate]` against the DBC.
    fn resolve(dbc: &can_dbc::Dbc, y: &YawConfig) -> Result<Self, MappingError> {
        let m = find_message(dbc, &y.message)?;
        let s = find_signal(m, &y.signal)?;
        let to_dps = yaw_to_dps(s, y)?;
        let sign = match y.sign.as_str() {
            "ccw" => YawSign::CounterClockwisePositive,
            "cw" => YawSign::ClockwisePositive,
            other => return Err(MappingError::Sign(other.to_owned())),
        };
        Ok(Yaw {
            id: message_id(m),
            signal: layout(m, s)?,
            sign,
            to_dps,
        })
    }
}

/// Deg/s per unit of the yaw-rate signal: the DBC's unit, or the mapping's where
/// the DBC states none (the two must agree where both do).
fn yaw_to_dps(s: &can_dbc::Signal, y: &YawConfig) -> Result<f64, MappingError> {
    let unit = match (s.unit.trim(), &y.unit) {
        ("", Some(u)) => u.clone(),
        (dbc_unit, Some(u)) if !dbc_unit.eq_ignore_ascii_case(u) => {
            return Err(MappingError::Unit {
                signal: y.signal.clone(),
                unit: s.unit.clone(),
                expected: "the unit the mapping names",
            });
        }
        (dbc_unit, _) => dbc_unit.to_owned(),
    };
    match unit.to_ascii_lowercase().as_str() {
        "deg/s" | "deg/sec" | "degps" => Ok(1.0),
        "rad/s" => Ok(180.0 / core::f64::consts::PI),
        _ => Err(MappingError::Unit {
            signal: y.signal.clone(),
            unit,
            expected: "deg/s or rad/s (set `unit` when the DBC has none)",
        }),
    }
}

impl Direction {
    /// `[direction]` against the DBC.
    fn resolve(dbc: &can_dbc::Dbc, d: &DirectionConfig) -> Result<Self, MappingError> {
        match d {
            DirectionConfig::Gear {
                message,
                signal,
                reverse,
            } => Self::gear(dbc, message, signal, reverse),
            DirectionConfig::Wheel {
                message,
                fl,
                fr,
                rl,
                rr,
                forward,
                reverse,
            } => {
                let m = find_message(dbc, message)?;
                let mut signals = [None; 4];
                for (slot, name) in signals.iter_mut().zip(wheel_names(fl, fr, rl, rr)) {
                    if let Some(name) = name {
                        *slot = Some(layout(m, find_signal(m, &name)?)?);
                    }
                }
                if signals.iter().all(Option::is_none) {
                    return Err(MappingError::NoWheel("direction.wheel"));
                }
                Ok(Direction::Wheel {
                    id: message_id(m),
                    signals,
                    forward: *forward,
                    reverse: *reverse,
                })
            }
        }
    }

    /// A gear signal, reversing at the raw values the DBC's value table gives the
    /// `reverse` names.
    fn gear(
        dbc: &can_dbc::Dbc,
        message: &str,
        signal: &str,
        reverse: &[String],
    ) -> Result<Self, MappingError> {
        let m = find_message(dbc, message)?;
        let s = find_signal(m, signal)?;
        let table = dbc
            .value_descriptions_for_signal(m.id, signal)
            .unwrap_or(&[]);
        let mut reverse_raw = Vec::new();
        for r in reverse {
            let v = table.iter().find(|d| &d.description == r).ok_or_else(|| {
                MappingError::NoGearValue {
                    signal: signal.to_owned(),
                    value: r.clone(),
                }
            })?;
            reverse_raw.push(v.id);
        }
        Ok(Direction::Gear {
            id: message_id(m),
            signal: layout(m, s)?,
            reverse_raw,
        })
    }
}

impl CarMapping {
    /// Parses the mapping TOML and the DBC text, and resolves one against the other.
    pub fn load(mapping_toml: &str, dbc_text: &str) -> Result<Self, MappingError> {
        let cfg: MappingConfig = toml::from_str(mapping_toml)?;
        let dbc = can_dbc::Dbc::try_from(dbc_text).map_err(|e| MappingError::Dbc(e.to_string()))?;
        Self::resolve(&cfg, &dbc)
    }

    pub fn resolve(cfg: &MappingConfig, dbc: &can_dbc::Dbc) -> Result<Self, MappingError> {
        let mut notes = Vec::new();
        let speeds = cfg
            .wheel_speed
            .as_ref()
            .map(|w| Wheels::resolve(dbc, w, "wheel_speed", true))
            .transpose()?;
        let pulses = cfg
            .wheel_pulses
            .as_ref()
            .map(|w| Wheels::resolve(dbc, w, "wheel_pulses", false))
            .transpose()?;
        if speeds.is_none() && pulses.is_none() {
            return Err(MappingError::NoWheelSource);
        }
        let pulse_modulus = pulses
            .as_ref()
            .and_then(|p| p.signals.iter().flatten().next())
            .map(|l| 1u64 << l.size.min(63));

        let yaw = match &cfg.yaw_rate {
            None => {
                notes.push(
                    "no yaw-rate source on this bus: heading needs another gyro (dead reckoning cannot turn)"
                        .to_owned(),
                );
                None
            }
            Some(y) => Some(Yaw::resolve(dbc, y)?),
        };

        let direction = match &cfg.direction {
            None => {
                notes.push("no direction source: reversing is not detected".to_owned());
                None
            }
            Some(d) => Some(Direction::resolve(dbc, d)?),
        };
        let mut sizes: Vec<(u32, usize)> = dbc
            .messages
            .iter()
            .map(|m| (message_id(m), usize::try_from(m.size).unwrap_or(64).min(64)))
            .collect();
        let mut mapping = CarMapping {
            sizes: Vec::new(),
            speeds,
            pulses,
            pulse_modulus,
            yaw,
            direction,
            notes,
            integrity: Vec::new(),
        };
        let ids = mapping.ids();
        sizes.retain(|(id, _)| ids.contains(id));
        mapping.sizes = sizes;
        let checksum = checksum_kind(cfg.checksum.as_deref())?;
        for m in dbc.messages.iter().filter(|m| ids.contains(&message_id(m))) {
            if let Some(i) = crate::can_monitor::MessageIntegrity::from_dbc(m, checksum) {
                mapping.integrity.push(i);
            }
        }
        Ok(mapping)
    }

    /// The alive counters and checksums of the mapped messages, from the DBC.
    pub fn integrity(&self) -> &[crate::can_monitor::MessageIntegrity] {
        &self.integrity
    }

    pub fn has_yaw_rate(&self) -> bool {
        self.yaw.is_some()
    }

    /// The CAN ids this mapping reads (for a socket filter).
    pub fn ids(&self) -> Vec<u32> {
        let mut ids: Vec<u32> = [
            self.speeds.as_ref().map(|w| w.id),
            self.pulses.as_ref().map(|w| w.id),
            self.yaw.as_ref().map(|y| y.id),
            self.direction.as_ref().map(|d| match d {
                Direction::Gear { id, .. } | Direction::Wheel { id, .. } => *id,
            }),
        ]
        .into_iter()
        .flatten()
        .collect();
        ids.sort_unstable();
        ids.dedup();
        ids
    }

    /// Decodes one frame into `out` (cleared first). Frames of other ids give nothing.
    pub fn decode(&self, t: MonoTime, id: u32, data: &[u8], out: &mut Vec<CanSample>) -> FrameFit {
        out.clear();
        let Some(&(_, dbc_len)) = self.sizes.iter().find(|(i, _)| *i == id) else {
            return FrameFit::NotMapped;
        };
        let mut padded = [0u8; 64];
        let len = data.len();
        let (data, fit) = if data.len() < dbc_len {
            padded[..data.len()].copy_from_slice(data);
            (
                &padded[..dbc_len],
                FrameFit::ZeroPadded {
                    len: data.len(),
                    dbc_len,
                },
            )
        } else {
            (data, FrameFit::Full)
        };
        // A signal none of whose bits came in the frame is not there (see FrameFit).
        let sent = |s: &SignalLayout| s.touches(len);
        if let Some(w) = self.speeds.as_ref().filter(|w| w.id == id) {
            let speed_mps = w
                .signals
                .map(|s| s.filter(sent).and_then(|s| s.value(data)));
            out.push(CanSample::WheelSpeeds { t, speed_mps });
        }
        if let Some(w) = self.pulses.as_ref().filter(|w| w.id == id) {
            let count = w.signals.map(|s| s.filter(sent).and_then(|s| s.raw(data)));
            out.push(CanSample::WheelPulses { t, count });
        }
        if let Some(y) = self.yaw.as_ref().filter(|y| y.id == id)
            && sent(&y.signal)
            && let Some(v) = y.signal.value(data)
        {
            out.push(CanSample::YawRate {
                t,
                yaw_rate_ccw_dps: y.sign.to_ccw_dps(v * y.to_dps),
            });
        }
        match &self.direction {
            Some(Direction::Gear {
                id: gid,
                signal,
                reverse_raw,
            }) if *gid == id && sent(signal) => {
                if let Some(raw) = signal.raw_i64(data) {
                    let travel = if reverse_raw.contains(&raw) {
                        Travel::Reverse
                    } else {
                        Travel::Forward
                    };
                    out.push(CanSample::Direction { t, travel });
                }
            }
            Some(Direction::Wheel {
                id: wid,
                signals,
                forward,
                reverse,
            }) if *wid == id => {
                let codes: Vec<i64> = signals
                    .iter()
                    .flatten()
                    .filter(|s| sent(s))
                    .filter_map(|s| s.raw_i64(data))
                    .collect();
                let travel = if !codes.is_empty() && codes.iter().all(|c| c == reverse) {
                    Travel::Reverse
                } else if !codes.is_empty() && codes.iter().all(|c| c == forward) {
                    Travel::Forward
                } else {
                    Travel::Unknown
                };
                out.push(CanSample::Direction { t, travel });
            }
            _ => {}
        }
        fit
    }

    /// Encodes wheel speeds (m/s) into a frame of the wheel-speed message (for the
    /// simulator). Returns the id; bits of other signals in `data` are left as they are.
    pub fn encode_wheel_speeds(
        &self,
        speed_mps: [f64; 4],
        data: &mut [u8],
    ) -> Option<Result<u32, crate::can_signal::EncodeError>> {
        let w = self.speeds.as_ref()?;
        for (s, v) in w.signals.iter().zip(speed_mps) {
            if let Some(s) = s
                && let Err(e) = s.encode(v, data)
            {
                return Some(Err(e));
            }
        }
        Some(Ok(w.id))
    }

    /// Encodes a counter-clockwise-positive yaw rate (deg/s) into its message.
    pub fn encode_yaw_rate(
        &self,
        yaw_rate_ccw_dps: f64,
        data: &mut [u8],
    ) -> Option<Result<u32, crate::can_signal::EncodeError>> {
        let y = self.yaw.as_ref()?;
        let raw = y.sign.to_ccw_dps(yaw_rate_ccw_dps) / y.to_dps;
        Some(y.signal.encode(raw, data).map(|()| y.id))
    }
}
