//! gpsdr-can's reader as a state machine: one interface, its frames decoded into wheel
//! and gyro samples. [`crate::run`] calls it from its loop (the stop request's wait
//! deadline and systemd's notify protocol stay there); tests drive it in-process on a
//! Unix datagram socket (`interface = "unix:PATH"`).
//!
//! - [`Reader::new`]: the recording opened, the mapping loaded, the interface not yet
//!   (the first [`Reader::on_wake`] opens it);
//! - [`Reader::on_tick`]: the status line, every `status_interval`;
//! - [`Reader::on_wake`]: one round with the interface (open it, reopen it with
//!   back-off, or wait for frames until a deadline and read them), every sample
//!   published as it is decoded;
//! - [`Reader::shutdown`]: the recording flushed, the exit line logged.

use std::os::fd::AsRawFd;
use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::Context;
use gpsdr_ipc_types::bus::{PortOpenError, SeqCounter};
use gpsdr_ipc_types::services::{CAN_GYRO, CAN_WHEEL};
use gpsdr_ipc_types::{Bus, GyroSampleV1, TopicPublisher, WheelSampleV1};
use gpsdr_units::time::{MonoTime, Span};
use socketcan::{CanSocket, Socket, SocketOptions};
use tracing::{info, warn};

use crate::record::CanRecorder;
use crate::rx::{self, Rx};
use crate::wake::{self, StopRequest, Wake};
use crate::{
    Config, Counts, Decoder, Out, StampSource, clock_pair, config, decode_frame, filters,
    load_mapping, monitor_line, receive_time,
};

/// The log lines keep the target they had when this was the binary's (or the
/// crate root's) code.
const LOG_TARGET: &str = "gpsdr_can";

/// The process's publishers, numbered with one sequence over both services (the
/// daemon's merger orders by it).
pub struct Publishers {
    seq: SeqCounter,
    wheel: TopicPublisher<WheelSampleV1>,
    gyro: TopicPublisher<GyroSampleV1>,
}

impl Publishers {
    pub fn open(bus: &Bus) -> Result<Publishers, PortOpenError> {
        let seq = SeqCounter::new();
        Ok(Publishers {
            wheel: bus.publisher_with_seq(CAN_WHEEL, &seq)?,
            gyro: bus.publisher_with_seq(CAN_GYRO, &seq)?,
            seq,
        })
    }

    /// The sequence number the next sample gets.
    pub fn next_seq(&self) -> u64 {
        self.seq.peek()
    }

    /// Whether both services have a subscriber (they keep no history).
    pub fn subscribed(&self) -> bool {
        self.wheel.subscriber_count() > 0 && self.gyro.subscriber_count() > 0
    }

    /// Publishes `m`, counting it (or the failure, the first one logged) in `c`.
    pub fn publish(&mut self, m: Out, c: &mut Counts) {
        let r = match m {
            Out::Wheel(w) => self.wheel.publish(w).map(|_| &mut c.wheel_published),
            Out::Gyro(g) => self.gyro.publish(g).map(|_| &mut c.gyro_published),
        };
        match r {
            Ok(n) => *n += 1,
            Err(e) => {
                c.publish_errors += 1;
                if c.publish_errors == 1 {
                    warn!(target: LOG_TARGET, "publishing failed: {e}");
                }
            }
        }
    }
}

/// What frames are read from: a SocketCAN socket, or a Unix datagram socket carrying
/// the same bytes (`interface = "unix:PATH"`).
enum Sock {
    Can(CanSocket),
    Unix(std::os::unix::net::UnixDatagram),
}

impl Sock {
    fn as_raw_fd(&self) -> std::os::fd::RawFd {
        match self {
            Sock::Can(s) => s.as_raw_fd(),
            Sock::Unix(s) => s.as_raw_fd(),
        }
    }
}

struct Open {
    sock: Sock,
    /// The last receive time published: frames come in the kernel's order, so their
    /// receive times never go back (a remaining clock-read error is clamped away).
    last_rx: Option<MonoTime>,
    frames_since_open: u64,
    last_drops: Option<u32>,
    backoff: Duration,
}

enum Iface {
    Open(Box<Open>),
    Gone {
        since: Instant,
        next_try: Instant,
        backoff: Duration,
        was_open: bool,
    },
}

fn open_iface(cfg: &Config, ids: &[u32]) -> std::io::Result<Sock> {
    let sock = match cfg.interface.strip_prefix(config::UNIX_PREFIX) {
        Some(path) => {
            // A socket file left by an earlier run would make the bind fail.
            if std::fs::symlink_metadata(path)
                .is_ok_and(|m| std::os::unix::fs::FileTypeExt::is_socket(&m.file_type()))
            {
                std::fs::remove_file(path)?;
            }
            Sock::Unix(std::os::unix::net::UnixDatagram::bind(path)?)
        }
        None => {
            let sock = CanSocket::open(&cfg.interface)?;
            if let Err(e) = sock.set_filters(&filters(ids)) {
                warn!(target: LOG_TARGET,
                    "kernel filters not set ({e}): every frame is read and unmapped ones are counted"
                );
            }
            Sock::Can(sock)
        }
    };
    let s = rx::setup(sock.as_raw_fd(), cfg.rcvbuf_bytes);
    if !s.drop_counter && matches!(sock, Sock::Can(_)) {
        warn!(target: LOG_TARGET, "SO_RXQ_OVFL not available: kernel drops are not counted");
    }
    if !s.timestamps {
        warn!(target: LOG_TARGET, "SO_TIMESTAMPNS not available: frames get the read time");
    }
    info!(target: LOG_TARGET,
        interface = %cfg.interface,
        rcvbuf_bytes = s.rcvbuf_bytes.unwrap_or(0),
        ids = ?ids,
        "listening on {}",
        cfg.interface
    );
    Ok(sock)
}

/// One interface read into samples.
pub struct Reader {
    cfg: Config,
    ids: Vec<u32>,
    dec: Decoder,
    max_age: Span,
    c: Counts,
    outs: Vec<Out>,
    next_status: Instant,
    iface: Iface,
    recorder: Option<CanRecorder>,
}

impl Reader {
    /// With `record`, every frame read is also written to that file ([`crate::record`]).
    pub fn new(cfg: &Config, record: Option<&Path>, now: Instant) -> anyhow::Result<Reader> {
        let recorder = match record {
            Some(p) => {
                let r = CanRecorder::open(p, &cfg.interface)
                    .with_context(|| format!("opening the recording {}", p.display()))?;
                info!(target: LOG_TARGET, file = %p.display(), "recording candump -l lines (CLOCK_REALTIME stamps)");
                Some(r)
            }
            None => None,
        };
        let mapping = load_mapping(&cfg.mapping)?;
        for n in &mapping.notes {
            info!(target: LOG_TARGET, "mapping: {n}");
        }
        let ids = mapping.ids();
        let dec = Decoder::new(
            mapping,
            Span::from_duration(cfg.latency),
            cfg.source_instance,
            Span::from_duration(cfg.gear_hold),
        );
        Ok(Reader {
            cfg: cfg.clone(),
            ids,
            dec,
            max_age: Span::from_duration(cfg.max_stamp_age),
            c: Counts::default(),
            outs: Vec::new(),
            next_status: now + cfg.status_interval,
            iface: Iface::Gone {
                since: now,
                next_try: now,
                backoff: cfg.reopen_backoff_min,
                was_open: false,
            },
            recorder,
        })
    }

    pub fn counts(&self) -> &Counts {
        &self.c
    }

    /// When the next status line is due (`None`: only at exit).
    pub fn next_status(&self) -> Option<Instant> {
        (!self.cfg.status_interval.is_zero()).then_some(self.next_status)
    }

    /// The status line, when `status_interval` (not 0) has passed since the last.
    pub fn on_tick(&mut self, now: Instant) {
        if self.cfg.status_interval.is_zero() || now < self.next_status {
            return;
        }
        self.next_status = now + self.cfg.status_interval;
        let state = match &self.iface {
            Iface::Open(_) => "open".to_owned(),
            Iface::Gone { since, .. } => {
                format!("gone for {:.1} s", now.duration_since(*since).as_secs_f64())
            }
        };
        info!(target: LOG_TARGET,
            "status: interface {state}; {} {}",
            self.c.line(),
            monitor_line(&self.dec.monitor_counts())
        );
    }

    /// One round with the interface: opens it when it is time, or waits until a frame
    /// comes, `stop` is requested or `deadline` passes, and reads what came; each
    /// sample goes out on `out`. Fails only when the stop request cannot be waited for.
    pub fn on_wake(
        &mut self,
        now: Instant,
        stop: &StopRequest,
        deadline: Option<Instant>,
        out: &mut Publishers,
    ) -> anyhow::Result<()> {
        let until = |d: Option<Instant>| d.map(|d| d.saturating_duration_since(now));
        match &self.iface {
            Iface::Gone { next_try, .. } if now < *next_try => {
                let d = deadline.map_or(*next_try, |d| d.min(*next_try));
                wake::wait(None, stop, until(Some(d))).context("waiting for a stop request")?;
            }
            Iface::Gone { .. } => self.open(now),
            Iface::Open(_) => self.read(stop, until(deadline), out),
        }
        Ok(())
    }

    /// At exit: the recording flushed, the exit line logged.
    pub fn shutdown(mut self) -> Counts {
        if let Some(rec) = &mut self.recorder
            && let Err(e) = rec.flush()
        {
            record_failed(&mut self.c, rec, &e);
        }
        info!(target: LOG_TARGET,
            "exit: {} {}",
            self.c.line(),
            monitor_line(&self.dec.monitor_counts())
        );
        self.c
    }

    /// The interface is gone and it is time: tries to open it.
    fn open(&mut self, now: Instant) {
        let Iface::Gone {
            since,
            next_try,
            backoff,
            was_open,
        } = &mut self.iface
        else {
            return;
        };
        let cfg = &self.cfg;
        match open_iface(cfg, &self.ids) {
            Ok(sock) => {
                self.c.opens += 1;
                if *was_open {
                    info!(target: LOG_TARGET,
                        "interface {} reopened after {:.3} s",
                        cfg.interface,
                        now.duration_since(*since).as_secs_f64()
                    );
                }
                self.iface = Iface::Open(Box::new(Open {
                    sock,
                    last_rx: None,
                    frames_since_open: 0,
                    last_drops: None,
                    backoff: *backoff,
                }));
            }
            Err(e) => {
                self.c.open_failures += 1;
                if self.c.open_failures == 1 || backoff.as_millis() >= 1000 {
                    warn!(target: LOG_TARGET,
                        "cannot open {}: {e}; retrying in {} ms",
                        cfg.interface,
                        backoff.as_millis()
                    );
                }
                *next_try = now + *backoff;
                *backoff = (*backoff * 2).min(cfg.reopen_backoff_max);
            }
        }
    }

    /// Waits at most `timeout` for frames, reads and publishes them; a failed read
    /// closes the interface, to be reopened with back-off.
    fn read(&mut self, stop: &StopRequest, timeout: Option<Duration>, out: &mut Publishers) {
        let Iface::Open(o) = &mut self.iface else {
            return;
        };
        let fd = o.sock.as_raw_fd();
        let failed = match wake::wait(Some(fd), stop, timeout) {
            Ok(Wake::Timeout | Wake::Stop) => None,
            Ok(Wake::Readable) => {
                let (dec, c, outs) = (&mut self.dec, &mut self.c, &mut self.outs);
                let r = drain(fd, o, dec, c, self.max_age, outs, &mut self.recorder);
                if let Some(rec) = &mut self.recorder
                    && let Err(e) = rec.flush_now_and_then()
                {
                    record_failed(c, rec, &e);
                }
                for m in outs.drain(..) {
                    out.publish(m, c);
                }
                r.err()
            }
            Err(e) => Some(e),
        };
        let Some(e) = failed else {
            return;
        };
        let cfg = &self.cfg;
        self.c.read_errors += 1;
        warn!(target: LOG_TARGET,
            "reading {} failed: {e}; reopening with back-off",
            cfg.interface
        );
        let backoff = if o.frames_since_open > 0 {
            cfg.reopen_backoff_min
        } else {
            (o.backoff * 2).min(cfg.reopen_backoff_max)
        };
        let now = Instant::now();
        self.iface = Iface::Gone {
            since: now,
            next_try: now + backoff,
            backoff,
            was_open: true,
        };
    }
}

/// Most frames read per wake-up before publishing (bounds the batch, not the rate).
const DRAIN_MAX: usize = 512;

fn record_failed(c: &mut Counts, rec: &CanRecorder, e: &std::io::Error) {
    c.record_errors += 1;
    if c.record_errors == 1 {
        warn!(target: LOG_TARGET, "writing {} failed: {e}", rec.path().display());
    }
}

/// Reads what the socket holds (at most [`DRAIN_MAX`] frames), decoding each into `outs`.
fn drain(
    fd: std::os::fd::RawFd,
    o: &mut Open,
    dec: &mut Decoder,
    c: &mut Counts,
    max_age: Span,
    outs: &mut Vec<Out>,
    recorder: &mut Option<CanRecorder>,
) -> std::io::Result<()> {
    for _ in 0..DRAIN_MAX {
        let f = match rx::recv(fd)? {
            Rx::Empty => return Ok(()),
            Rx::Other(_) => {
                c.other_datagrams += 1;
                continue;
            }
            Rx::Frame(f) => f,
        };
        let (now_rt, now_mono) = clock_pair();
        let (t_rx, src) = receive_time(f.stamp_realtime_ns, now_rt, now_mono, max_age);
        let t_rx = o.last_rx.map_or(t_rx, |last| t_rx.max(last));
        o.last_rx = Some(t_rx);
        match src {
            StampSource::Kernel => c.stamps_kernel += 1,
            StampSource::AcrossClockStep => c.stamps_across_step += 1,
            StampSource::Missing => c.stamps_missing += 1,
        }
        c.frames += 1;
        o.frames_since_open += 1;
        if let Some(d) = f.drops {
            let new = d.wrapping_sub(o.last_drops.unwrap_or(0));
            if new > 0 {
                c.kernel_drops += u64::from(new);
                warn!(target: LOG_TARGET, "the kernel dropped {new} frame(s): the socket buffer was full");
            }
            o.last_drops = Some(d);
        }
        if let Some(rec) = recorder
            && let Err(e) = rec.frame(&f)
        {
            record_failed(c, rec, &e);
        }
        decode_frame(dec, &f.as_frame(), t_rx, c, outs);
    }
    Ok(())
}
