//! `gpsdr-gps --record FILE`: every line the receiver sends, as timestamped NMEA
//! (docs/FORMATS.md) on `CLOCK_REALTIME`, the clock `candump -l` stamps with, so a
//! recording sits beside a candump log of the same drive in a drive folder.
//!
//! The file is appended to; each start writes a `# clock=realtime` header (the reader
//! takes any number of them). A line's stamp is its first byte's read time: the
//! monotonic stamp moved onto the realtime clock by the offset between the two at the
//! read that completed it.

use std::fs::{File, OpenOptions};
use std::io::{self, BufWriter};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use gpsdr_decode::nmea_line::trim_eol;
use gpsdr_decode::tnmea::TnmeaWriter;
use gpsdr_ipc_types::clock::monotonic_now;
use gpsdr_units::time::MonoTime;

/// `CLOCK_REALTIME` now, ns since the Unix epoch.
pub fn realtime_now_ns() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| i64::try_from(d.as_nanos()).unwrap_or(i64::MAX))
        .unwrap_or(0)
}

/// A timestamped-NMEA recording.
pub struct NmeaRecorder {
    path: PathBuf,
    out: TnmeaWriter<BufWriter<File>>,
    /// Realtime minus monotonic, at the last read.
    offset_ns: i64,
    last_flush: Instant,
    pub lines: u64,
}

impl NmeaRecorder {
    /// Opens (creates or appends to) `path` and writes the clock header.
    pub fn open(path: &Path) -> io::Result<Self> {
        let f = OpenOptions::new().create(true).append(true).open(path)?;
        let out = TnmeaWriter::new(BufWriter::new(f), "realtime")?;
        let mut r = NmeaRecorder {
            path: path.to_owned(),
            out,
            offset_ns: 0,
            last_flush: Instant::now(),
            lines: 0,
        };
        r.note_clocks();
        Ok(r)
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Takes the realtime - monotonic offset now (call at each read).
    pub fn note_clocks(&mut self) {
        self.offset_ns = realtime_now_ns() - monotonic_now().as_ns();
    }

    /// One line as read (with or without its line end), first byte at `t_first` (monotonic).
    pub fn line(&mut self, raw: &[u8], t_first: MonoTime) -> io::Result<()> {
        let text = String::from_utf8_lossy(trim_eol(raw));
        if text.trim().is_empty() {
            return Ok(());
        }
        self.lines += 1;
        let t = MonoTime::from_ns(t_first.as_ns().saturating_add(self.offset_ns));
        self.out.write_line(t, &text)
    }

    /// Flushes at most once a second (a crash loses at most that much).
    pub fn flush_now_and_then(&mut self) -> io::Result<()> {
        if self.last_flush.elapsed() >= Duration::from_secs(1) {
            self.flush()?;
        }
        Ok(())
    }

    pub fn flush(&mut self) -> io::Result<()> {
        self.last_flush = Instant::now();
        self.out.flush()
    }
}
