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
pub mod reader;
pub mod record;
pub mod replay;

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::Context;
use gpsdr_ipc_types::bus::SeqCounter;
use gpsdr_ipc_types::services::GPS_FIX;
use gpsdr_ipc_types::{Bus, GpsFixV1, TopicPublisher};
use gpsdr_process::Notifier;
use gpsdr_units::time::MonoTime;
use tracing::info;

pub use config::Config;
pub use reader::{Reader, Stats};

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
    let mut reader = Reader::new(cfg, record, Instant::now())?;
    info!(
        device = %cfg.device.display(),
        baud = %cfg.baud,
        service = GPS_FIX.spec.name,
        "gpsdr-gps started"
    );
    // systemd (Type=notify): the fix service exists now; pings from this loop.
    let mut notifier = Notifier::from_env().context("$NOTIFY_SOCKET")?;
    notifier.ready(&format!("reading {}", cfg.device.display()));
    while !stop.load(Ordering::Relaxed) {
        notifier.main_loop_tick();
        let now = Instant::now();
        reader.on_tick(now);
        reader.on_wake(now, &mut publisher);
    }
    Ok(reader.shutdown(&mut publisher))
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
