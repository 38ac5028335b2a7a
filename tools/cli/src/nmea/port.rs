//! Where the sentences go: a serial device, or a pseudo-terminal this process creates
//! with a symlink to its slave side (the "device" other software opens).
//!
//! Writing never blocks the loop for long: a reader that stops reading (or none at all,
//! on a pseudo-terminal) fills the buffer, and then an epoch is dropped and counted, as a
//! receiver's bytes are lost on a serial line nobody reads. What the reader writes back
//! (configuration probes, e.g. gpsd's) is read and dropped.

use std::io::{self, Read, Write};
use std::path::{Path, PathBuf};
use std::time::Duration;

use serialport::{ClearBuffer, SerialPort, TTYPort};

/// Longest wait for room in the output buffer before the epoch is dropped.
const WRITE_TIMEOUT: Duration = Duration::from_millis(20);

/// Opening the output failed.
#[derive(Debug, thiserror::Error)]
pub enum PortOpenError {
    #[error("opening serial device {path}")]
    Device {
        path: PathBuf,
        #[source]
        source: serialport::Error,
    },
    #[error("creating a pseudo-terminal")]
    Pty(#[source] serialport::Error),
    #[error("the slave side of the pseudo-terminal has no name")]
    PtyName,
    #[error("{link} exists and is not a symlink; not replacing it")]
    LinkOccupied { link: PathBuf },
    #[error("linking {link} to {target}")]
    Link {
        link: PathBuf,
        target: String,
        #[source]
        source: io::Error,
    },
}

/// Result of writing one epoch.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WriteOutcome {
    Written,
    /// No room: nobody is reading. The epoch is lost (and, on a pseudo-terminal, what
    /// waited unread is flushed, so a reader that comes later starts on fresh data).
    Dropped,
}

#[derive(Debug)]
enum Kind {
    Device,
    /// The slave stays open here, so a reader that closes and reopens it (gpsd does)
    /// never hangs up the pseudo-terminal.
    Pty {
        slave: TTYPort,
        link: PathBuf,
        target: String,
    },
}

/// The open output.
#[derive(Debug)]
pub struct NmeaPort {
    port: TTYPort,
    kind: Kind,
    scratch: Vec<u8>,
}

impl NmeaPort {
    /// A serial device at `baud` (8N1, no flow control).
    pub fn device(path: &Path, baud: u32) -> Result<NmeaPort, PortOpenError> {
        let port = serialport::new(path.to_string_lossy(), baud)
            .timeout(WRITE_TIMEOUT)
            .open_native()
            .map_err(|source| PortOpenError::Device {
                path: path.to_owned(),
                source,
            })?;
        Ok(NmeaPort {
            port,
            kind: Kind::Device,
            scratch: Vec::new(),
        })
    }

    /// A new pseudo-terminal (raw mode), with `link` a symlink to its slave. A symlink
    /// already at `link` (left by a process that was killed) is replaced; anything else is
    /// an error.
    pub fn pty(link: &Path) -> Result<NmeaPort, PortOpenError> {
        let (mut master, slave) = TTYPort::pair().map_err(PortOpenError::Pty)?;
        master
            .set_timeout(WRITE_TIMEOUT)
            .map_err(PortOpenError::Pty)?;
        let target = slave.name().ok_or(PortOpenError::PtyName)?;
        let link_err = |source| PortOpenError::Link {
            link: link.to_owned(),
            target: target.clone(),
            source,
        };
        match std::fs::symlink_metadata(link) {
            Ok(m) if m.file_type().is_symlink() => std::fs::remove_file(link).map_err(link_err)?,
            Ok(_) => {
                return Err(PortOpenError::LinkOccupied {
                    link: link.to_owned(),
                });
            }
            Err(_) => {}
        }
        std::os::unix::fs::symlink(&target, link).map_err(link_err)?;
        Ok(NmeaPort {
            port: master,
            kind: Kind::Pty {
                slave,
                link: link.to_owned(),
                target,
            },
            scratch: Vec::new(),
        })
    }

    /// Lets group `gid` read the pseudo-terminal's slave (mode 0640, group `gid`); others
    /// keep no access. Only for a pseudo-terminal.
    pub fn share_with_group(&self, gid: u32) -> io::Result<()> {
        let Kind::Pty { target, .. } = &self.kind else {
            return Err(io::Error::other("--pty-group needs --pty"));
        };
        std::os::unix::fs::chown(target, None, Some(gid))?;
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(target, std::fs::Permissions::from_mode(0o640))
    }

    /// What a reader opens: the device, or the pseudo-terminal's slave (`/dev/pts/N`).
    pub fn describe(&self) -> String {
        match &self.kind {
            Kind::Device => self.port.name().unwrap_or_default(),
            Kind::Pty { link, target, .. } => format!("{} -> {target}", link.display()),
        }
    }

    /// Writes one epoch's bytes whole, or drops it (see [`WriteOutcome`]).
    pub fn write_epoch(&mut self, bytes: &[u8]) -> io::Result<WriteOutcome> {
        match self.port.write_all(bytes) {
            Ok(()) => Ok(WriteOutcome::Written),
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::TimedOut | io::ErrorKind::WouldBlock
                ) =>
            {
                if let Kind::Pty { slave, .. } = &self.kind {
                    // Unread bytes are stale: flush them (a partial sentence included).
                    slave.clear(ClearBuffer::Input).map_err(io::Error::from)?;
                }
                Ok(WriteOutcome::Dropped)
            }
            Err(e) => Err(e),
        }
    }

    /// Reads and drops what the reader sent; returns the byte count.
    pub fn drain_input(&mut self) -> io::Result<usize> {
        let waiting = self.port.bytes_to_read().map_err(io::Error::from)? as usize;
        if waiting == 0 {
            return Ok(0);
        }
        self.scratch.resize(waiting, 0);
        match self.port.read(&mut self.scratch) {
            Ok(n) => Ok(n),
            Err(e) if e.kind() == io::ErrorKind::TimedOut => Ok(0),
            Err(e) => Err(e),
        }
    }
}

impl Drop for NmeaPort {
    fn drop(&mut self) {
        if let Kind::Pty { link, target, .. } = &self.kind {
            // Only our own link: another process may have replaced it since.
            if std::fs::read_link(link).is_ok_and(|t| t == Path::new(target)) {
                let _ = std::fs::remove_file(link);
            }
        }
    }
}

/// A group's id from its name (/etc/group) or a number.
pub fn group_id(group: &str) -> io::Result<u32> {
    if let Ok(n) = group.parse::<u32>() {
        return Ok(n);
    }
    let text = std::fs::read_to_string("/etc/group")?;
    text.lines()
        .filter_map(|l| {
            let mut f = l.split(':');
            let name = f.next()?;
            let gid = f.nth(1)?.parse::<u32>().ok()?;
            (name == group).then_some(gid)
        })
        .next()
        .ok_or_else(|| {
            io::Error::new(
                io::ErrorKind::NotFound,
                format!("no group {group:?} in /etc/group"),
            )
        })
}
