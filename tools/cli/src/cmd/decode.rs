//! `gpsdr decode`: a command-line view of gpsdr-decode, as gpsd's `gpsdecode` is for
//! gpsd. One JSON object a line on stdout (fields in docs/FORMATS.md), a summary last.

use std::collections::VecDeque;
use std::io::{BufReader, BufWriter, IsTerminal, Write};
use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::{Args, Subcommand};
use gpsdr_decode::can_mapping::{CanSample, Travel};
use gpsdr_decode::can_stream::CanStream;
use gpsdr_decode::drive_folder::{DriveInput, load_mapping};
use gpsdr_decode::gps_epoch::{EpochAssembler, EpochConfig};
use gpsdr_decode::gps_fix::ReceiverFix;
use gpsdr_decode::gps_time::{ValidityClock, ValidityConfig};
use gpsdr_decode::tnmea::TnmeaReader;
use gpsdr_fusion::time::{Latency, MonoTime, Span};
use serde_json::{Value, json};

/// Decode a GPS or CAN log to JSON lines, as gpsd's gpsdecode does for gpsd.
///
/// Decode a GPS or CAN log to JSON lines: one object a line, then a summary line
/// ({"class":"summary",...}) of what was read, skipped and why.
#[derive(Debug, Args)]
pub struct DecodeArgs {
    #[command(subcommand)]
    pub what: What,
}

#[derive(Debug, Subcommand)]
pub enum What {
    /// NMEA 0183, plain or timestamped ("(secs.frac) $GPGGA,..."): one line per
    /// assembled fix (UTC, lat, lon, altitude, speed m/s, course, HDOP, quality,
    /// satellites, mode; with timestamps also t_receive and t_valid, seconds).
    Nmea {
        /// The log (gps.nmea or gps.tnmea).
        file: PathBuf,
        /// The receiver's output latency, milliseconds (t_valid = UTC + offset - latency).
        #[arg(long, default_value_t = 200, value_name = "MS")]
        latency_ms: i64,
    },
    /// A candump -l log through a car mapping: one line per decoded wheel-speed,
    /// wheel-pulse (and signed pulse delta), yaw-rate and direction sample.
    Can {
        /// The log (can.log).
        file: PathBuf,
        /// The car's mapping.toml (it names its DBC relative to itself).
        #[arg(long, value_name = "CONFIG")]
        mapping: PathBuf,
        /// Only frames of this interface (e.g. can0).
        #[arg(long, value_name = "IFACE")]
        iface: Option<String>,
    },
}

pub fn run(a: &DecodeArgs) -> anyhow::Result<()> {
    let stdout = std::io::stdout().lock();
    let mut out = BufWriter::new(stdout);
    let r = match &a.what {
        What::Nmea { file, latency_ms } => nmea(file, *latency_ms, &mut out),
        What::Can {
            file,
            mapping,
            iface,
        } => can(file, mapping, iface.as_deref(), &mut out),
    }
    .and_then(|()| Ok(out.flush()?));
    match r {
        // `gpsdr decode ... | head`: the reader left, not an error.
        Err(e)
            if e.downcast_ref::<std::io::Error>()
                .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe) =>
        {
            Ok(())
        }
        r => r,
    }
}

/// nmea parses HDOP and altitude as f32: print their shortest f32 form.
fn f32_clean(v: Option<f64>) -> Option<f64> {
    v.map(|x| (x as f32).to_string().parse().unwrap_or(x))
}

fn secs(t: MonoTime) -> f64 {
    t.as_ns() as f64 * 1e-9
}

fn open(file: &PathBuf) -> anyhow::Result<BufReader<std::fs::File>> {
    let f = std::fs::File::open(file).with_context(|| format!("cannot open {}", file.display()))?;
    Ok(BufReader::with_capacity(1 << 16, f))
}

/// Progress on stderr every million lines, only when stderr is a terminal.
struct Progress {
    on: bool,
    n: u64,
}

impl Progress {
    fn new() -> Self {
        Progress {
            on: std::io::stderr().is_terminal(),
            n: 0,
        }
    }
    fn tick(&mut self, what: &str) {
        self.n += 1;
        if self.on && self.n % 1_000_000 == 0 {
            eprint!("\r{} M {what}", self.n / 1_000_000);
        }
    }
    fn done(&self) {
        if self.on && self.n >= 1_000_000 {
            eprintln!();
        }
    }
}

fn fix_json(f: &ReceiverFix, timed: bool, t_valid: Option<MonoTime>) -> Value {
    let mut v = json!({
        "class": "fix",
        "utc": f.utc().map(|u| u.and_utc().format("%Y-%m-%dT%H:%M:%S%.3fZ").to_string())
            .or_else(|| f.utc_time.map(|t| t.format("%H:%M:%S%.3f").to_string())),
        "lat": f.lat_deg,
        "lon": f.lon_deg,
        "alt_m": f32_clean(f.alt_msl_m),
        "speed_mps": f.speed_mps,
        "course_deg": f.course_deg,
        "hdop": f32_clean(f.hdop),
        "quality": f.quality.map(|q| q.as_digit()),
        "satellites": f.satellites_used,
        "mode": f.mode as u8,
        "gps_fix": f.is_gps_fix(),
    });
    if let Some(e) = f.lat_err_1sigma_m {
        v["lat_err_m"] = json!(e);
    }
    if let Some(e) = f.lon_err_1sigma_m {
        v["lon_err_m"] = json!(e);
    }
    if timed {
        v["t_receive_s"] = json!(secs(f.t_receive));
        v["t_valid_s"] = json!(t_valid.map(secs));
    }
    v
}

fn nmea(file: &PathBuf, latency_ms: i64, out: &mut impl Write) -> anyhow::Result<()> {
    let latency = Latency::new(Span::from_ms(latency_ms))
        .map_err(|_| anyhow::anyhow!("--latency-ms must not be negative"))?;
    let mut rd = TnmeaReader::new(open(file)?);
    let mut asm = EpochAssembler::new(EpochConfig::default());
    let mut clock = ValidityClock::new(ValidityConfig {
        latency,
        ..ValidityConfig::default()
    });
    let mut timed = None;
    let mut fixes = 0u64;
    let mut progress = Progress::new();
    let mut emit = |asm: &mut EpochAssembler,
                    clock: &mut ValidityClock,
                    timed: bool,
                    out: &mut dyn Write|
     -> anyhow::Result<()> {
        while let Some(f) = asm.next_fix() {
            let tv = if timed { clock.stamp(&f) } else { None };
            writeln!(out, "{}", fix_json(&f, timed, tv))?;
            fixes += 1;
        }
        Ok(())
    };
    while let Some(l) = rd
        .read_line()
        .with_context(|| format!("reading {}", file.display()))?
    {
        progress.tick("lines");
        let is_timed = *timed.get_or_insert(l.t.is_some());
        let t = l.t.unwrap_or(MonoTime::ZERO);
        if is_timed {
            asm.poll(t);
        }
        asm.push_line(l.sentence.as_bytes(), t);
        emit(&mut asm, &mut clock, is_timed, out)?;
    }
    asm.finish();
    emit(&mut asm, &mut clock, timed.unwrap_or(false), out)?;
    progress.done();
    let c = asm.counts();
    let r = &c.rejected;
    let v = clock.counts();
    writeln!(
        out,
        "{}",
        json!({
            "class": "summary",
            "fixes": fixes,
            "lines": c.lines,
            "used": c.used,
            "skipped": c.skipped,
            "rejected": {
                "non_ascii": r.non_ascii, "too_long": r.too_long,
                "not_a_sentence": r.not_a_sentence, "truncated": r.truncated,
                "bad_checksum": r.bad_checksum, "malformed": r.malformed,
            },
            "comments": c.comments,
            "late": c.late,
            "bad_prefixes": rd.bad_prefixes,
            "clock": rd.clock(),
            "utc_offset_s": clock.offset().map(|o| o.as_secs_f64()),
            "latency_s": latency.span().as_secs_f64(),
            "offset_outliers": v.outliers,
            "clock_steps": v.steps,
        })
    )?;
    Ok(())
}

fn travel(t: Travel) -> &'static str {
    match t {
        Travel::Forward => "forward",
        Travel::Reverse => "reverse",
        Travel::Unknown => "unknown",
    }
}

fn can(
    file: &PathBuf,
    mapping: &Path,
    iface: Option<&str>,
    out: &mut impl Write,
) -> anyhow::Result<()> {
    let m = load_mapping(mapping)?;
    for n in &m.notes {
        eprintln!("note: {n}");
    }
    let mut can = CanStream::new(&m, open(file)?, iface.map(str::to_owned));
    let mut samples = 0u64;
    let mut inputs = VecDeque::new();
    let mut progress = Progress::new();
    while can
        .read_into(&mut inputs)
        .with_context(|| format!("reading {}", file.display()))?
    {
        progress.tick("frames");
        for input in inputs.drain(..) {
            let v = match input {
                DriveInput::Pulses(d) => {
                    json!({"class": "pulse_delta", "t_s": secs(d.t), "dt_s": d.dt.as_secs_f64(), "delta": d.delta})
                }
                DriveInput::Can { sample, .. } => {
                    samples += 1;
                    sample_json(&sample)
                }
                DriveInput::Gps(_) => continue,
            };
            writeln!(out, "{v}")?;
        }
    }
    progress.done();
    writeln!(out, "{}", can_summary(&can, samples, &m.notes))?;
    Ok(())
}

/// One decoded CAN sample as a JSON line.
fn sample_json(s: &CanSample) -> Value {
    match *s {
        CanSample::WheelSpeeds { t, speed_mps } => json!({
            "class": "wheel_speeds", "t_s": secs(t),
            "fl_mps": speed_mps[0], "fr_mps": speed_mps[1],
            "rl_mps": speed_mps[2], "rr_mps": speed_mps[3],
        }),
        CanSample::WheelPulses { t, count } => {
            json!({"class": "wheel_pulses", "t_s": secs(t), "count": count})
        }
        CanSample::YawRate {
            t,
            yaw_rate_ccw_dps,
        } => {
            json!({"class": "yaw_rate", "t_s": secs(t), "yaw_rate_ccw_dps": yaw_rate_ccw_dps})
        }
        CanSample::Direction { t, travel: tr } => {
            json!({"class": "direction", "t_s": secs(t), "travel": travel(tr)})
        }
    }
}

/// The closing summary line of `gpsdr decode can`.
fn can_summary<R: std::io::BufRead>(
    can: &CanStream<'_, R>,
    samples: u64,
    notes: &[String],
) -> Value {
    let c = can.candump_counts();
    let k = can.monitor_counts();
    let p = can.pulse_counts();
    json!({
        "class": "summary",
        "records": c.records, "comments": c.comments, "rejected_lines": c.rejected,
        "clock": can.clock(), "other_iface": can.other_iface(),
        "mapped_frames": k.frames, "samples": samples, "zero_padded": k.zero_padded,
        "stale": k.stale, "stuck": k.stuck, "dropped_frames": can.dropped(),
        "lost_by_counter": k.lost_by_counter, "lost_by_time": k.lost_by_time, "gaps": k.gaps,
        "checksums_checked": k.checksums_checked, "bad_checksums": k.bad_checksums,
        "pulse_wraps": p.wraps, "pulse_gaps": p.gaps, "pulse_resets": p.resets,
        "notes": notes,
    })
}
