//! The `kernel-gpsdrd` layout's frame source: a drive folder's `can.log` sent as
//! `struct can_frame` datagrams to `gpsdr-can`'s Unix socket (`interface =
//! "unix:PATH"`) at real time from the log's start, each on an absolute deadline, for
//! `for_s` seconds. The kernel stamps each datagram on arrival, as it stamps a frame
//! from a CAN controller, so the pose's receive time is a kernel stamp.

use std::io::BufReader;
use std::os::unix::net::UnixDatagram;
use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use gpsdr_decode::candump::CandumpReader;

use crate::clock::{mono_ns, s_to_ns, sleep_until};

/// A classic frame's 16 bytes: id (with the extended flag), length, padding, data.
fn can_frame(id: u32, extended: bool, data: &[u8]) -> [u8; 16] {
    let mut f = [0u8; 16];
    let id = if extended { id | 0x8000_0000 } else { id };
    f[..4].copy_from_slice(&id.to_ne_bytes());
    let n = data.len().min(8);
    f[4] = n as u8;
    f[8..8 + n].copy_from_slice(&data[..n]);
    f
}

pub fn run(socket: &Path, drive: &Path, for_s: f64) -> Result<()> {
    let log = drive.join("can.log");
    let file = std::fs::File::open(&log).with_context(|| format!("{}", log.display()))?;
    let reader = CandumpReader::new(BufReader::new(file));
    let tx = UnixDatagram::unbound()?;
    // Never wait for the reader: a full receive queue loses the frame, as a bus would.
    tx.set_nonblocking(true)?;
    // gpsdr-can binds the socket when it opens its "interface".
    let t_wait = Instant::now();
    while !socket.exists() {
        if t_wait.elapsed() > Duration::from_secs(20) {
            bail!("{} did not appear within 20 s", socket.display());
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let start = mono_ns();
    let stop = start + s_to_ns(for_s);
    let mut t0_log = None;
    let (mut sent, mut refused) = (0u64, 0u64);
    for r in reader {
        let Ok(r) = r else { continue };
        if r.remote || r.fd {
            continue;
        }
        let t_log = r.t.as_ns();
        let due = start + (t_log - *t0_log.get_or_insert(t_log));
        if due >= stop {
            break;
        }
        sleep_until(due);
        match tx.send_to(&can_frame(r.id, r.extended, r.data()), socket) {
            Ok(_) => sent += 1,
            // A full receive buffer: the frame is lost, as on a real bus.
            Err(_) => refused += 1,
        }
    }
    println!("done frames={sent} refused={refused}");
    Ok(())
}
