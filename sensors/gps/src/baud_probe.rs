//! `baud = "auto"`: which rate the receiver talks at.
//!
//! The rates of [`crate::config::AUTO_BAUDS`] are tried in turn (the last one found
//! first, on a reopen), each for the configured probe time; a rate is kept once
//! [`PROBE_VALID_LINES`] lines with a correct NMEA checksum have come at it. A wrong
//! rate gives garbage: bytes that never make a checksummed line. Every probed byte and
//! line is counted; the probed lines themselves are not used (the stream starts once
//! the rate is known).

use std::time::{Duration, Instant};

use gpsdr_decode::nmea_line::parse_line;
use gpsdr_units::time::MonoTime;

use crate::LineSplitter;
use crate::config::{AUTO_BAUDS, PROBE_VALID_LINES};

/// What probing counted (over all probes since start).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ProbeCounts {
    pub bytes: u64,
    /// Checksummed lines seen while probing.
    pub valid_lines: u64,
    /// Lines (or 256-byte runs without a line end) that were not: the garbage.
    pub rejected_lines: u64,
    /// Rate changes.
    pub switches: u64,
}

/// One probe of the rates; see the module docs.
#[derive(Debug)]
pub struct BaudProbe {
    order: Vec<u32>,
    idx: usize,
    probe: Duration,
    deadline: Instant,
    valid: u32,
    splitter: LineSplitter,
}

impl BaudProbe {
    /// Starts at `first` (the rate found last time) if it is one of the rates.
    pub fn new(first: Option<u32>, probe: Duration, now: Instant) -> Self {
        let start = first
            .and_then(|f| AUTO_BAUDS.iter().position(|&b| b == f))
            .unwrap_or(0);
        BaudProbe {
            order: AUTO_BAUDS
                .iter()
                .cycle()
                .skip(start)
                .take(AUTO_BAUDS.len())
                .copied()
                .collect(),
            idx: 0,
            probe,
            deadline: now + probe,
            valid: 0,
            splitter: LineSplitter::default(),
        }
    }

    /// The rate being listened to.
    pub fn rate(&self) -> u32 {
        self.order[self.idx]
    }

    /// Bytes read at the current rate; true once it is the receiver's.
    pub fn push(&mut self, bytes: &[u8], counts: &mut ProbeCounts) -> bool {
        counts.bytes += bytes.len() as u64;
        let mut valid = self.valid;
        self.splitter.push(bytes, MonoTime::ZERO, |line, _| {
            let text = gpsdr_decode::nmea_line::trim_eol(line);
            if text.is_empty() {
                return;
            }
            if parse_line(line).is_ok() {
                counts.valid_lines += 1;
                valid += 1;
            } else {
                counts.rejected_lines += 1;
            }
        });
        self.valid = valid;
        self.valid >= PROBE_VALID_LINES
    }

    /// The next rate to try, when the current one's time is up.
    pub fn poll(&mut self, now: Instant, counts: &mut ProbeCounts) -> Option<u32> {
        if now < self.deadline {
            return None;
        }
        self.idx = (self.idx + 1) % self.order.len();
        self.deadline = now + self.probe;
        self.valid = 0;
        self.splitter.reset();
        counts.switches += 1;
        Some(self.rate())
    }

    /// Whether every rate was tried since the last wrap (for a warning).
    pub fn wrapped(&self) -> bool {
        self.idx == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use gpsdr_decode::nmea_line::with_checksum;

    #[test]
    fn garbage_is_counted_and_the_rate_with_checksummed_lines_is_kept() {
        let t = Instant::now();
        let probe = Duration::from_millis(500);
        let mut c = ProbeCounts::default();
        let mut p = BaudProbe::new(None, probe, t);
        assert_eq!(p.rate(), 4800);
        // A wrong rate: bytes without line structure, and a line that fails its checksum.
        assert!(!p.push(&[0xF0, 0x0F, 0x80, b'\n'], &mut c));
        assert!(!p.push(&[0x55; 300], &mut c));
        assert!(!p.push(b"$GPGGA,1*00\r\n", &mut c));
        assert_eq!(p.poll(t + probe / 2, &mut c), None);
        assert_eq!(p.poll(t + probe, &mut c), Some(9600));
        assert_eq!(p.poll(t + probe * 2, &mut c), Some(38400));
        let gga = with_checksum("GPGGA,123519.00,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,");
        assert!(
            !p.push(format!("{gga}\r\n").as_bytes(), &mut c),
            "one line is not enough"
        );
        assert!(p.push(format!("{gga}\r\n").as_bytes(), &mut c));
        assert_eq!(p.rate(), 38400);
        assert_eq!(
            c,
            ProbeCounts {
                bytes: 4 + 300 + 13 + 2 * (gga.len() as u64 + 2),
                valid_lines: 2,
                // The 300 bytes are one cut 256-byte run; the rest is left partial.
                rejected_lines: 3,
                switches: 2,
            }
        );
        // A reopen starts at the rate found, and wraps through the others.
        let mut q = BaudProbe::new(Some(38400), probe, t);
        let rates: Vec<u32> = (1..=4)
            .map(|k| q.poll(t + probe * k, &mut c).unwrap())
            .collect();
        assert_eq!(rates, [115200, 4800, 9600, 38400]);
        assert!(q.wrapped());
    }
}
