//! A GPS log (`gps.tnmea` or plain `gps.nmea`) as timed fixes, exactly as a drive folder
//! replays it: [`crate::drive_folder::DriveInputs`] merges these with the CAN samples,
//! and `gpsdr-gps --replay` publishes them.
//!
//! - Timestamped NMEA: each line is pushed at its prefix; a fix is available when its
//!   epoch closed (at the line that ended it, or [`EpochConfig::silence_timeout`] after
//!   its last line, as a live reader's timeout), and its time of validity comes from
//!   [`ValidityClock`] (the UTC -> log-clock mapping learnt online).
//! - Plain NMEA has only UTC: `t_valid = UTC` and `t_receive = t_available = UTC +
//!   latency` (it aligns only with a CAN log on `# clock=realtime`).

use std::collections::VecDeque;
use std::io::BufRead;

use gpsdr_units::time::MonoTime;

use crate::drive_folder::TimedFix;
use crate::gps_epoch::{EpochAssembler, EpochConfig, NmeaCounts};
use crate::gps_time::{ValidityClock, ValidityConfig};
use crate::tnmea::{TnmeaReadError, TnmeaReader};

/// The timed fixes of a GPS log; see the module docs.
pub struct GpsLogFixes<G> {
    reader: TnmeaReader<G>,
    asm: EpochAssembler,
    clock: ValidityClock,
    timeout: gpsdr_units::time::Span,
    next: VecDeque<TimedFix>,
    done: bool,
    last_rx: Option<MonoTime>,
    plain: Option<bool>,
}

impl<G: BufRead> GpsLogFixes<G> {
    pub fn new(log: G, epoch: EpochConfig, validity: ValidityConfig) -> Self {
        GpsLogFixes {
            reader: TnmeaReader::new(log),
            asm: EpochAssembler::new(epoch),
            clock: ValidityClock::new(validity),
            timeout: epoch.silence_timeout,
            next: VecDeque::new(),
            done: false,
            last_rx: None,
            plain: None,
        }
    }

    /// `Some(true)` for plain NMEA (no prefixes), once the first line is read.
    pub fn is_plain(&self) -> Option<bool> {
        self.plain
    }

    /// The log's `# clock=` header, once read.
    pub fn clock(&self) -> Option<&str> {
        self.reader.clock()
    }

    pub fn nmea_counts(&self) -> &NmeaCounts {
        self.asm.counts()
    }

    /// Lines with a malformed `(...)` prefix, skipped.
    pub fn bad_prefixes(&self) -> u64 {
        self.reader.bad_prefixes
    }

    /// The UTC -> log-clock estimator.
    pub fn validity_clock(&self) -> &ValidityClock {
        &self.clock
    }

    /// The next fix's availability time, reading as far as needed.
    pub fn peek_available(&mut self) -> Result<Option<MonoTime>, TnmeaReadError> {
        self.fill()?;
        Ok(self.next.front().map(|f| f.t_available))
    }

    /// The next fix, in availability order.
    pub fn next_fix(&mut self) -> Result<Option<TimedFix>, TnmeaReadError> {
        self.fill()?;
        Ok(self.next.pop_front())
    }

    fn take_fixes(&mut self, t_available: MonoTime) {
        while let Some(mut fix) = self.asm.next_fix() {
            if self.plain == Some(true) {
                let Some(utc) = fix.utc_unix_ns() else {
                    continue;
                };
                let lat = self.clock.config().latency.span().as_ns();
                fix.t_receive = MonoTime::from_ns(utc + lat);
                self.next.push_back(TimedFix {
                    t_valid: Some(MonoTime::from_ns(utc)),
                    t_available: fix.t_receive,
                    fix,
                });
            } else {
                let t_valid = self.clock.stamp(&fix);
                self.next.push_back(TimedFix {
                    fix,
                    t_valid,
                    t_available,
                });
            }
        }
    }

    /// Reads until a fix is ready or the log ends.
    pub fn fill(&mut self) -> Result<(), TnmeaReadError> {
        while self.next.is_empty() && !self.done {
            let Some(line) = self.reader.read_line()? else {
                self.done = true;
                self.asm.finish();
                let t = self.last_rx.map_or(MonoTime::ZERO, |t| t + self.timeout);
                self.take_fixes(t);
                break;
            };
            self.plain.get_or_insert(line.t.is_none());
            // Plain NMEA: epochs close on their last sentence or a time change.
            let t = line.t.unwrap_or(MonoTime::ZERO);
            if let Some(prev) = self.last_rx {
                self.asm.poll(t);
                self.take_fixes((prev + self.timeout).min(t));
            }
            self.asm.push_line(line.sentence.as_bytes(), t);
            self.last_rx = Some(t);
            self.take_fixes(t);
        }
        Ok(())
    }
}
