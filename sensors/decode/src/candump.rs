//! candump `-l` log text: `(secs.micros) canN ID#DATA`, reader and writer.
//!
//! The reader allocates nothing per record (socketcan's `dump::Reader` allocates a
//! `String` per line and rejects comments and blank lines). It accepts:
//! - `#` comments and blank lines (skipped, counted);
//! - 3-digit standard and 8-digit extended ids, `ID#DATA` with 0 to 8 bytes,
//!   `ID#R` remote frames, `ID##fDATA` CAN FD (up to 64 bytes);
//! - a fraction of 1 to 9 digits, and an optional trailing direction (`R`/`T`).
//!
//! Stamps are kept in integer nanoseconds: `(46408.584930)` is exactly 46408584930000 ns.

use std::io::{self, BufRead, BufReader, Read, Seek, SeekFrom, Write};

use gpsdr_units::time::MonoTime;
use thiserror::Error;

/// An interface name as written in a log (`can0`, `vcan1`), at most 15 bytes.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct Iface {
    bytes: [u8; 15],
    len: u8,
}

impl Iface {
    pub fn new(name: &str) -> Option<Self> {
        let b = name.as_bytes();
        if b.is_empty() || b.len() > 15 || !b.iter().all(|c| c.is_ascii_graphic()) {
            return None;
        }
        let mut bytes = [0u8; 15];
        bytes[..b.len()].copy_from_slice(b);
        Some(Iface {
            bytes,
            len: b.len() as u8,
        })
    }

    pub fn as_str(&self) -> &str {
        // Built from ASCII only.
        core::str::from_utf8(&self.bytes[..usize::from(self.len)]).unwrap_or("")
    }
}

impl core::fmt::Debug for Iface {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{:?}", self.as_str())
    }
}

/// One CAN frame as logged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CanRecord {
    /// The log's stamp, on whatever clock the log was recorded with.
    pub t: MonoTime,
    pub iface: Iface,
    /// 11- or 29-bit identifier, without flags.
    pub id: u32,
    pub extended: bool,
    pub remote: bool,
    pub fd: bool,
    len: u8,
    data: [u8; 64],
}

impl CanRecord {
    /// A classic data frame; `None` if `data` is longer than 8 bytes or the id does
    /// not fit (11 bits standard, 29 extended).
    pub fn new(t: MonoTime, iface: Iface, id: u32, extended: bool, data: &[u8]) -> Option<Self> {
        let max_id = if extended { 0x1FFF_FFFF } else { 0x7FF };
        if data.len() > 8 || id > max_id {
            return None;
        }
        let mut d = [0u8; 64];
        d[..data.len()].copy_from_slice(data);
        Some(CanRecord {
            t,
            iface,
            id,
            extended,
            remote: false,
            fd: false,
            len: data.len() as u8,
            data: d,
        })
    }

    pub fn data(&self) -> &[u8] {
        &self.data[..usize::from(self.len)]
    }
}

/// Why one candump line was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Error)]
pub enum CandumpLineError {
    #[error("no '(secs.frac)' timestamp")]
    Timestamp,
    #[error("no interface name")]
    Iface,
    #[error("bad CAN id")]
    Id,
    #[error("bad frame data")]
    Data,
    #[error("line is not valid UTF-8")]
    Encoding,
}

/// Reading a candump log.
#[derive(Debug, Error)]
pub enum CandumpReadError {
    #[error("reading the log: {0}")]
    Io(#[from] io::Error),
}

/// Counts of what the reader skipped.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CandumpCounts {
    pub records: u64,
    pub comments: u64,
    pub rejected: u64,
}

/// Parse one line (no trailing newline required). `Ok(None)` for comments and blanks.
pub fn parse_line(line: &[u8]) -> Result<Option<CanRecord>, CandumpLineError> {
    let line = crate::nmea_line::trim_eol(line);
    let line = trim_start(line);
    if line.is_empty() || line[0] == b'#' {
        return Ok(None);
    }
    let rest = line.strip_prefix(b"(").ok_or(CandumpLineError::Timestamp)?;
    let close = rest
        .iter()
        .position(|b| *b == b')')
        .ok_or(CandumpLineError::Timestamp)?;
    let t = parse_stamp(&rest[..close]).ok_or(CandumpLineError::Timestamp)?;
    let rest = trim_start(&rest[close + 1..]);
    let sp = rest
        .iter()
        .position(|b| *b == b' ')
        .ok_or(CandumpLineError::Iface)?;
    let iface = core::str::from_utf8(&rest[..sp]).map_err(|_| CandumpLineError::Encoding)?;
    let iface = Iface::new(iface).ok_or(CandumpLineError::Iface)?;
    let rest = trim_start(&rest[sp..]);
    let frame_end = rest.iter().position(|b| *b == b' ').unwrap_or(rest.len());
    let (frame, tail) = rest.split_at(frame_end);
    let tail = trim_start(tail);
    if !(tail.is_empty() || tail == b"R" || tail == b"T") {
        return Err(CandumpLineError::Data);
    }
    let hash = frame
        .iter()
        .position(|b| *b == b'#')
        .ok_or(CandumpLineError::Id)?;
    let (id_hex, body) = (&frame[..hash], &frame[hash + 1..]);
    let extended = match id_hex.len() {
        3 => false,
        8 => true,
        _ => return Err(CandumpLineError::Id),
    };
    let id = parse_hex(id_hex).ok_or(CandumpLineError::Id)?;
    if (!extended && id > 0x7FF) || id > 0x1FFF_FFFF {
        return Err(CandumpLineError::Id);
    }
    let mut rec = CanRecord {
        t,
        iface,
        id,
        extended,
        remote: false,
        fd: false,
        len: 0,
        data: [0; 64],
    };
    let (hex, max) = match body {
        [b'R', ..] => {
            rec.remote = true;
            return Ok(Some(rec));
        }
        [b'#', _flags, hex @ ..] => {
            rec.fd = true;
            (hex, 64)
        }
        hex => (hex, 8),
    };
    if hex.len() % 2 != 0 || hex.len() / 2 > max {
        return Err(CandumpLineError::Data);
    }
    for (i, pair) in hex.chunks_exact(2).enumerate() {
        rec.data[i] = (nibble(pair[0]).ok_or(CandumpLineError::Data)? << 4)
            | nibble(pair[1]).ok_or(CandumpLineError::Data)?;
    }
    rec.len = (hex.len() / 2) as u8;
    Ok(Some(rec))
}

fn trim_start(mut b: &[u8]) -> &[u8] {
    while let [b' ' | b'\t', rest @ ..] = b {
        b = rest;
    }
    b
}

fn nibble(c: u8) -> Option<u8> {
    match c {
        b'0'..=b'9' => Some(c - b'0'),
        b'a'..=b'f' => Some(c - b'a' + 10),
        b'A'..=b'F' => Some(c - b'A' + 10),
        _ => None,
    }
}

fn parse_hex(h: &[u8]) -> Option<u32> {
    h.iter()
        .try_fold(0u32, |a, c| Some((a << 4) | u32::from(nibble(*c)?)))
}

fn parse_stamp(s: &[u8]) -> Option<MonoTime> {
    let dot = s.iter().position(|b| *b == b'.')?;
    let (secs, frac) = (&s[..dot], &s[dot + 1..]);
    if secs.is_empty() || frac.is_empty() || frac.len() > 9 || secs.len() > 12 {
        return None;
    }
    let digits = |d: &[u8]| {
        d.iter().try_fold(0i64, |a, c| {
            c.is_ascii_digit().then(|| a * 10 + i64::from(c - b'0'))
        })
    };
    let mut frac_ns = digits(frac)?;
    for _ in frac.len()..9 {
        frac_ns *= 10;
    }
    // Twelve digits of seconds fit an i64 but their nanoseconds may not (i64 holds
    // 292 years of them): such a stamp is rejected, not overflowed.
    let ns = digits(secs)?
        .checked_mul(1_000_000_000)?
        .checked_add(frac_ns)?;
    Some(MonoTime::from_ns(ns))
}

/// The byte offset of a line start in a candump log (stamps in order) at most a few
/// kilobytes before the first record stamped at or after `t`: a binary search over the file's
/// bytes, reading a few lines at each probe, so that a replay joining a long drive
/// mid-way starts at once instead of reading hours of log. Bad lines near a probe are
/// passed over; 0 when the log starts at or after `t`.
pub fn offset_at_or_after<F: Read + Seek>(f: &mut F, t: MonoTime) -> io::Result<u64> {
    let len = f.seek(SeekFrom::End(0))?;
    // The first line start at or after `pos`, and the stamp of the first record from
    // there (None: no record before the end).
    let mut probe = |pos: u64| -> io::Result<(u64, Option<MonoTime>)> {
        f.seek(SeekFrom::Start(pos))?;
        let mut r = BufReader::with_capacity(4096, &mut *f);
        let mut line = Vec::with_capacity(128);
        let mut at = pos;
        if pos > 0 {
            at += r.read_until(b'\n', &mut line)? as u64; // the rest of a cut line
        }
        let start = at;
        for _ in 0..64 {
            line.clear();
            let n = r.read_until(b'\n', &mut line)?;
            if n == 0 {
                break;
            }
            if let Ok(Some(rec)) = parse_line(&line) {
                return Ok((start, Some(rec.t)));
            }
        }
        Ok((start, None))
    };
    let (mut lo, mut hi) = (0u64, len);
    while hi - lo > 4096 {
        let mid = lo + (hi - lo) / 2;
        match probe(mid)? {
            (_, Some(s)) if s < t => lo = mid,
            _ => hi = mid,
        }
    }
    Ok(if lo == 0 { 0 } else { probe(lo)?.0 })
}

/// Reads records from any `BufRead`, skipping comments and counting rejects.
pub struct CandumpReader<R> {
    inner: R,
    buf: Vec<u8>,
    counts: CandumpCounts,
    clock: Option<String>,
}

impl<R: BufRead> CandumpReader<R> {
    pub fn new(inner: R) -> Self {
        CandumpReader {
            inner,
            buf: Vec::with_capacity(128),
            counts: CandumpCounts::default(),
            clock: None,
        }
    }

    pub fn counts(&self) -> CandumpCounts {
        self.counts
    }

    /// The `# clock=NAME` comment's value, once read (the clock of the stamps).
    pub fn clock(&self) -> Option<&str> {
        self.clock.as_deref()
    }

    fn note_clock(&mut self) {
        let text = String::from_utf8_lossy(&self.buf);
        if let Some(c) = text.trim().strip_prefix('#')
            && let Some(v) = c.trim().strip_prefix("clock=")
        {
            self.clock = Some(v.trim().to_owned());
        }
    }

    /// The next good record, `Ok(None)` at end of input. Bad lines are counted and skipped.
    pub fn read_record(&mut self) -> Result<Option<CanRecord>, CandumpReadError> {
        loop {
            self.buf.clear();
            if self.inner.read_until(b'\n', &mut self.buf)? == 0 {
                return Ok(None);
            }
            match parse_line(&self.buf) {
                Ok(Some(r)) => {
                    self.counts.records += 1;
                    return Ok(Some(r));
                }
                Ok(None) => {
                    self.counts.comments += 1;
                    self.note_clock();
                }
                Err(_) => self.counts.rejected += 1,
            }
        }
    }
}

impl<R: BufRead> Iterator for CandumpReader<R> {
    type Item = Result<CanRecord, CandumpReadError>;
    fn next(&mut self) -> Option<Self::Item> {
        self.read_record().transpose()
    }
}

/// Writes records as candump `-l` lines, microsecond stamps (as candump does).
pub struct CandumpWriter<W> {
    inner: W,
}

impl<W: Write> CandumpWriter<W> {
    pub fn new(inner: W) -> Self {
        CandumpWriter { inner }
    }

    /// A `# ...` comment line (e.g. `# clock=realtime`).
    pub fn write_comment(&mut self, text: &str) -> io::Result<()> {
        writeln!(self.inner, "# {text}")
    }

    pub fn write_record(&mut self, r: &CanRecord) -> io::Result<()> {
        let ns = r.t.as_ns();
        let us = ns.div_euclid(1000);
        write!(
            self.inner,
            "({}.{:06}) {} ",
            us.div_euclid(1_000_000),
            us.rem_euclid(1_000_000),
            r.iface.as_str()
        )?;
        if r.extended {
            write!(self.inner, "{:08X}#", r.id)?;
        } else {
            write!(self.inner, "{:03X}#", r.id)?;
        }
        if r.remote {
            self.inner.write_all(b"R")?;
        } else {
            if r.fd {
                self.inner.write_all(b"#0")?;
            }
            for b in r.data() {
                write!(self.inner, "{b:02X}")?;
            }
        }
        self.inner.write_all(b"\n")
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

    /// Found by fuzzing (tests/fuzz, targets candump, tnmea and drive_inputs): twelve
    /// digits of seconds overflowed the stamp's i64 nanoseconds (a panic in debug builds,
    /// a wrapped time in release).
    #[test]
    fn fuzz_stamp_seconds_overflowing_i64_nanoseconds_are_rejected() {
        assert_eq!(
            parse_line(b"(999999999999.000000) can0 123#00"),
            Err(CandumpLineError::Timestamp)
        );
        assert_eq!(
            parse_line(b"(9223372036.854775808) can0 123#00"),
            Err(CandumpLineError::Timestamp)
        );
        let last = parse_line(b"(9223372036.854775807) can0 123#00")
            .unwrap()
            .unwrap();
        assert_eq!(last.t.as_ns(), i64::MAX);
        let mut r = CandumpReader::new(
            &b"(468767000000.5) can0 123#00
(1.5) can0 123#01
"[..],
        );
        assert_eq!(r.read_record().unwrap().unwrap().data(), [1]);
        assert_eq!(r.counts().rejected, 1);
    }

    #[test]
    fn parses_the_rav4_line_shape_exactly() {
        let r = parse_line(b"(46408.584930) can0 260#08FFFB0000001884\n")
            .unwrap()
            .unwrap();
        assert_eq!(r.t.as_ns(), 46_408_584_930_000);
        assert_eq!(r.iface.as_str(), "can0");
        assert_eq!(r.id, 0x260);
        assert!(!r.extended);
        assert_eq!(r.data(), &[0x08, 0xFF, 0xFB, 0, 0, 0, 0x18, 0x84]);
    }

    #[test]
    fn accepts_extended_remote_fd_direction_and_comments() {
        let e = parse_line(b"(1.000001) can1 18FEF100#0102")
            .unwrap()
            .unwrap();
        assert!(e.extended && e.id == 0x18FE_F100 && e.data() == [1, 2]);
        let r = parse_line(b"(1.5) vcan0 123#R").unwrap().unwrap();
        assert!(r.remote && r.t.as_ns() == 1_500_000_000);
        let fd = parse_line(b"(1.000000) can0 120##500112233445566778899AABB")
            .unwrap()
            .unwrap();
        assert!(fd.fd && fd.data().len() == 12);
        let x = parse_line(b"(1.000000) can0 044#2A366C2BBA R")
            .unwrap()
            .unwrap();
        assert_eq!(x.data().len(), 5);
        assert_eq!(parse_line(b"# clock=boot"), Ok(None));
        assert_eq!(parse_line(b"   "), Ok(None));
    }

    #[test]
    fn rejects_bad_lines_by_kind() {
        assert_eq!(
            parse_line(b"46408.5 can0 260#08"),
            Err(CandumpLineError::Timestamp)
        );
        assert_eq!(parse_line(b"(1.0) can0 800#01"), Err(CandumpLineError::Id));
        assert_eq!(parse_line(b"(1.0) can0 44#01"), Err(CandumpLineError::Id));
        assert_eq!(
            parse_line(b"(1.0) can0 123#ABC"),
            Err(CandumpLineError::Data)
        );
        assert_eq!(
            parse_line(b"(1.0) can0 123#010203040506070809"),
            Err(CandumpLineError::Data)
        );
        assert_eq!(
            parse_line(b"(1.0) can0 123#0G"),
            Err(CandumpLineError::Data)
        );
    }

    #[test]
    fn writer_round_trips_through_the_reader() {
        let text = "# clock=boot\n(46408.584930) can0 260#08FFFB0000001884\n(1.000001) can1 18FEF100#0102\n(2.000000) vcan0 123#R\n(3.000000) can0 7FF#\n";
        let mut rd = CandumpReader::new(text.as_bytes());
        let mut w = CandumpWriter::new(Vec::new());
        w.write_comment("clock=boot").unwrap();
        while let Some(r) = rd.read_record().unwrap() {
            w.write_record(&r).unwrap();
        }
        assert_eq!(String::from_utf8(w.into_inner()).unwrap(), text);
        assert_eq!(
            rd.counts(),
            CandumpCounts {
                records: 4,
                comments: 1,
                rejected: 0
            }
        );
    }

    #[test]
    fn a_long_log_is_entered_just_before_a_stamp() {
        let mut text = String::from("# clock=drive\n");
        for i in 0..20_000 {
            if i == 7_000 {
                text.push_str("garbled line\n");
            }
            text.push_str(&format!("({:.6}) can0 220#00112233\n", i as f64 * 0.01));
        }
        let mut f = std::io::Cursor::new(text.into_bytes());
        let at = |f: &mut std::io::Cursor<Vec<u8>>, s: f64| {
            let off = offset_at_or_after(f, MonoTime::from_ns((s * 1e9) as i64)).unwrap();
            f.seek(SeekFrom::Start(off)).unwrap();
            let mut r = CandumpReader::new(BufReader::new(&mut *f));
            r.read_record().unwrap().unwrap().t.as_ns() as f64 * 1e-9
        };
        let first = at(&mut f, 70.0);
        assert!(first <= 70.0 && first > 69.0, "{first}");
        assert_eq!(at(&mut f, -5.0), 0.0, "before the log: its start");
        let last = at(&mut f, 1e6);
        assert!(last > 198.0, "after the log: its last lines ({last})");
    }
}
