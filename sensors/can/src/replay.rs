//! `gpsdr-can --replay candump.log`: a candump log published as the live reader would
//! have, through the same [`Decoder`] (mapping, frame checks, gear hold).
//!
//! Each frame's receive time is its logged stamp, on the log's clock, as `gpsdr replay`
//! takes it: no clock conversion (the live reader moves kernel stamps onto the monotonic
//! clock; a log's stamps are already the data clock). The log's interfaces are all read
//! by default, as a drive folder is; `--replay-iface` names the ones to read (the RAV4
//! log has can0, can1, can128 and can129; its mapped messages are on can0). Frames are
//! taken as received on the configured interface.
//!
//! Pacing ([`gpsdr_pace`]): `--speed` holds each message to its time; with `gpsdrd`
//! running, at most `--window` messages are published ahead of its last pose's
//! `gyro_seq` (one sequence over the wheel and gyro services), so nothing overflows.

use std::fs::File;
use std::io::{BufReader, Seek, SeekFrom};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use anyhow::Context;
use gpsdr_decode::can_monitor::MonitorCounts;
use gpsdr_decode::candump::{CandumpReader, offset_at_or_after};
use gpsdr_ipc_types::Bus;
use gpsdr_ipc_types::PoseV1;
use gpsdr_ipc_types::clock::monotonic_now;
use gpsdr_pace::{Pace, PosePacer, SpeedClock, wait_until};
use gpsdr_units::time::{MonoTime, Span};
use tracing::info;

use crate::{CanFrame, Config, Counts, Decoder, Out, Publishers, load_mapping};

/// How a log is replayed.
#[derive(Clone, Debug)]
pub struct ReplayOptions {
    pub path: PathBuf,
    /// 1 real time, 20 twenty times faster, 0 as fast as the daemon takes them.
    pub speed: f64,
    /// Most messages published ahead of the daemon's last pose.
    pub window: u64,
    /// Give up pacing by the daemon after this long without a pose.
    pub pose_timeout: Duration,
    /// Stay this long after the end (and after the daemon caught up) before leaving.
    pub linger: Duration,
    /// The log's interfaces to read; empty: all.
    pub ifaces: Vec<String>,
    /// A drive clock shared with other replays (`--sync FILE`, [`gpsdr_pace::drive_clock`]).
    pub sync: Option<PathBuf>,
}

/// What a replay counted beyond [`Counts`].
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ReplayStats {
    pub counts: Counts,
    /// Frames of interfaces not in `--replay-iface`.
    pub other_iface: u64,
    /// Log lines that are not frames (skipped).
    pub rejected_lines: u64,
    /// Messages skipped as behind the shared drive clock (a replay restarted mid-drive).
    pub behind_clock: u64,
}

/// Replays `opts.path` until its end or `stop`.
pub fn replay(
    cfg: &Config,
    bus: &Bus,
    stop: Arc<AtomicBool>,
    opts: &ReplayOptions,
) -> anyhow::Result<ReplayStats> {
    let mapping = load_mapping(&cfg.mapping)?;
    let mut dec = Decoder::new(
        mapping,
        Span::from_duration(cfg.latency),
        cfg.source_instance,
        Span::from_duration(cfg.gear_hold),
    );
    let mut file = File::open(&opts.path)
        .with_context(|| format!("opening the replay log {}", opts.path.display()))?;
    join_drive_under_way(&mut file, opts)?;
    let mut log = CandumpReader::new(BufReader::with_capacity(1 << 16, file));
    let mut out = Publishers::open(bus)?;
    let mut pacer = PosePacer::new(bus, opts.pose_timeout, opts.speed)?;
    let mut clock = SpeedClock::for_replay(opts.speed, opts.sync.clone());
    let mut st = ReplayStats::default();
    info!(
        log = %opts.path.display(),
        ifaces = ?opts.ifaces,
        speed = opts.speed,
        "replaying; waiting for subscribers"
    );
    // The services keep no history: nothing published before a subscriber would reach it.
    if !wait_until(&stop, || out.subscribed()) || !pacer.wait_for_daemon(&stop) {
        return Ok(st);
    }
    // A pose made from this process's gyro samples: published after it started. A
    // restarted replay numbers its messages from 0 again, and a pose of the previous
    // one's (a higher `gyro_seq`) would hold nothing back.
    let started_ns = monotonic_now().as_ns();
    let ours = move |p: &PoseV1| p.gyro_t_publish_ns >= started_ns;
    let c = &mut st.counts;
    let mut outs = Vec::new();
    let mut last_gyro_seq: Option<u64> = None;
    let mut stopped = false;
    'log: while let Some(r) = log.read_record().context("reading the replay log")? {
        if !opts.ifaces.is_empty() && !opts.ifaces.iter().any(|i| i == r.iface.as_str()) {
            st.other_iface += 1;
            continue;
        }
        let Some(f) = CanFrame::from_record(&r) else {
            // The live socket reads classical frames only.
            c.other_datagrams += 1;
            continue;
        };
        c.frames += 1;
        crate::decode_frame(&mut dec, &f, r.t, c, &mut outs);
        for m in outs.drain(..) {
            let t = match &m {
                Out::Wheel(w) => w.header.t_receive_ns,
                Out::Gyro(g) => g.header.t_receive_ns,
            };
            match clock.hold(t, &stop)? {
                Pace::Due => {}
                Pace::Behind => continue,
                Pace::Stopped => {
                    stopped = true;
                    break 'log;
                }
            }
            let s = out.next_seq();
            let w = opts.window;
            if s >= w && !pacer.until(&stop, |p| ours(p) && s <= p.gyro_seq + w)? {
                stopped = true;
                break 'log;
            }
            if matches!(m, Out::Gyro(_)) {
                last_gyro_seq = Some(s);
            }
            out.publish(m, c);
        }
    }
    if !stopped {
        // Stay until the daemon has used the last gyro sample, then a little longer.
        let used = last_gyro_seq.map(|last| move |p: &PoseV1| ours(p) && p.gyro_seq >= last);
        stopped = !pacer.finish(&stop, None, opts.linger, used)?;
    }
    st.rejected_lines = log.counts().rejected;
    st.behind_clock = clock.skipped;
    log_exit(&st, stopped, &dec.monitor_counts(), out.next_seq());
    Ok(st)
}

/// Joining a drive clock that already runs (a replay restarted mid-drive): starts
/// reading the log just before what is still to be sent, instead of reading (and
/// skipping) hours of it.
fn join_drive_under_way(file: &mut File, opts: &ReplayOptions) -> anyhow::Result<()> {
    let Some(path) = opts
        .sync
        .as_ref()
        .filter(|p| p.exists() && opts.speed > 0.0)
    else {
        return Ok(());
    };
    let anchor = gpsdr_pace::Anchor::read(path)?;
    // What is due before the first message sent is skipped anyway; a second of drive
    // before now lets the decoder see a few frames first.
    let from = anchor.log_ns_now() - 1_000_000_000;
    let off =
        offset_at_or_after(file, MonoTime::from_ns(from)).context("seeking in the replay log")?;
    file.seek(SeekFrom::Start(off))
        .context("seeking in the replay log")?;
    info!(
        offset = off,
        log_s = from as f64 * 1e-9,
        "joining the drive clock under way"
    );
    Ok(())
}

/// The replay's exit line.
fn log_exit(st: &ReplayStats, stopped: bool, m: &MonitorCounts, next_seq: u64) {
    info!(
        "replay exit{}: {} other_iface={} rejected_lines={} stale={} lost_by_counter={} \
         lost_by_time={} bad_checksums={} next_seq={} behind_clock={}",
        if stopped { " (stopped)" } else { "" },
        st.counts.line(),
        st.other_iface,
        st.rejected_lines,
        m.stale,
        m.lost_by_counter,
        m.lost_by_time,
        m.bad_checksums,
        next_seq,
        st.behind_clock,
    );
}
