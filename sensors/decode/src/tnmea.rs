//! Timestamped NMEA (`gps.tnmea`): `(secs.frac) $GPGGA,...` lines, plus a
//! `# clock=NAME` header naming the clock of the prefixes (the same clock as a
//! candump recorded beside it: `realtime`, or a dataset's own such as `boot`).
//! Plain NMEA (no prefixes) reads too; its lines carry no receive time.

use std::io::{self, BufRead, Write};

use gpsdr_units::time::MonoTime;
use thiserror::Error;

/// One line of a (timestamped) NMEA log.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TnmeaLine {
    /// The receive-time prefix, `None` for plain NMEA.
    pub t: Option<MonoTime>,
    /// The sentence, without prefix or line end.
    pub sentence: String,
}

#[derive(Debug, Error)]
pub enum TnmeaReadError {
    #[error("reading the log: {0}")]
    Io(#[from] io::Error),
}

/// Reads lines; `# clock=` is remembered, other comments and blank lines skipped.
pub struct TnmeaReader<R> {
    inner: R,
    buf: Vec<u8>,
    clock: Option<String>,
    /// Lines with a malformed `(...)` prefix, skipped.
    pub bad_prefixes: u64,
}

impl<R: BufRead> TnmeaReader<R> {
    pub fn new(inner: R) -> Self {
        TnmeaReader {
            inner,
            buf: Vec::new(),
            clock: None,
            bad_prefixes: 0,
        }
    }

    /// The `# clock=` header's value, once read.
    pub fn clock(&self) -> Option<&str> {
        self.clock.as_deref()
    }

    pub fn read_line(&mut self) -> Result<Option<TnmeaLine>, TnmeaReadError> {
        loop {
            self.buf.clear();
            if self.inner.read_until(b'\n', &mut self.buf)? == 0 {
                return Ok(None);
            }
            let line = crate::nmea_line::trim_eol(&self.buf);
            let text = String::from_utf8_lossy(line);
            let text = text.trim_start();
            if let Some(c) = text.strip_prefix('#') {
                if let Some(v) = c.trim().strip_prefix("clock=") {
                    self.clock = Some(v.trim().to_owned());
                }
                continue;
            }
            if text.is_empty() {
                continue;
            }
            if let Some(rest) = text.strip_prefix('(') {
                let Some((stamp, sentence)) = rest.split_once(')') else {
                    self.bad_prefixes += 1;
                    continue;
                };
                let Some(t) = parse_stamp(stamp) else {
                    self.bad_prefixes += 1;
                    continue;
                };
                return Ok(Some(TnmeaLine {
                    t: Some(t),
                    sentence: sentence.trim_start().to_owned(),
                }));
            }
            return Ok(Some(TnmeaLine {
                t: None,
                sentence: text.to_owned(),
            }));
        }
    }
}

fn parse_stamp(s: &str) -> Option<MonoTime> {
    let line = format!("({s}) x 000#");
    crate::candump::parse_line(line.as_bytes())
        .ok()
        .flatten()
        .map(|r| r.t)
}

/// Writes `# clock=` once, then `(secs.micros) sentence` lines.
pub struct TnmeaWriter<W> {
    inner: W,
}

impl<W: Write> TnmeaWriter<W> {
    pub fn new(mut inner: W, clock: &str) -> io::Result<Self> {
        writeln!(inner, "# clock={clock}")?;
        Ok(TnmeaWriter { inner })
    }

    pub fn write_line(&mut self, t: MonoTime, sentence: &str) -> io::Result<()> {
        let us = t.as_ns().div_euclid(1000);
        writeln!(
            self.inner,
            "({}.{:06}) {sentence}",
            us.div_euclid(1_000_000),
            us.rem_euclid(1_000_000)
        )
    }

    pub fn flush(&mut self) -> io::Result<()> {
        self.inner.flush()
    }

    pub fn into_inner(self) -> W {
        self.inner
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Found by fuzzing (tests/fuzz, target tnmea): a prefix with twelve digits of
    /// seconds overflowed the stamp's nanoseconds; it is a bad prefix, skipped.
    #[test]
    fn fuzz_prefix_seconds_overflowing_i64_nanoseconds_is_a_bad_prefix() {
        let input = "(999999999999.5) $GPGGA,1*00\n(1.5) $GPGGA,2*00\n";
        let mut r = TnmeaReader::new(input.as_bytes());
        let l = r.read_line().unwrap().unwrap();
        assert_eq!(l.t, Some(MonoTime::from_ns(1_500_000_000)));
        assert_eq!(r.bad_prefixes, 1);
    }

    #[test]
    fn round_trip_with_clock_header_and_plain_lines() {
        let mut w = TnmeaWriter::new(Vec::new(), "boot").unwrap();
        let gga = "$GPGGA,123519.00,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*5D";
        w.write_line(MonoTime::from_ns(46_408_654_976_000), gga)
            .unwrap();
        let text = String::from_utf8(w.into_inner()).unwrap();
        assert_eq!(text, format!("# clock=boot\n(46408.654976) {gga}\n"));
        let input = format!("{text}\n{gga}\r\n(x) bad\n");
        let mut r = TnmeaReader::new(input.as_bytes());
        let l = r.read_line().unwrap().unwrap();
        assert_eq!(r.clock(), Some("boot"));
        assert_eq!(l.t, Some(MonoTime::from_ns(46_408_654_976_000)));
        assert_eq!(l.sentence, gga);
        let plain = r.read_line().unwrap().unwrap();
        assert_eq!((plain.t, plain.sentence.as_str()), (None, gga));
        assert!(r.read_line().unwrap().is_none());
        assert_eq!(r.bad_prefixes, 1);
    }
}
