//! # gpsdr-pace: how fast `gpsdr-gps --replay` and `gpsdr-can --replay` publish
//!
//! Two holds, both on the data clock (the log's stamps, which are the messages'
//! receive times):
//!
//! - [`SpeedClock`]: a message stamped `t` is not published before
//!   `(t - t_first) / speed` of wall time has passed since the first (speed 1: real
//!   time, 20: twenty times faster, 0: no hold); or, with `--sync FILE`, by a drive
//!   clock several replays share ([`drive_clock`]), so that their streams stay aligned
//!   and a restarted replay resumes at the drive's current time;
//! - [`PosePacer`]: back-pressure from `gpsdrd`. iceoryx2's services here overflow (the
//!   oldest sample is dropped) rather than block a publisher, so a replay that runs
//!   ahead of the daemon would lose samples. The pacer subscribes to
//!   `gpsdr/fusion/pose` and holds the replay until the daemon's last pose says it has
//!   caught up: the CAN replay keeps at most a window of messages ahead of the last
//!   pose's `gyro_seq`, the GPS replay a few fixes ahead of its `t_receive_ns`. The
//!   result does not depend on scheduling, so a replay over the bus gives the poses
//!   of `gpsdr replay`, bit for bit.
//!
//! Without a daemon (no publisher on the pose service) there is nothing to pace by:
//! at a speed above 0 the speed is the only hold; at speed 0 the pacer waits for the
//! daemon's poses up to its timeout and then publishes unpaced (logged).
//!
//! The loops never wait on iceoryx2's node or a WaitSet (that would install iceoryx2's
//! own SIGTERM handler): they sleep in short steps and watch the process's stop flag.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

pub mod drive_clock;
pub use drive_clock::{Anchor, AnchorError};

use gpsdr_ipc_types::bus::{PortOpenError, SubscribeReceiveError};
use gpsdr_ipc_types::services::FUSION_POSE;
use gpsdr_ipc_types::{Bus, PoseV1, TopicSubscriber};
use tracing::{info, warn};

/// Longest single sleep: bounds the reaction to the stop flag.
const STEP: Duration = Duration::from_millis(10);

/// Sleeps `d` in short steps; false if `stop` was set meanwhile.
pub fn sleep_unless_stopped(d: Duration, stop: &AtomicBool) -> bool {
    let end = Instant::now() + d;
    loop {
        if stop.load(Ordering::Relaxed) {
            return false;
        }
        let now = Instant::now();
        if now >= end {
            return true;
        }
        std::thread::sleep((end - now).min(STEP));
    }
}

/// Waits until `ready()` (e.g. the daemon subscribed: nothing published before would
/// reach it, the services keep no history); false if `stop` was set.
pub fn wait_until(stop: &AtomicBool, mut ready: impl FnMut() -> bool) -> bool {
    while !ready() {
        if !sleep_unless_stopped(STEP, stop) {
            return false;
        }
    }
    true
}

/// Holds a replay to `speed` times real time on the data clock.
///
/// Paced from its own start ([`SpeedClock::new`]), a replay held up for longer than
/// [`SpeedClock::MAX_LAG`] (by the pacer, or a scheduler stall) does not catch up in a
/// burst, which would overflow the pose subscribers: the schedule restarts from the late
/// message. Paced by a shared drive clock ([`SpeedClock::for_replay`], `--sync FILE`), the
/// schedule never moves, so that replays stay aligned with each other: a replay held up
/// by up to [`SpeedClock::MAX_CATCH_UP`] catches up at [`SpeedClock::CATCH_UP_RATE`]
/// times its speed (not in a burst, which would overflow the daemon's and the
/// subscribers' queues), a message later than that is skipped, and so is every message
/// already due before the first one sent (a replay restarted mid-drive resumes at the
/// drive's current time, it does not replay the past).
#[derive(Debug)]
pub struct SpeedClock {
    speed: f64,
    start: Option<(Instant, i64)>,
    /// `--sync FILE`: joined at the first message.
    sync: Option<PathBuf>,
    anchor: Option<Anchor>,
    /// On a shared clock: the last message sent, (stamp, when it was sent).
    last_sent: Option<(i64, i64)>,
    /// Times the schedule restarted after a hold-up (own start only).
    pub restarts: u64,
    /// Messages skipped on a shared drive clock: due before the first one sent, or more
    /// than [`SpeedClock::MAX_CATCH_UP`] late.
    pub skipped: u64,
}

/// What [`SpeedClock::hold`] decided for a message.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pace {
    /// Publish it now.
    Due,
    /// The shared drive clock is past it: skip it.
    Behind,
    /// The stop flag was set.
    Stopped,
}

impl SpeedClock {
    /// `speed`: 1 real time, 20 twenty times faster, 0 no hold. Must be finite, >= 0.
    pub fn new(speed: f64) -> Self {
        SpeedClock {
            speed: if speed.is_finite() {
                speed.max(0.0)
            } else {
                0.0
            },
            start: None,
            sync: None,
            anchor: None,
            last_sent: None,
            restarts: 0,
            skipped: 0,
        }
    }

    /// A replay's clock: paced by the drive clock in `sync` (`--sync FILE`,
    /// [`Anchor::join`]; with `speed` above 0) if given, else from its own start.
    pub fn for_replay(speed: f64, sync: Option<PathBuf>) -> Self {
        SpeedClock {
            sync,
            ..SpeedClock::new(speed)
        }
    }

    /// The most a replay on its own start may run behind its schedule before the
    /// schedule restarts.
    pub const MAX_LAG: Duration = Duration::from_millis(100);

    /// The most a replay on a shared drive clock catches up (publishing at once); what is
    /// later than this is skipped. Above the stalls a loaded machine gives (tens of ms),
    /// below a stopped or restarted process's gap (seconds).
    pub const MAX_CATCH_UP: Duration = Duration::from_secs(1);

    /// How much faster than its speed a replay on a shared clock catches up.
    pub const CATCH_UP_RATE: f64 = 2.0;

    pub fn speed(&self) -> f64 {
        self.speed
    }

    /// How long from now until the message stamped `t_ns` is due (the first is due at
    /// once), on the replay's own start.
    pub fn due_in(&mut self, t_ns: i64) -> Duration {
        if self.speed <= 0.0 {
            return Duration::ZERO;
        }
        let (wall0, t0) = *self.start.get_or_insert((Instant::now(), t_ns));
        let secs = (t_ns.saturating_sub(t0)) as f64 * 1e-9 / self.speed;
        let due = Duration::from_secs_f64(secs.clamp(0.0, 1e9));
        let elapsed = wall0.elapsed();
        if elapsed > due + Self::MAX_LAG {
            self.restarts += 1;
            self.start = Some((Instant::now(), t_ns));
            return Duration::ZERO;
        }
        due.saturating_sub(elapsed)
    }

    /// Sleeps until `t_ns` is due; on a shared drive clock, says to skip a message
    /// already too late. Fails only when the drive clock's file cannot be joined.
    pub fn hold(&mut self, t_ns: i64, stop: &AtomicBool) -> Result<Pace, AnchorError> {
        let slept = |d: Duration| {
            if d.is_zero() || sleep_unless_stopped(d, stop) {
                Pace::Due
            } else {
                Pace::Stopped
            }
        };
        let Some(path) = self.sync.as_ref().filter(|_| self.speed > 0.0) else {
            let d = self.due_in(t_ns);
            return Ok(slept(d));
        };
        let anchor = match self.anchor {
            Some(a) => a,
            None => *self.anchor.insert(Anchor::join(path, self.speed, t_ns)?),
        };
        let now = drive_clock::now_unix_ns();
        let on_time = anchor.due_unix_ns(t_ns);
        let most_late = match self.last_sent {
            None => 0,
            Some(_) => Self::MAX_CATCH_UP.as_nanos() as i64,
        };
        if now - on_time > most_late {
            self.skipped += 1;
            return Ok(Pace::Behind);
        }
        // Behind (a hold-up): no sooner after the previous message than the log's pace
        // at the catch-up rate allows.
        let due = match self.last_sent {
            Some((t0, sent0)) => {
                let step = (t_ns - t0) as f64 / (Self::CATCH_UP_RATE * self.speed);
                on_time.max(sent0.saturating_add(step as i64))
            }
            None => on_time,
        };
        self.last_sent = Some((t_ns, due.max(now)));
        Ok(slept(Duration::from_nanos((due - now).max(0) as u64)))
    }
}

/// Back-pressure from the daemon's poses; see the crate docs.
pub struct PosePacer {
    poses: TopicSubscriber<PoseV1>,
    last: Option<PoseV1>,
    timeout: Duration,
    /// Hold only while a daemon publishes poses (a speed above 0 paces by itself).
    only_with_daemon: bool,
    paced: bool,
}

impl PosePacer {
    /// Subscribes to the poses. `timeout`: without a new pose for this long the replay
    /// stops waiting for the daemon (logged) and goes on unpaced. `speed`: the replay's.
    pub fn new(bus: &Bus, timeout: Duration, speed: f64) -> Result<Self, PortOpenError> {
        Ok(PosePacer {
            poses: bus.subscriber(FUSION_POSE)?,
            last: None,
            timeout,
            only_with_daemon: speed > 0.0,
            paced: true,
        })
    }

    /// At speed 0 (paced by the poses alone), before the first message: wait until a
    /// daemon publishes poses, up to the timeout (then go on, logged). The replay's own
    /// wait for a subscriber is met by any subscriber: `gpsdr nmea-out` reads the fixes
    /// too, and a replay that started publishing for it before `gpsdrd` had subscribed
    /// lost its first messages; in exact order the daemon then waited for the GPS and the
    /// GPS for a pose until the timeout (docs/RELIABILITY.md, issue 30 item 3). `gpsdrd`
    /// subscribes to the sensors before it publishes poses, so its pose publisher means
    /// it hears them. `false`: stopped.
    pub fn wait_for_daemon(&mut self, stop: &AtomicBool) -> bool {
        if self.only_with_daemon {
            return true;
        }
        let since = Instant::now();
        let ok = wait_until(stop, || {
            self.poses.publisher_count() > 0 || since.elapsed() > self.timeout
        });
        if ok && self.poses.publisher_count() == 0 {
            warn!(
                "no daemon publishes poses after {:.0} s: publishing without it",
                self.timeout.as_secs_f64()
            );
        }
        ok
    }

    /// The newest pose seen.
    pub fn last(&self) -> Option<&PoseV1> {
        self.last.as_ref()
    }

    /// Whether the pacer still holds (false after a timeout).
    pub fn is_paced(&self) -> bool {
        self.paced
    }

    fn take_poses(&mut self) -> Result<bool, SubscribeReceiveError> {
        let mut any = false;
        while let Some(p) = self.poses.receive()? {
            self.last = Some(p);
            any = true;
        }
        Ok(any)
    }

    /// Waits until `ok(last pose)`. Returns false if `stop` was set.
    pub fn until(
        &mut self,
        stop: &AtomicBool,
        mut ok: impl FnMut(&PoseV1) -> bool,
    ) -> Result<bool, SubscribeReceiveError> {
        let mut since = Instant::now();
        loop {
            if self.take_poses()? {
                since = Instant::now();
            }
            if !self.paced || self.last.as_ref().is_some_and(&mut ok) {
                return Ok(true);
            }
            if self.only_with_daemon && self.poses.publisher_count() == 0 {
                return Ok(true);
            }
            if since.elapsed() > self.timeout {
                warn!(
                    "no pose from gpsdrd for {:.1} s: the replay is no longer paced by it",
                    self.timeout.as_secs_f64()
                );
                self.paced = false;
                return Ok(true);
            }
            if stop.load(Ordering::Relaxed) {
                return Ok(false);
            }
            let _ = self.poses.take_events();
            // Woken by the next pose, or after a step to re-check the stop flag.
            let _ = self.poses.listener().timed_wait(|_| {}, STEP);
        }
    }

    /// At the end: stays until `ok(last pose)` (the daemon used everything), while a
    /// daemon is there and answers; false if `stop` was set.
    ///
    /// `idle`: also leave when, after a new pose came, none follows for this long. The
    /// GPS replay's last fix is then in the daemon's merger, held back until a later
    /// CAN message can be fed, which in exact order waits for the GPS: its departure
    /// ends the wait (else the daemon's stall breaker would, seconds later).
    pub fn drain(
        &mut self,
        stop: &AtomicBool,
        idle: Option<Duration>,
        ok: impl Fn(&PoseV1) -> bool,
    ) -> Result<bool, SubscribeReceiveError> {
        self.take_poses()?;
        if self.poses.publisher_count() == 0 && self.last.is_none() {
            return Ok(true);
        }
        let was = self.only_with_daemon;
        self.only_with_daemon = true;
        let r = match idle {
            None => self.until(stop, ok),
            Some(idle) => {
                let mut last_new: Option<Instant> = None;
                let mut seen = self.last.map(|p| p.header.seq);
                self.until(stop, |p| {
                    if seen != Some(p.header.seq) {
                        seen = Some(p.header.seq);
                        last_new = Some(Instant::now());
                    }
                    ok(p) || last_new.is_some_and(|t| t.elapsed() >= idle)
                })
            }
        };
        self.only_with_daemon = was;
        if let Some(p) = &self.last {
            info!(
                pose_t_receive_ns = p.header.t_receive_ns,
                gyro_seq = p.gyro_seq,
                "replay: the daemon's last pose"
            );
        }
        r
    }

    /// A replay's end, the same for every sensor replay: when something was published
    /// (`used` given), stay until the daemon used it ([`PosePacer::drain`]), then stay
    /// `linger` longer; false if `stop` was set while draining.
    pub fn finish(
        &mut self,
        stop: &AtomicBool,
        idle: Option<Duration>,
        linger: Duration,
        used: Option<impl Fn(&PoseV1) -> bool>,
    ) -> Result<bool, SubscribeReceiveError> {
        if let Some(ok) = used
            && !self.drain(stop, idle, ok)?
        {
            return Ok(false);
        }
        sleep_unless_stopped(linger, stop);
        Ok(true)
    }
}

/// `--speed X` of the sensor replays: 0 (as fast as the daemon takes them) to 1000.
pub fn parse_speed(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|e| format!("{e}"))?;
    if v.is_finite() && (0.0..=1000.0).contains(&v) {
        Ok(v)
    } else {
        Err("the speed must be 0 (as fast as taken) to 1000".into())
    }
}

/// A positive number of seconds, at most an hour (`--pose-timeout-s`).
pub fn parse_seconds(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|e| format!("{e}"))?;
    if v.is_finite() && v > 0.0 && v <= 3600.0 {
        Ok(v)
    } else {
        Err("seconds must be > 0 and <= 3600".into())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn on_a_shared_clock_a_message_far_behind_is_skipped_and_one_due_now_is_sent() {
        let d = std::env::temp_dir().join(format!("gpsdr-pace-hold-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let path = d.join("clock");
        // A drive clock that started 10 s ago at speed 2: stamp 0 was due then, stamp
        // 20 s is due now.
        let wall = unix_ns() - 10_000_000_000;
        std::fs::write(&path, format!("2 {wall} 0\n")).unwrap();
        let stop = AtomicBool::new(false);
        let mut c = SpeedClock::for_replay(2.0, Some(path));
        assert_eq!(c.hold(0, &stop).unwrap(), Pace::Behind);
        assert_eq!(c.hold(5_000_000_000, &stop).unwrap(), Pace::Behind);
        let t = Instant::now();
        assert_eq!(c.hold(20_200_000_000, &stop).unwrap(), Pace::Due);
        let waited = t.elapsed();
        assert!(waited >= Duration::from_millis(50), "{waited:?}");
        assert_eq!(c.skipped, 2);
        assert_eq!(c.restarts, 0, "a shared clock's schedule never moves");
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn on_a_shared_clock_a_replay_held_up_catches_up_at_twice_its_speed() {
        let d = std::env::temp_dir().join(format!("gpsdr-pace-catch-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let path = d.join("clock");
        // Speed 1; stamp 0 due 50 ms from now.
        std::fs::write(&path, format!("1 {} 0\n", unix_ns() + 50_000_000)).unwrap();
        let stop = AtomicBool::new(false);
        let mut c = SpeedClock::for_replay(1.0, Some(path));
        assert_eq!(c.hold(0, &stop).unwrap(), Pace::Due);
        // Held up for 400 ms: the messages of those 400 ms of log come at 2x, in 200 ms.
        std::thread::sleep(Duration::from_millis(400));
        let t = Instant::now();
        for k in 1..=40 {
            assert_eq!(c.hold(k * 10_000_000, &stop).unwrap(), Pace::Due);
        }
        // Not in a burst (at once) and not at the log's own pace (390 ms); the upper
        // bound leaves a loaded machine's oversleeping its room.
        let took = t.elapsed();
        assert!(
            took >= Duration::from_millis(180) && took < Duration::from_secs(1),
            "{took:?}"
        );
        assert_eq!(c.skipped, 0);
        let _ = std::fs::remove_dir_all(&d);
    }

    fn unix_ns() -> i64 {
        let d = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH);
        d.unwrap().as_nanos() as i64
    }
}
