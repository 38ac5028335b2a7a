//! `gpsdr-gps --replay FILE`: a GPS log published as the live reader would have.
//!
//! The log is read by `gpsdr_decode::gps_log` (the code a drive folder is replayed
//! with), so each fix carries the times `gpsdr replay` gives it, on the log's clock:
//!
//! - timestamped NMEA: `t_receive_ns` is when the epoch closed (its last line, or the
//!   silence timeout after it), `t_valid_ns` the fix's UTC mapped onto the log clock by
//!   the online estimate, minus the configured latency; fixes before the mapping is
//!   known are not published (counted), as replay skips them;
//! - plain NMEA: `t_valid_ns` = UTC, `t_receive_ns` = UTC + latency (aligns only with a
//!   CAN log on `# clock=realtime`).
//!
//! Pacing ([`gpsdr_pace`]): `--speed` holds each fix to its time; with `gpsdrd` running,
//! at most `--ahead` fixes are published ahead of its last pose, so the daemon's
//! receive-order merge always has the next fix when it needs it and nothing overflows.

use std::fs::File;
use std::io::BufReader;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use anyhow::Context;
use gpsdr_decode::gps_epoch::{EpochConfig, NmeaCounts};
use gpsdr_decode::gps_log::GpsLogFixes;
use gpsdr_decode::gps_time::ValidityConfig;
use gpsdr_ipc_types::bus::SeqCounter;
use gpsdr_ipc_types::services::GPS_FIX;
use gpsdr_ipc_types::{Bus, PoseV1};
use gpsdr_pace::{Pace, PosePacer, SpeedClock, wait_until};
use gpsdr_units::time::{Latency, Span};
use tracing::{info, warn};

use crate::Config;

/// At the end, leave once the daemon made no pose for this long (see [`PosePacer::drain`]).
const END_IDLE: Duration = Duration::from_millis(300);

/// How a log is replayed.
#[derive(Clone, Debug)]
pub struct ReplayOptions {
    pub path: PathBuf,
    /// 1 real time, 20 twenty times faster, 0 as fast as the daemon takes them.
    pub speed: f64,
    /// Most fixes published ahead of the daemon's last pose.
    pub fixes_ahead: usize,
    /// Give up pacing by the daemon after this long without a pose.
    pub pose_timeout: Duration,
    /// Stay this long after the end (and after the daemon caught up) before leaving.
    pub linger: Duration,
    /// A drive clock shared with other replays (`--sync FILE`, [`gpsdr_pace::drive_clock`]).
    pub sync: Option<PathBuf>,
}

/// What a replay did.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ReplayStats {
    pub fixes_published: u64,
    /// Fixes before the UTC -> log-clock mapping was known (not published).
    pub fixes_without_time: u64,
    pub publish_errors: u64,
    pub bad_prefixes: u64,
    /// Fixes skipped as behind the shared drive clock (a replay restarted mid-drive).
    pub behind_clock: u64,
}

/// The validity mapping a replay uses: the drive folders' default with this receiver's latency.
pub fn validity_config(cfg: &Config) -> ValidityConfig {
    ValidityConfig {
        latency: Latency::new(Span::from_duration(cfg.latency)).unwrap_or(Latency::NONE),
        ..ValidityConfig::default()
    }
}

/// Replays `opts.path` until its end or `stop`.
pub fn replay(
    cfg: &Config,
    bus: &Bus,
    stop: Arc<AtomicBool>,
    opts: &ReplayOptions,
) -> anyhow::Result<ReplayStats> {
    let file = File::open(&opts.path)
        .with_context(|| format!("opening the replay log {}", opts.path.display()))?;
    let epoch = EpochConfig {
        silence_timeout: Span::from_duration(cfg.silence_timeout),
        cycles_to_learn: cfg.cycles_to_learn,
    };
    let mut log = GpsLogFixes::new(
        BufReader::with_capacity(1 << 16, file),
        epoch,
        validity_config(cfg),
    );
    let seq = SeqCounter::new();
    let mut publisher = bus.publisher_with_seq(GPS_FIX, &seq)?;
    let mut pacer = PosePacer::new(bus, opts.pose_timeout, opts.speed)?;
    let mut clock = SpeedClock::for_replay(opts.speed, opts.sync.clone());
    let mut stats = ReplayStats::default();
    log.fill().context("reading the replay log")?;
    info!(
        log = %opts.path.display(),
        clock = log.clock().unwrap_or("none"),
        plain = log.is_plain() == Some(true),
        speed = opts.speed,
        "replaying; waiting for a subscriber"
    );
    if log.is_plain() == Some(true) {
        warn!(
            "plain NMEA: fixes are stamped UTC + latency, which aligns only with a CAN log on clock=realtime"
        );
    }
    // The services keep no history: nothing published before a subscriber would reach it.
    if !wait_until(&stop, || publisher.subscriber_count() > 0) || !pacer.wait_for_daemon(&stop) {
        return Ok(stats);
    }
    let mut keys: Vec<i64> = Vec::new();
    let mut stopped = false;
    while let Some(t) = log.next_fix().context("reading the replay log")? {
        let Some(m) = gpsdr_messages::gps::timed_fix_message(&t, cfg.source_instance) else {
            stats.fixes_without_time += 1;
            continue;
        };
        let key = m.header.t_receive_ns;
        match clock.hold(key, &stop)? {
            Pace::Due => {}
            Pace::Behind => continue,
            Pace::Stopped => {
                stopped = true;
                break;
            }
        }
        let n = keys.len();
        let k = opts.fixes_ahead;
        if n >= k && !pacer.until(&stop, |p| p.header.t_receive_ns >= keys[n - k])? {
            stopped = true;
            break;
        }
        match publisher.publish(m) {
            Ok(_) => stats.fixes_published += 1,
            Err(e) => {
                stats.publish_errors += 1;
                warn!("publishing a fix failed: {e}");
            }
        }
        keys.push(key);
    }
    if !stopped {
        // Stay until the daemon has used the last fix, then a little longer.
        let used = keys
            .last()
            .map(|&last| move |p: &PoseV1| p.header.t_receive_ns >= last);
        stopped = !pacer.finish(&stop, Some(END_IDLE), opts.linger, used)?;
    }
    stats.bad_prefixes = log.bad_prefixes();
    stats.behind_clock = clock.skipped;
    log_exit(&stats, stopped, log.nmea_counts(), seq.peek());
    Ok(stats)
}

/// The replay's exit line.
fn log_exit(stats: &ReplayStats, stopped: bool, c: &NmeaCounts, next_seq: u64) {
    info!(
        "replay exit{}: fixes={} fixes_without_time={} publish_errors={} lines={} used={} \
         rejected={} bad_prefixes={} next_seq={} behind_clock={}",
        if stopped { " (stopped)" } else { "" },
        stats.fixes_published,
        stats.fixes_without_time,
        stats.publish_errors,
        c.lines,
        c.used,
        c.rejected.total(),
        stats.bad_prefixes,
        next_seq,
        stats.behind_clock,
    );
}
