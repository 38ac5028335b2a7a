//! Telling a running gpsd to read the pseudo-terminal, through its control socket.
//!
//! gpsd given `--pty`'s link on its command line reads the pseudo-terminal of that
//! moment; a restarted `gpsdr nmea-out` (systemd's Restart=, a crash) makes a new one,
//! and gpsd, which dropped the old one at its hangup, never looks again: the soak saw no
//! report from gpsd after a restart (docs/RELIABILITY.md). gpsd's control socket (`gpsd
//! -F SOCKET`, the one udev's hotplug uses through gpsdctl) takes `-PATH` (forget a
//! device) and `+PATH` (read it); each is answered `OK` or `ERROR`.

use std::io::{BufRead, BufReader, Write};
use std::os::unix::net::UnixStream;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// How long a gpsd that is not there yet (starting after nmea-out) is asked again.
const RETRY_FOR: Duration = Duration::from_secs(30);

/// [`reattach`] in a thread of its own, asking again every half second while it fails
/// (gpsd not started yet), for [`RETRY_FOR`]; the outcome on stderr.
pub fn reattach_in_background(socket: PathBuf, link: PathBuf) {
    std::thread::spawn(move || {
        let end = Instant::now() + RETRY_FOR;
        loop {
            match reattach(&socket, &link) {
                Ok(answer) => {
                    eprintln!(
                        "gpsdr nmea-out: gpsd told to read {}: {answer}",
                        link.display()
                    );
                    return;
                }
                Err(e) if Instant::now() >= end => {
                    eprintln!(
                        "gpsdr nmea-out: warning: could not tell gpsd to read {}: {e}",
                        link.display()
                    );
                    return;
                }
                Err(_) => std::thread::sleep(Duration::from_millis(500)),
            }
        }
    });
}

/// `-LINK` then `+LINK` on gpsd's control socket: gpsd reads LINK afresh. The answer to
/// `+`, or why there was none.
fn reattach(socket: &Path, link: &Path) -> Result<String, String> {
    let s = UnixStream::connect(socket).map_err(|e| format!("{}: {e}", socket.display()))?;
    s.set_read_timeout(Some(Duration::from_secs(2)))
        .map_err(|e| e.to_string())?;
    let mut r = BufReader::new(s.try_clone().map_err(|e| e.to_string())?);
    let mut ask = |cmd: char| -> Result<String, String> {
        (&s).write_all(format!("{cmd}{}\r\n", link.display()).as_bytes())
            .map_err(|e| format!("{}: {e}", socket.display()))?;
        let mut line = String::new();
        r.read_line(&mut line)
            .map_err(|e| format!("{}: no answer ({e})", socket.display()))?;
        Ok(line.trim().to_owned())
    };
    // A device gpsd does not know answers ERROR to `-`: that is fine.
    ask('-')?;
    ask('+')
}
