//! One drive clock for several replays: `--sync FILE`.
//!
//! Each replay paced from its own start runs behind or ahead of the others by the
//! difference of their start-ups times the speed: at 5 times real time, gpsdr-can's
//! slower start (it reads a DBC) put its stream over 1 s of drive time behind
//! gpsdr-gps's in a debug build, and the daemon then had fixes more than the core's
//! one-second hold ahead of the gyro (docs/RELIABILITY.md, issue 30 item 5). A real
//! car's sensors share one time; replays sharing an anchor do too.
//!
//! The anchor says which wall-clock instant (`CLOCK_REALTIME`, the one clock processes
//! share) a log stamp is due at. The first replay to start writes it: its first
//! message's stamp, due [`START_DELAY`] from now, so that a second replay starting up
//! within that time is on schedule from its first message (one starting later skips what
//! is already due). The others, and a replay
//! restarted later, read it: a restarted replay resumes at the drive's current time.

use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

/// How far in the future the first replay puts the drive's start: the others may take
/// this long to start up and still send their first message on time (a debug gpsdr-can
/// reading its DBC on a loaded 2-core machine took over 1 s).
pub const START_DELAY: Duration = Duration::from_secs(3);

/// A log stamp and the wall-clock time it is due at, for one speed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Anchor {
    pub speed: f64,
    /// Nanoseconds since the Unix epoch (`CLOCK_REALTIME`).
    pub wall_unix_ns: i64,
    /// The log stamp due then, on the log's clock.
    pub log_ns: i64,
}

#[derive(Debug, thiserror::Error)]
pub enum AnchorError {
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: io::Error },
    #[error("{path}: not a drive clock (expected `speed wall_unix_ns log_ns`): {text:?}")]
    Format { path: PathBuf, text: String },
    #[error(
        "{path}: the drive clock runs at speed {file}, this replay at {ours}: \
         replays sharing a clock must share the speed (or delete the file for a new drive)"
    )]
    Speed { path: PathBuf, file: f64, ours: f64 },
}

/// `CLOCK_REALTIME` now, nanoseconds since the Unix epoch.
pub fn now_unix_ns() -> i64 {
    let d = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap_or_default();
    i64::try_from(d.as_nanos()).unwrap_or(i64::MAX)
}

impl Anchor {
    /// The anchor in `path`, or (when there is none yet) a new one written there:
    /// `first_log_ns` due [`START_DELAY`] from now. Two replays starting together race
    /// safely: the file appears whole (written aside, then hard-linked) or not at all,
    /// and the loser reads the winner's.
    pub fn join(path: &Path, speed: f64, first_log_ns: i64) -> Result<Anchor, AnchorError> {
        let io = |source| AnchorError::Io {
            path: path.to_owned(),
            source,
        };
        let ours = Anchor {
            speed,
            wall_unix_ns: now_unix_ns().saturating_add(START_DELAY.as_nanos() as i64),
            log_ns: first_log_ns,
        };
        if !path.exists() {
            let tmp = path.with_extension(format!("tmp{}", std::process::id()));
            let mut f = fs::File::create(&tmp).map_err(io)?;
            writeln!(f, "{} {} {}", ours.speed, ours.wall_unix_ns, ours.log_ns).map_err(io)?;
            f.sync_all().map_err(io)?;
            let linked = fs::hard_link(&tmp, path);
            let _ = fs::remove_file(&tmp);
            match linked {
                Ok(()) => return Ok(ours),
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {}
                Err(e) => return Err(io(e)),
            }
        }
        let a = Anchor::read(path)?;
        if a.speed != speed {
            return Err(AnchorError::Speed {
                path: path.to_owned(),
                file: a.speed,
                ours: speed,
            });
        }
        Ok(a)
    }

    /// The anchor stored in `path`.
    pub fn read(path: &Path) -> Result<Anchor, AnchorError> {
        let text = fs::read_to_string(path).map_err(|source| AnchorError::Io {
            path: path.to_owned(),
            source,
        })?;
        let bad = || AnchorError::Format {
            path: path.to_owned(),
            text: text.trim().chars().take(80).collect(),
        };
        let mut w = text.split_whitespace();
        let speed: f64 = w.next().and_then(|s| s.parse().ok()).ok_or_else(bad)?;
        let wall_unix_ns = w.next().and_then(|s| s.parse().ok()).ok_or_else(bad)?;
        let log_ns = w.next().and_then(|s| s.parse().ok()).ok_or_else(bad)?;
        if w.next().is_some() || !(speed.is_finite() && speed > 0.0) {
            return Err(bad());
        }
        Ok(Anchor {
            speed,
            wall_unix_ns,
            log_ns,
        })
    }

    /// The log stamp due now.
    pub fn log_ns_now(&self) -> i64 {
        let ahead = (now_unix_ns() - self.wall_unix_ns) as f64 * self.speed;
        self.log_ns
            .saturating_add(ahead.clamp(i64::MIN as f64, i64::MAX as f64) as i64)
    }

    /// When the log stamp `t_ns` is due (`CLOCK_REALTIME`, ns since the Unix epoch).
    pub fn due_unix_ns(&self, t_ns: i64) -> i64 {
        let due = self.wall_unix_ns as f64 + (t_ns as f64 - self.log_ns as f64) / self.speed;
        due.clamp(i64::MIN as f64, i64::MAX as f64) as i64
    }

    /// How far the wall clock is past the time `t_ns` is due (negative: still ahead).
    pub fn late_by_ns(&self, t_ns: i64) -> i64 {
        now_unix_ns() - self.due_unix_ns(t_ns)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("gpsdr-pace-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        d.join("clock")
    }

    #[test]
    fn the_first_replay_writes_the_anchor_and_the_next_reads_it() {
        let p = tmp("join");
        let a = Anchor::join(&p, 5.0, 1_000).unwrap();
        let b = Anchor::join(&p, 5.0, 9_999_000).unwrap();
        assert_eq!(a, b, "the second joins the first's clock");
        // Its first stamp is due seconds from now: not late yet.
        assert!(a.late_by_ns(1_000) < 0);
        // A stamp 10 s of drive later at speed 5 is due 2 s after that.
        let d = a.late_by_ns(1_000) - a.late_by_ns(10_000_001_000);
        assert!((d - 2_000_000_000).abs() < 1_000_000, "{d}");
        let _ = fs::remove_dir_all(p.parent().unwrap());
    }

    #[test]
    fn a_clock_of_another_speed_or_a_garbled_file_is_an_error() {
        let p = tmp("speed");
        Anchor::join(&p, 5.0, 0).unwrap();
        let e = Anchor::join(&p, 20.0, 0).unwrap_err().to_string();
        assert!(e.contains("speed 5, this replay at 20"), "{e}");
        fs::write(&p, "fast 1 2\n").unwrap();
        let e = Anchor::join(&p, 5.0, 0).unwrap_err().to_string();
        assert!(e.contains("not a drive clock"), "{e}");
        let _ = fs::remove_dir_all(p.parent().unwrap());
    }
}
