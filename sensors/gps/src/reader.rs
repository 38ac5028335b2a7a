//! gpsdr-gps's reader as a state machine: one serial device, its lines assembled into
//! fixes. [`crate::run`] calls it from its loop (the stop flag and systemd's notify
//! protocol stay there); tests drive it in-process on a pseudo-terminal.
//!
//! - [`Reader::new`]: the recording opened, the device not yet (the first
//!   [`Reader::on_wake`] opens it);
//! - [`Reader::on_tick`]: the status line, every `status_interval`;
//! - [`Reader::on_wake`]: one round with the device (open it, reopen it with back-off,
//!   probe its rate, or read it, at most `read_timeout`), then every finished fix published;
//! - [`Reader::shutdown`]: the open epoch finished and published, the exit line logged.

use std::io::{self, Read};
use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::Context;
use gpsdr_decode::gps_epoch::{EpochAssembler, EpochConfig, NmeaCounts};
use gpsdr_ipc_types::clock::monotonic_now;
use gpsdr_ipc_types::{GpsFixV1, TopicPublisher};
use gpsdr_units::time::Span;
use tracing::{debug, info, warn};

use crate::baud_probe::{BaudProbe, ProbeCounts};
use crate::config::{AUTO_BAUDS, Baud, Config};
use crate::record::NmeaRecorder;
use crate::{LineSplitter, fix_message};

/// The log lines keep the target they had when this was the binary's (or the
/// crate root's) code.
const LOG_TARGET: &str = "gpsdr_gps";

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

/// A read that found nothing this time, not a device gone.
fn nothing_yet(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        io::ErrorKind::TimedOut | io::ErrorKind::WouldBlock | io::ErrorKind::Interrupted
    )
}

/// One serial device read into fixes.
pub struct Reader {
    cfg: Config,
    asm: EpochAssembler,
    latency: Span,
    splitter: LineSplitter,
    stats: Stats,
    dev: Device,
    recorder: Option<NmeaRecorder>,
    next_status: Instant,
    buf: [u8; 1024],
}

impl Reader {
    /// With `record`, every line read is also written to that file ([`crate::record`]).
    pub fn new(cfg: &Config, record: Option<&Path>, now: Instant) -> anyhow::Result<Reader> {
        let recorder = match record {
            Some(p) => {
                let r = NmeaRecorder::open(p)
                    .with_context(|| format!("opening the recording {}", p.display()))?;
                info!(target: LOG_TARGET, file = %p.display(), "recording timestamped NMEA on CLOCK_REALTIME");
                Some(r)
            }
            None => None,
        };
        let asm = EpochAssembler::new(EpochConfig {
            silence_timeout: Span::from_duration(cfg.silence_timeout),
            cycles_to_learn: cfg.cycles_to_learn,
        });
        let stats = Stats {
            baud: match cfg.baud {
                Baud::Fixed(b) => Some(b),
                Baud::Auto => None,
            },
            ..Stats::default()
        };
        Ok(Reader {
            cfg: cfg.clone(),
            asm,
            latency: Span::from_duration(cfg.latency),
            splitter: LineSplitter::default(),
            stats,
            dev: Device::Gone {
                since: now,
                next_try: now,
                backoff: cfg.reopen_backoff_min,
                was_open: false,
            },
            recorder,
            next_status: now + cfg.status_interval,
            buf: [0; 1024],
        })
    }

    pub fn stats(&self) -> &Stats {
        &self.stats
    }

    /// The status line, when `status_interval` (not 0) has passed since the last.
    pub fn on_tick(&mut self, now: Instant) {
        if self.cfg.status_interval.is_zero() || now < self.next_status {
            return;
        }
        self.next_status = now + self.cfg.status_interval;
        let state = match &self.dev {
            Device::Open(_) => "open".to_owned(),
            Device::Probing(_, p) => format!("open, probing {} baud", p.rate()),
            Device::Gone { since, .. } => {
                format!("gone for {:.1} s", now.duration_since(*since).as_secs_f64())
            }
        };
        info!(target: LOG_TARGET,
            "status: device {state}; {}",
            counts_line(self.asm.counts(), &self.stats)
        );
    }

    /// One round with the device, then every finished fix published on `out`. Blocks
    /// at most `read_timeout` (a read, or the wait before the next open).
    pub fn on_wake(&mut self, now: Instant, out: &mut TopicPublisher<GpsFixV1>) {
        let waited = match self.dev {
            Device::Gone { .. } => self.open(now),
            Device::Open(_) => {
                self.read();
                false
            }
            Device::Probing(..) => {
                self.probe();
                false
            }
        };
        if waited {
            return;
        }
        while let Some(fix) = self.asm.next_fix() {
            let msg = fix_message(&fix, self.latency, self.cfg.source_instance);
            match out.publish(msg) {
                Ok(_) => self.stats.fixes_published += 1,
                Err(e) => {
                    self.stats.publish_errors += 1;
                    warn!(target: LOG_TARGET, "publishing a fix failed: {e}");
                }
            }
        }
    }

    /// At exit: the recording flushed, the open epoch finished and published, the exit
    /// line logged.
    pub fn shutdown(mut self, out: &mut TopicPublisher<GpsFixV1>) -> Stats {
        if let Some(r) = &mut self.recorder
            && let Err(e) = r.flush()
        {
            self.stats.record_errors += 1;
            warn!(target: LOG_TARGET, "writing {} failed: {e}", r.path().display());
        }
        self.asm.finish();
        while let Some(fix) = self.asm.next_fix() {
            if out
                .publish(fix_message(&fix, self.latency, self.cfg.source_instance))
                .is_ok()
            {
                self.stats.fixes_published += 1;
            }
        }
        info!(target: LOG_TARGET, "exit: {}", counts_line(self.asm.counts(), &self.stats));
        self.stats
    }

    /// The device is gone: waits for the next try (true), or tries to open it.
    fn open(&mut self, now: Instant) -> bool {
        let cfg = &self.cfg;
        let Device::Gone {
            since,
            next_try,
            backoff,
            was_open,
        } = &mut self.dev
        else {
            return false;
        };
        if now < *next_try {
            std::thread::sleep((*next_try - now).min(cfg.read_timeout));
            return true;
        }
        let baud = match cfg.baud {
            Baud::Fixed(b) => b,
            Baud::Auto => BaudProbe::new(self.stats.baud, cfg.baud_probe, now).rate(),
        };
        match open_port(cfg, baud) {
            Ok(port) => {
                self.stats.opens += 1;
                if *was_open {
                    let gone = now.duration_since(*since);
                    self.stats.gone_total += gone;
                    self.stats.last_outage = Some(gone);
                    info!(target: LOG_TARGET,
                        device = %cfg.device.display(),
                        gone_s = format!("{:.3}", gone.as_secs_f64()),
                        "device back after {:.3} s; stream resumes",
                        gone.as_secs_f64()
                    );
                } else {
                    info!(target: LOG_TARGET, device = %cfg.device.display(), "device opened");
                }
                self.dev = match cfg.baud {
                    Baud::Fixed(_) => Device::Open(port),
                    Baud::Auto => {
                        let p = BaudProbe::new(self.stats.baud, cfg.baud_probe, now);
                        info!(target: LOG_TARGET, baud = p.rate(), "probing the baud rate");
                        Device::Probing(port, p)
                    }
                };
            }
            Err(e) => {
                self.stats.open_failures += 1;
                if self.stats.open_failures == 1 || backoff.as_millis() >= 1000 {
                    warn!(target: LOG_TARGET, device = %cfg.device.display(), "cannot open: {e}; retrying in {} ms", backoff.as_millis());
                }
                *next_try = now + *backoff;
                *backoff = (*backoff * 2).min(cfg.reopen_backoff_max);
            }
        }
        false
    }

    /// Reads the open device: its lines to the assembler (and the recording).
    fn read(&mut self) {
        let Device::Open(port) = &mut self.dev else {
            return;
        };
        match port.read(&mut self.buf) {
            // EOF: the other side is gone.
            Ok(0) => self.lost("end of file"),
            Ok(n) => {
                let t = monotonic_now();
                self.stats.bytes += n as u64;
                let (asm, stats) = (&mut self.asm, &mut self.stats);
                match &mut self.recorder {
                    None => self
                        .splitter
                        .push(&self.buf[..n], t, |line, t0| asm.push_line(line, t0)),
                    Some(r) => {
                        r.note_clocks();
                        self.splitter.push(&self.buf[..n], t, |line, t0| {
                            if let Err(e) = r.line(line, t0) {
                                stats.record_errors += 1;
                                if stats.record_errors == 1 {
                                    warn!(target: LOG_TARGET, "writing {} failed: {e}", r.path().display());
                                }
                            }
                            asm.push_line(line, t0)
                        });
                        let _ = r.flush_now_and_then();
                    }
                }
            }
            Err(e) if nothing_yet(&e) => self.asm.poll(monotonic_now()),
            Err(e) => {
                self.stats.read_errors += 1;
                self.lost(&format!("{e} ({:?})", e.kind()));
            }
        }
    }

    /// Reads the device while its rate is probed (`baud = "auto"`): locks on the rate
    /// that gives checksummed NMEA, else switches to the next when its time is up.
    fn probe(&mut self) {
        let Device::Probing(port, probe) = &mut self.dev else {
            return;
        };
        let locked = match port.read(&mut self.buf) {
            Ok(0) => Err("end of file".to_owned()),
            Ok(n) => {
                self.stats.bytes += n as u64;
                Ok(probe.push(&self.buf[..n], &mut self.stats.probe))
            }
            Err(e) if nothing_yet(&e) => Ok(false),
            Err(e) => {
                self.stats.read_errors += 1;
                Err(format!("{e} ({:?})", e.kind()))
            }
        };
        match locked {
            Err(why) => self.lost(&why),
            Ok(true) => {
                let b = probe.rate();
                self.stats.baud = Some(b);
                info!(target: LOG_TARGET, baud = b, "baud rate found: {b} (checksummed NMEA)");
                let Device::Probing(port, _) =
                    std::mem::replace(&mut self.dev, Device::gone_now(&self.cfg))
                else {
                    unreachable!("matched above")
                };
                self.dev = Device::Open(port);
            }
            Ok(false) => {
                let Some(b) = probe.poll(Instant::now(), &mut self.stats.probe) else {
                    return;
                };
                if probe.wrapped() {
                    warn!(target: LOG_TARGET, "no checksummed NMEA at any of {AUTO_BAUDS:?} baud yet; trying again");
                }
                let switched = port
                    .set_baud_rate(b)
                    .and_then(|()| port.clear(serialport::ClearBuffer::Input));
                match switched {
                    Ok(()) => debug!(target: LOG_TARGET, baud = b, "probing"),
                    Err(e) => {
                        self.stats.read_errors += 1;
                        self.lost(&format!("setting {b} baud: {e}"));
                    }
                }
            }
        }
    }

    /// The device went away (`why`): reopened with back-off.
    fn lost(&mut self, why: &str) {
        warn!(target: LOG_TARGET, device = %self.cfg.device.display(), "device gone: {why}; reopening with back-off");
        if self.splitter.reset() {
            self.stats.partial_lines_dropped += 1;
        }
        // What arrived of the open epoch is still a fix of its time.
        self.asm.finish();
        self.dev = Device::gone_now(&self.cfg);
    }
}
