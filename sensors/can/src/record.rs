//! `gpsdr-can --record FILE`: the frames read, in candump `-l` format
//! (`(secs.micros) IFACE ID#DATA`), stamped with their kernel receive time on
//! `CLOCK_REALTIME` (what candump writes), so `gpsdr-can --replay`, `canplayer` and a
//! drive folder read it back. Only the frames the kernel filters let through (the
//! mapping's ids) are read and so recorded: record the whole bus with `candump -l`.
//!
//! The file is appended to; each start first writes a `# clock=realtime` comment line
//! (canplayer skips lines that do not start with `(`; gpsdr's reader reads the clock).

use std::fs::{File, OpenOptions};
use std::io::{self, BufWriter};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use gpsdr_decode::candump::{CanRecord, CandumpWriter, Iface};
use gpsdr_units::time::MonoTime;

use crate::realtime_now_ns;
use crate::rx::RxFrame;

/// A candump recording.
pub struct CanRecorder {
    path: PathBuf,
    out: CandumpWriter<BufWriter<File>>,
    iface: Iface,
    last_flush: Instant,
    pub frames: u64,
}

impl CanRecorder {
    /// Opens (creates or appends to) `path`; frames are written as received on `iface`.
    pub fn open(path: &Path, iface: &str) -> io::Result<Self> {
        let iface = Iface::new(iface).ok_or_else(|| {
            io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("{iface:?} is not an interface name"),
            )
        })?;
        let f = OpenOptions::new().create(true).append(true).open(path)?;
        let mut out = CandumpWriter::new(BufWriter::new(f));
        out.write_comment("clock=realtime")?;
        Ok(CanRecorder {
            path: path.to_owned(),
            out,
            iface,
            last_flush: Instant::now(),
            frames: 0,
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// One frame as read (error frames are not written).
    pub fn frame(&mut self, f: &RxFrame) -> io::Result<()> {
        if f.error {
            return Ok(());
        }
        let t = MonoTime::from_ns(f.stamp_realtime_ns.unwrap_or_else(realtime_now_ns));
        let data: &[u8] = if f.remote { &[] } else { f.data() };
        let Some(mut r) = CanRecord::new(t, self.iface, f.id, f.extended, data) else {
            return Ok(());
        };
        r.remote = f.remote;
        self.frames += 1;
        self.out.write_record(&r)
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
