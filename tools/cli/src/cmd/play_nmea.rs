//! `gpsdr play-nmea`: plays a timestamped NMEA log (gps.tnmea) to a pseudo-terminal in
//! real time, as a receiver would send it, optionally started by the first CAN frame on
//! an interface so that it keeps its recorded offset from a candump log that canplayer
//! replays beside it (canplayer has no start-at option).

use std::fs::File;
use std::io::BufReader;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime};

use anyhow::{Context, bail};
use clap::Args;
use gpsdr_decode::candump::CandumpReader;
use gpsdr_decode::tnmea::TnmeaReader;
use gpsdr_fusion::time::MonoTime;
use socketcan::{CanSocket, Socket, SocketOptions};

use crate::nmea::port::{NmeaPort, WriteOutcome};

/// Play a timestamped NMEA log to a pseudo-terminal in real time.
///
/// Creates a pseudo-terminal with LINK a symlink to its slave (the "device" a GPS
/// reader such as gpsdr-gps opens) and writes each `(secs.frac) $GP...` line of LOG at
/// its recorded time, relative to the first line; a line that finds no room (nobody
/// reads) is dropped and counted.
///
/// With --start-at-first-frame IFACE --candump CAN_LOG the clock starts instead at the
/// kernel receive stamp of the first CAN frame that arrives on IFACE: that frame is
/// taken to be CAN_LOG's first frame of --log-iface, and every NMEA line is written at
/// its recorded offset from that frame. Start this before `canplayer -I CAN_LOG
/// IFACE=can0`; it prints `ready:` once the socket listens. The two logs must be on one
/// clock (their `# clock=` headers, where present, must agree).
///
/// Counters (lines written, dropped, late) are printed on stderr at the end.
#[derive(Debug, Args)]
pub struct PlayNmeaArgs {
    /// The timestamped NMEA log (`(secs.frac) $GPGGA,...` lines, docs/FORMATS.md)
    #[arg(value_name = "LOG")]
    pub log: PathBuf,
    /// Create a pseudo-terminal and make LINK a symlink to its slave (a symlink left
    /// at LINK is replaced)
    #[arg(long, value_name = "LINK")]
    pub pty: PathBuf,
    /// Start the clock at the kernel receive stamp of the first CAN frame on IFACE
    /// (needs --candump)
    #[arg(long, value_name = "IFACE", requires = "candump")]
    pub start_at_first_frame: Option<String>,
    /// The candump log being replayed onto IFACE: its first frame of --log-iface is the
    /// frame that starts the clock
    #[arg(long, value_name = "CAN_LOG", requires = "start_at_first_frame")]
    pub candump: Option<PathBuf>,
    /// The interface name, in the candump log, of the frames replayed onto IFACE
    #[arg(long, value_name = "NAME", default_value = "can0")]
    pub log_iface: String,
    /// Longest wait for the first frame (seconds)
    #[arg(long, value_name = "S", default_value_t = 120.0)]
    pub wait_s: f64,
    /// Keep the pseudo-terminal open this long after the last line, so the reader
    /// gets it before the hang-up (seconds)
    #[arg(long, value_name = "S", default_value_t = 2.0)]
    pub linger_s: f64,
}

/// One line to write, at `offset` from the clock's start.
struct Timed {
    offset: Duration,
    bytes: Vec<u8>,
}

/// The stamped lines, the log's clock name, and how many lines were skipped (no time
/// prefix, or a malformed one).
struct NmeaLog {
    lines: Vec<(MonoTime, String)>,
    clock: Option<String>,
    skipped: u64,
}

fn read_nmea(path: &Path) -> anyhow::Result<NmeaLog> {
    let f = File::open(path).with_context(|| format!("opening {}", path.display()))?;
    let mut r = TnmeaReader::new(BufReader::new(f));
    let mut lines = Vec::new();
    let mut unstamped = 0u64;
    while let Some(l) = r
        .read_line()
        .with_context(|| format!("reading {}", path.display()))?
    {
        match l.t {
            Some(t) => lines.push((t, l.sentence)),
            None => unstamped += 1,
        }
    }
    if lines.is_empty() {
        bail!(
            "{}: no timestamped line (`(secs.frac) $GP...`); plain NMEA has no times to play",
            path.display()
        );
    }
    Ok(NmeaLog {
        lines,
        clock: r.clock().map(str::to_owned),
        skipped: unstamped + r.bad_prefixes,
    })
}

/// The first record of `iface` in a candump log, and the log's clock name.
fn first_frame_time(path: &Path, iface: &str) -> anyhow::Result<(MonoTime, Option<String>)> {
    let f = File::open(path).with_context(|| format!("opening {}", path.display()))?;
    let mut r = CandumpReader::new(BufReader::new(f));
    while let Some(rec) = r
        .read_record()
        .with_context(|| format!("reading {}", path.display()))?
    {
        if rec.iface.as_str() == iface {
            return Ok((rec.t, r.clock().map(str::to_owned)));
        }
    }
    bail!("{}: no frame on interface {iface:?}", path.display())
}

/// Waits for one frame on `iface`; returns the `Instant` it was received at (from its
/// kernel stamp) and how long ago that was when read.
fn wait_first_frame(
    sock: &CanSocket,
    iface: &str,
    wait: Duration,
) -> anyhow::Result<(Instant, Duration)> {
    sock.set_read_timeout(wait)
        .context("setting the socket's read timeout")?;
    let (_frame, stamp) = sock
        .read_frame_with_timestamp()
        .with_context(|| format!("no CAN frame on {iface} within {} s", wait.as_secs_f64()))?;
    let (now_sys, now) = (SystemTime::now(), Instant::now());
    let age = now_sys.duration_since(stamp).unwrap_or_default();
    Ok((now.checked_sub(age).unwrap_or(now), age))
}

/// With `--start-at-first-frame`: the interface to wait on and the log's first frame
/// time (on the NMEA log's clock, which must be the CAN log's).
fn anchor<'a>(
    a: &'a PlayNmeaArgs,
    nmea_clock: &Option<String>,
) -> anyhow::Result<Option<(&'a str, MonoTime)>> {
    let (Some(iface), Some(log)) = (&a.start_at_first_frame, &a.candump) else {
        return Ok(None);
    };
    let (t, can_clock) = first_frame_time(log, &a.log_iface)?;
    if let (Some(c), Some(n)) = (&can_clock, nmea_clock)
        && c != n
    {
        bail!("the CAN log's clock is {c:?}, the NMEA log's {n:?}: not one clock");
    }
    Ok(Some((iface.as_str(), t)))
}

/// The interface's socket with kernel receive stamps.
fn stamped_socket(iface: &str) -> anyhow::Result<CanSocket> {
    let sock = CanSocket::open(iface).with_context(|| format!("opening CAN interface {iface}"))?;
    sock.set_recv_timestamp(true)
        .context("turning on kernel receive stamps (SO_TIMESTAMP)")?;
    Ok(sock)
}

/// Writes every line at `start` + its offset; the closing line's counts.
fn play(port: &mut NmeaPort, timed: &[Timed], start: Instant) -> anyhow::Result<String> {
    let (mut written, mut dropped, mut late) = (0u64, 0u64, 0u64);
    let mut late_max = Duration::ZERO;
    for l in timed {
        let due = start + l.offset;
        let now = Instant::now();
        if due > now {
            std::thread::sleep(due - now);
        } else if now - due > Duration::from_millis(10) {
            late += 1;
        }
        late_max = late_max.max(Instant::now().saturating_duration_since(due));
        match port.write_epoch(&l.bytes).context("writing to the pty")? {
            WriteOutcome::Written => written += 1,
            WriteOutcome::Dropped => dropped += 1,
        }
        let _ = port.drain_input();
    }
    Ok(format!(
        "lines={} written={written} dropped={dropped} late_over_10ms={late} late_max_ms={:.3}",
        timed.len(),
        late_max.as_secs_f64() * 1e3
    ))
}

pub fn run(a: &PlayNmeaArgs) -> anyhow::Result<()> {
    let NmeaLog {
        lines,
        clock: nmea_clock,
        skipped,
    } = read_nmea(&a.log)?;
    let anchor = anchor(a, &nmea_clock)?;
    let t0 = anchor.map_or(lines[0].0, |(_, t)| t);
    let timed: Vec<Timed> = lines
        .iter()
        .map(|(t, s)| Timed {
            offset: Duration::from_secs_f64(t.secs_since(t0).max(0.0)),
            bytes: format!("{s}\r\n").into_bytes(),
        })
        .collect();
    // The socket first: a frame that arrives before it is open would be missed.
    let sock = anchor.map(|(iface, _)| stamped_socket(iface)).transpose()?;
    let mut port = NmeaPort::pty(&a.pty).context("--pty")?;
    eprintln!(
        "play-nmea: {} lines ({} skipped) from {}, pty {}",
        timed.len(),
        skipped,
        a.log.display(),
        port.describe()
    );
    let start = match (anchor, sock) {
        (Some((iface, t)), Some(sock)) => {
            eprintln!(
                "ready: waiting for the first frame on {iface} (the log's first {} frame, at {:.6} s; first NMEA line {:+.3} s from it)",
                a.log_iface,
                t.as_secs_f64(),
                lines[0].0.secs_since(t)
            );
            let wait = Duration::from_secs_f64(a.wait_s.max(0.0));
            let (start, age) = wait_first_frame(&sock, iface, wait)?;
            drop(sock);
            eprintln!(
                "play-nmea: first frame on {iface}, read {:.3} ms after its kernel stamp; clock started there",
                age.as_secs_f64() * 1e3
            );
            start
        }
        _ => {
            eprintln!("ready: playing from the first line");
            Instant::now()
        }
    };
    let done = play(&mut port, &timed, start)?;
    std::thread::sleep(Duration::from_secs_f64(a.linger_s.max(0.0)));
    eprintln!("play-nmea: done: {done}");
    Ok(())
}
