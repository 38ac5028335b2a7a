//! # gpsdr-gps: NMEA from a serial port to `gpsdr/sensor/gps/fix`
//!
//! A thin loop over `gpsdr-decode`: bytes are split into lines stamped with the
//! monotonic time their first byte was read ([`LineSplitter`]), lines are assembled into
//! epochs ([`gpsdr_decode::gps_epoch`]), and each epoch is published as a
//! [`GpsFixV1`] ([`fix_message`]). A device that vanishes is reopened with back-off
//! ([`run`]); nothing a receiver sends can stop the loop.
//!
//! - Fixes are numbered with one [`SeqCounter`] over the process's services (the
//!   daemon's merger orders each process by it).
//! - `--record FILE` ([`record`]): every line read, as timestamped NMEA on
//!   `CLOCK_REALTIME` (`# clock=realtime`), the clock `candump -l` uses.
//! - `--replay FILE --speed X` ([`replay`]): a timestamped or plain NMEA log published
//!   instead of the device, with the times `gpsdr replay` gives its fixes, paced by
//!   `gpsdr-pace` (speed; back-pressure from the daemon's poses).
//!
//! Time of validity, live: `t_valid = t_receive - [fix] latency_ms`, the first byte's
//! monotonic read time minus the receiver's output latency (default 0.2 s, the drive
//! folders' default: the u-blox M8 on the comma2k19 RAV4 minute).

pub mod baud_probe;
pub mod config;
pub mod record;
pub mod replay;

use std::io::{self, Read};
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::Context;
use gpsdr_decode::gps_epoch::{EpochAssembler, EpochConfig, NmeaCounts};
use gpsdr_ipc_types::bus::SeqCounter;
use gpsdr_ipc_types::clock::monotonic_now;
use gpsdr_ipc_types::services::GPS_FIX;
use gpsdr_ipc_types::{Bus, GpsFixV1, TopicPublisher};
use gpsdr_process::Notifier;
use gpsdr_units::time::{MonoTime, Span};
use tracing::{debug, info, warn};

use baud_probe::{BaudProbe, ProbeCounts};
pub use config::Config;
use config::{AUTO_BAUDS, Baud};
use record::NmeaRecorder;

/// The conversion gpsdr-gps publishes with (in gpsdr-messages, shared with the daemon's tests).
pub use gpsdr_messages::fix_message;

/// Longest line kept; a longer run of bytes without `\n` is cut here and rejected as too long.
pub const MAX_LINE_BYTES: usize = 256;

/// Splits a byte stream into lines, each stamped with the time its first byte was read.
#[derive(Debug, Default)]
pub struct LineSplitter {
    buf: Vec<u8>,
    t_first: Option<MonoTime>,
}

impl LineSplitter {
    /// Feeds one read's bytes (read at `t`); calls `line(bytes, t_first_byte)` per complete line.
    pub fn push(&mut self, chunk: &[u8], t: MonoTime, mut line: impl FnMut(&[u8], MonoTime)) {
        for &b in chunk {
            let t0 = *self.t_first.get_or_insert(t);
            self.buf.push(b);
            if b == b'\n' || self.buf.len() >= MAX_LINE_BYTES {
                line(&self.buf, t0);
                self.buf.clear();
                self.t_first = None;
            }
        }
    }

    /// Drops a partial line (the device went away mid-line).
    pub fn reset(&mut self) -> bool {
        let had = !self.buf.is_empty();
        self.buf.clear();
        self.t_first = None;
        had
    }
}

/// What happened since start, for the status lines.
#[derive(Debug, Default)]
pub struct Stats {
    pub bytes: u64,
    pub fixes_published: u64,
    pub publish_errors: u64,
    pub read_errors: u64,
    pub opens: u64,
    pub open_failures: u64,
    pub partial_lines_dropped: u64,
    /// The line's rate: configured, or found by probing (`baud = "auto"`).
    pub baud: Option<u32>,
    /// What probing the rate counted (the wrong rates' garbage).
    pub probe: ProbeCounts,
    /// Lines that could not be written to the `--record` file.
    pub record_errors: u64,
    /// Total time the device was gone, over all outages.
    pub gone_total: Duration,
    pub last_outage: Option<Duration>,
}

fn counts_line(c: &NmeaCounts, s: &Stats) -> String {
    let r = &c.rejected;
    let skipped: u64 = c.skipped.values().sum();
    format!(
        "fixes={} lines={} used={} skipped={} rejected={} bad_checksum={} non_ascii={} \
         too_long={} not_a_sentence={} truncated={} malformed={} late={} comments={} bytes={} \
         partial_lines_dropped={} read_errors={} publish_errors={} record_errors={} opens={} \
         open_failures={} gone_total_s={:.3} last_outage_s={} baud={} probe_bytes={} \
         probe_valid_lines={} probe_rejected_lines={} baud_switches={}",
        s.fixes_published,
        c.lines,
        c.used,
        skipped,
        r.total(),
        r.bad_checksum,
        r.non_ascii,
        r.too_long,
        r.not_a_sentence,
        r.truncated,
        r.malformed,
        c.late,
        c.comments,
        s.bytes,
        s.partial_lines_dropped,
        s.read_errors,
        s.publish_errors,
        s.record_errors,
        s.opens,
        s.open_failures,
        s.gone_total.as_secs_f64(),
        s.last_outage
            .map(|d| format!("{:.3}", d.as_secs_f64()))
            .unwrap_or_else(|| "none".into()),
        s.baud
            .map(|b| b.to_string())
            .unwrap_or_else(|| "none".into()),
        s.probe.bytes,
        s.probe.valid_lines,
        s.probe.rejected_lines,
        s.probe.switches,
    )
}

fn open_port(cfg: &Config, baud: u32) -> serialport::Result<Box<dyn serialport::SerialPort>> {
    let path = cfg.device.to_string_lossy();
    // The timeout is never 0: serialport's default of 0 makes every read return at once.
    serialport::new(path, baud).timeout(cfg.read_timeout).open()
}

enum Device {
    Open(Box<dyn serialport::SerialPort>),
    /// Open, the rate not known yet (`baud = "auto"`).
    Probing(Box<dyn serialport::SerialPort>, BaudProbe),
    Gone {
        since: Instant,
        next_try: Instant,
        backoff: Duration,
        /// Whether it was open before (false at start: "not there yet").
        was_open: bool,
    },
}

/// The program: reads `cfg.device` until `stop` is set, publishing every fix; with
/// `record`, also writes every line read to that file ([`record`]).
pub fn run(
    cfg: &Config,
    bus: &Bus,
    stop: Arc<AtomicBool>,
    record: Option<&Path>,
) -> anyhow::Result<Stats> {
    // One sequence over the process's services (today the one fix service).
    let seq = SeqCounter::new();
    let mut publisher: TopicPublisher<GpsFixV1> = bus.publisher_with_seq(GPS_FIX, &seq)?;
    let mut recorder = match record {
        Some(p) => {
            let r = NmeaRecorder::open(p)
                .with_context(|| format!("opening the recording {}", p.display()))?;
            info!(file = %p.display(), "recording timestamped NMEA on CLOCK_REALTIME");
            Some(r)
        }
        None => None,
    };
    let mut asm = EpochAssembler::new(EpochConfig {
        silence_timeout: Span::from_duration(cfg.silence_timeout),
        cycles_to_learn: cfg.cycles_to_learn,
    });
    let latency = Span::from_duration(cfg.latency);
    let mut splitter = LineSplitter::default();
    let mut stats = Stats::default();
    let mut buf = [0u8; 1024];
    let start = Instant::now();
    let mut dev = Device::Gone {
        since: start,
        next_try: start,
        backoff: cfg.reopen_backoff_min,
        was_open: false,
    };
    let mut next_status = start + cfg.status_interval;
    info!(
        device = %cfg.device.display(),
        baud = %cfg.baud,
        service = GPS_FIX.spec.name,
        "gpsdr-gps started"
    );
    if let Baud::Fixed(b) = cfg.baud {
        stats.baud = Some(b);
    }
    // systemd (Type=notify): the fix service exists now; pings from this loop.
    let mut notifier = Notifier::from_env().context("$NOTIFY_SOCKET")?;
    notifier.ready(&format!("reading {}", cfg.device.display()));

    while !stop.load(Ordering::Relaxed) {
        notifier.main_loop_tick();
        let now = Instant::now();
        if !cfg.status_interval.is_zero() && now >= next_status {
            next_status = now + cfg.status_interval;
            let state = match &dev {
                Device::Open(_) => "open".to_owned(),
                Device::Probing(_, p) => format!("open, probing {} baud", p.rate()),
                Device::Gone { since, .. } => {
                    format!("gone for {:.1} s", now.duration_since(*since).as_secs_f64())
                }
            };
            info!(
                "status: device {state}; {}",
                counts_line(asm.counts(), &stats)
            );
        }
        match &mut dev {
            Device::Gone {
                since,
                next_try,
                backoff,
                was_open,
            } => {
                if now < *next_try {
                    std::thread::sleep((*next_try - now).min(cfg.read_timeout));
                    continue;
                }
                let baud = match cfg.baud {
                    Baud::Fixed(b) => b,
                    Baud::Auto => BaudProbe::new(stats.baud, cfg.baud_probe, now).rate(),
                };
                match open_port(cfg, baud) {
                    Ok(port) => {
                        stats.opens += 1;
                        if *was_open {
                            let gone = now.duration_since(*since);
                            stats.gone_total += gone;
                            stats.last_outage = Some(gone);
                            info!(
                                device = %cfg.device.display(),
                                gone_s = format!("{:.3}", gone.as_secs_f64()),
                                "device back after {:.3} s; stream resumes",
                                gone.as_secs_f64()
                            );
                        } else {
                            info!(device = %cfg.device.display(), "device opened");
                        }
                        dev = match cfg.baud {
                            Baud::Fixed(_) => Device::Open(port),
                            Baud::Auto => {
                                let p = BaudProbe::new(stats.baud, cfg.baud_probe, now);
                                info!(baud = p.rate(), "probing the baud rate");
                                Device::Probing(port, p)
                            }
                        };
                    }
                    Err(e) => {
                        stats.open_failures += 1;
                        if stats.open_failures == 1 || backoff.as_millis() >= 1000 {
                            warn!(device = %cfg.device.display(), "cannot open: {e}; retrying in {} ms", backoff.as_millis());
                        }
                        *next_try = now + *backoff;
                        *backoff = (*backoff * 2).min(cfg.reopen_backoff_max);
                    }
                }
            }
            Device::Open(port) => match port.read(&mut buf) {
                Ok(0) => {
                    // EOF: the other side is gone.
                    dev = gone(&mut asm, &mut splitter, &mut stats, cfg, "end of file");
                }
                Ok(n) => {
                    let t = monotonic_now();
                    stats.bytes += n as u64;
                    match &mut recorder {
                        None => splitter.push(&buf[..n], t, |line, t0| asm.push_line(line, t0)),
                        Some(r) => {
                            r.note_clocks();
                            splitter.push(&buf[..n], t, |line, t0| {
                                if let Err(e) = r.line(line, t0) {
                                    stats.record_errors += 1;
                                    if stats.record_errors == 1 {
                                        warn!("writing {} failed: {e}", r.path().display());
                                    }
                                }
                                asm.push_line(line, t0)
                            });
                            let _ = r.flush_now_and_then();
                        }
                    }
                }
                Err(e)
                    if matches!(
                        e.kind(),
                        io::ErrorKind::TimedOut
                            | io::ErrorKind::WouldBlock
                            | io::ErrorKind::Interrupted
                    ) =>
                {
                    asm.poll(monotonic_now());
                }
                Err(e) => {
                    stats.read_errors += 1;
                    let why = format!("{e} ({:?})", e.kind());
                    dev = gone(&mut asm, &mut splitter, &mut stats, cfg, &why);
                }
            },
            Device::Probing(port, probe) => {
                let locked = match port.read(&mut buf) {
                    Ok(0) => Err("end of file".to_owned()),
                    Ok(n) => {
                        stats.bytes += n as u64;
                        Ok(probe.push(&buf[..n], &mut stats.probe))
                    }
                    Err(e)
                        if matches!(
                            e.kind(),
                            io::ErrorKind::TimedOut
                                | io::ErrorKind::WouldBlock
                                | io::ErrorKind::Interrupted
                        ) =>
                    {
                        Ok(false)
                    }
                    Err(e) => {
                        stats.read_errors += 1;
                        Err(format!("{e} ({:?})", e.kind()))
                    }
                };
                match locked {
                    Err(why) => dev = gone(&mut asm, &mut splitter, &mut stats, cfg, &why),
                    Ok(true) => {
                        let b = probe.rate();
                        stats.baud = Some(b);
                        info!(baud = b, "baud rate found: {b} (checksummed NMEA)");
                        let Device::Probing(port, _) =
                            std::mem::replace(&mut dev, Device::gone_now(cfg))
                        else {
                            unreachable!("matched above")
                        };
                        dev = Device::Open(port);
                    }
                    Ok(false) => {
                        if let Some(b) = probe.poll(Instant::now(), &mut stats.probe) {
                            if probe.wrapped() {
                                warn!(
                                    "no checksummed NMEA at any of {AUTO_BAUDS:?} baud yet; trying again"
                                );
                            }
                            let switched = port
                                .set_baud_rate(b)
                                .and_then(|()| port.clear(serialport::ClearBuffer::Input));
                            match switched {
                                Ok(()) => debug!(baud = b, "probing"),
                                Err(e) => {
                                    stats.read_errors += 1;
                                    let why = format!("setting {b} baud: {e}");
                                    dev = gone(&mut asm, &mut splitter, &mut stats, cfg, &why);
                                }
                            }
                        }
                    }
                }
            }
        }
        while let Some(fix) = asm.next_fix() {
            let msg = fix_message(&fix, latency, cfg.source_instance);
            match publisher.publish(msg) {
                Ok(_) => stats.fixes_published += 1,
                Err(e) => {
                    stats.publish_errors += 1;
                    warn!("publishing a fix failed: {e}");
                }
            }
        }
    }
    if let Some(r) = &mut recorder
        && let Err(e) = r.flush()
    {
        stats.record_errors += 1;
        warn!("writing {} failed: {e}", r.path().display());
    }
    asm.finish();
    while let Some(fix) = asm.next_fix() {
        if publisher
            .publish(fix_message(&fix, latency, cfg.source_instance))
            .is_ok()
        {
            stats.fixes_published += 1;
        }
    }
    info!("exit: {}", counts_line(asm.counts(), &stats));
    Ok(stats)
}

fn gone(
    asm: &mut EpochAssembler,
    splitter: &mut LineSplitter,
    stats: &mut Stats,
    cfg: &Config,
    why: &str,
) -> Device {
    warn!(device = %cfg.device.display(), "device gone: {why}; reopening with back-off");
    if splitter.reset() {
        stats.partial_lines_dropped += 1;
    }
    // What arrived of the open epoch is still a fix of its time.
    asm.finish();
    Device::gone_now(cfg)
}

impl Device {
    fn gone_now(cfg: &Config) -> Device {
        let now = Instant::now();
        Device::Gone {
            since: now,
            next_try: now + cfg.reopen_backoff_min,
            backoff: cfg.reopen_backoff_min,
            was_open: true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_carry_the_time_of_their_first_byte() {
        let mut s = LineSplitter::default();
        let mut got = Vec::new();
        let t = MonoTime::from_ns;
        s.push(b"$GPGGA,1", t(10), |l, t0| got.push((l.to_vec(), t0)));
        s.push(b"23*00\r\n$GP", t(20), |l, t0| got.push((l.to_vec(), t0)));
        s.push(b"RMC\n", t(30), |l, t0| got.push((l.to_vec(), t0)));
        assert_eq!(
            got,
            vec![
                (b"$GPGGA,123*00\r\n".to_vec(), t(10)),
                (b"$GPRMC\n".to_vec(), t(20))
            ]
        );
        // A run of garbage without a newline is cut, never grows without bound.
        got.clear();
        s.push(&[0xAA; 600], t(40), |l, t0| got.push((l.to_vec(), t0)));
        assert_eq!(got.len(), 2);
        assert!(got.iter().all(|(l, _)| l.len() == MAX_LINE_BYTES));
        assert!(s.reset(), "600 - 512 bytes left over");
    }
}
