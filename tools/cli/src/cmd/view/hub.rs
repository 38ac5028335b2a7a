//! Between the pose source and the browsers: the source leaves its newest pose and
//! status in a slot (a short lock, never a wait on a browser); the broadcaster takes
//! them at most [`FRAME_INTERVAL`] apart and offers each event to every browser's
//! bounded queue, counting what a full queue drops.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

use gpsdr_ipc_types::{PoseV1, StatusV1, StatusV2};
use serde_json::{Value, json};

use super::event::{self, Origin, TrackPoint};
use super::roads::{self, Roads};

/// The fastest a browser is updated: 10 frames a second.
pub const FRAME_INTERVAL: Duration = Duration::from_millis(100);
/// Frames a browser's queue holds (3 s at 10 frames a second, and the statuses).
pub const QUEUE_FRAMES: usize = 32;
/// Track points kept for a browser that connects late (4 minutes at 10 a second); past
/// it each new point takes the place of one in the older half (see [`Thinned`]).
pub const HISTORY_POINTS: usize = 2_400;
/// Browsers served at once; one more gets 503.
pub const MAX_CLIENTS: usize = 16;

/// One server-sent event, ready to write.
pub type Frame = Arc<str>;

fn frame(name: &str, data: &Value) -> Frame {
    format!("event: {name}\ndata: {data}\n\n").into()
}

#[derive(Default)]
struct Slot {
    pose: Option<PoseV1>,
    poses: u64,
    origin: Origin,
    status: Option<Value>,
    /// A version-2 status has arrived: version 1's are ignored from then on.
    has_v2: bool,
    ended: Option<Value>,
}

struct Client {
    tx: SyncSender<Frame>,
    dropped: Arc<AtomicU64>,
    alive: Arc<AtomicBool>,
}

struct Fanout {
    history: Thinned<TrackPoint>,
    status: Option<Frame>,
    ended: Option<Frame>,
    /// The road lines, until the first position gives them a frame (`roads_frame`).
    roads: Option<Roads>,
    roads_frame: Option<Frame>,
    clients: Vec<Client>,
    last_sent: u64,
}

/// What a browser's stream reads: its queue and its drop count. Dropping it frees the
/// browser's place.
pub struct Subscription {
    pub rx: Receiver<Frame>,
    pub dropped: Arc<AtomicU64>,
    alive: Arc<AtomicBool>,
}

impl Drop for Subscription {
    fn drop(&mut self) {
        self.alive.store(false, Ordering::Release);
    }
}

pub struct Hub {
    source: Value,
    slot: Mutex<Slot>,
    fanout: Mutex<Fanout>,
    connected: AtomicBool,
    dropped_total: AtomicU64,
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    // A panicked holder left plain data behind; the view goes on with it.
    m.lock().unwrap_or_else(|e| e.into_inner())
}

impl Hub {
    /// `source` says where the poses come from (shown on the page); `roads` are drawn
    /// under the track once a pose had a position.
    pub fn new(source: Value, roads: Option<Roads>) -> Arc<Hub> {
        Arc::new(Hub {
            source,
            slot: Mutex::new(Slot::default()),
            fanout: Mutex::new(Fanout {
                history: Thinned::new(HISTORY_POINTS),
                status: None,
                ended: None,
                roads,
                roads_frame: None,
                clients: Vec::new(),
                last_sent: 0,
            }),
            connected: AtomicBool::new(false),
            dropped_total: AtomicU64::new(0),
        })
    }

    /// The newest pose (the source's side: no wait on any browser).
    pub fn offer_pose(&self, p: &PoseV1) {
        let mut s = lock(&self.slot);
        s.origin.note(p);
        s.pose = Some(*p);
        s.poses += 1;
    }

    pub fn offer_status_v1(&self, st: &StatusV1) {
        let mut s = lock(&self.slot);
        if !s.has_v2 {
            s.status = Some(event::status_v1(st));
        }
    }

    pub fn offer_status_v2(&self, st: &StatusV2) {
        let mut s = lock(&self.slot);
        s.has_v2 = true;
        s.status = Some(event::status_v2(st));
    }

    /// The source has no more poses (a replay's end): `summary` is shown.
    pub fn offer_end(&self, summary: Value) {
        lock(&self.slot).ended = Some(summary);
    }

    /// Whether a browser has ever opened the event stream.
    pub fn has_had_client(&self) -> bool {
        self.connected.load(Ordering::Acquire)
    }

    /// Frames dropped, all browsers together.
    pub fn dropped_total(&self) -> u64 {
        self.dropped_total.load(Ordering::Relaxed)
    }

    /// A new browser: its queue, starting with the track so far and the last status.
    /// `None` when [`MAX_CLIENTS`] are connected.
    pub fn subscribe(&self) -> Option<Subscription> {
        let mut f = lock(&self.fanout);
        f.clients.retain(|c| c.alive.load(Ordering::Acquire));
        if f.clients.len() >= MAX_CLIENTS {
            return None;
        }
        let (tx, rx) = sync_channel(QUEUE_FRAMES + 4);
        let hello = json!({
            "source": self.source,
            "frame_interval_ms": FRAME_INTERVAL.as_millis() as u64,
            "queue_frames": QUEUE_FRAMES,
            "points": f.history.points,
        });
        // Room for these four is reserved above the queue's size: they always fit.
        let _ = tx.try_send(frame("hello", &hello));
        for fr in [&f.roads_frame, &f.status, &f.ended].into_iter().flatten() {
            let _ = tx.try_send(fr.clone());
        }
        let dropped = Arc::new(AtomicU64::new(0));
        let alive = Arc::new(AtomicBool::new(true));
        f.clients.push(Client {
            tx,
            dropped: dropped.clone(),
            alive: alive.clone(),
        });
        self.connected.store(true, Ordering::Release);
        Some(Subscription { rx, dropped, alive })
    }

    /// One broadcast: what the slot holds that is new, to every browser.
    pub fn broadcast(&self) {
        let (pose, poses, origin, status, ended) = {
            let mut s = lock(&self.slot);
            (
                s.pose.take(),
                s.poses,
                s.origin,
                s.status.take(),
                s.ended.take(),
            )
        };
        let mut f = lock(&self.fanout);
        let mut frames = Vec::new();
        if let Some(st) = status {
            let fr = frame("status", &st);
            f.status = Some(fr.clone());
            frames.push(fr);
        }
        if let Some(p) = pose.filter(|_| poses > f.last_sent) {
            f.last_sent = poses;
            let (ev, point) = event::pose(&p, poses, &origin);
            f.history.push(point);
            frames.push(frame("pose", &ev));
        }
        if let Some(origin) = origin.position()
            && let Some(r) = f.roads.take()
        {
            let fr = frame("roads", &roads::event(&r, origin));
            f.roads_frame = Some(fr.clone());
            frames.push(fr);
        }
        if let Some(e) = ended {
            let fr = frame("end", &e);
            f.ended = Some(fr.clone());
            frames.push(fr);
        }
        if frames.is_empty() {
            return;
        }
        f.clients.retain(|c| {
            for fr in &frames {
                match c.tx.try_send(fr.clone()) {
                    Ok(()) => {}
                    Err(TrySendError::Full(_)) => {
                        c.dropped.fetch_add(1, Ordering::Relaxed);
                        self.dropped_total.fetch_add(1, Ordering::Relaxed);
                    }
                    Err(TrySendError::Disconnected(_)) => return false,
                }
            }
            true
        });
    }

    /// Broadcasts every [`FRAME_INTERVAL`], on a thread of its own, for good.
    pub fn spawn_broadcaster(self: &Arc<Self>) -> std::io::Result<()> {
        let hub = self.clone();
        std::thread::Builder::new()
            .name("view-broadcast".into())
            .spawn(move || {
                loop {
                    std::thread::sleep(FRAME_INTERVAL);
                    hub.broadcast();
                }
            })?;
        Ok(())
    }
}

/// A track of at most `cap` points that spans the whole drive: once full, each new point
/// removes one from the older half, every second one in turn, sweeping from the start
/// again when the sweep reaches the middle. The older, the coarser; the count (and the
/// memory) constant however long the drive. The page keeps its points the same way.
pub struct Thinned<T> {
    pub points: Vec<T>,
    cap: usize,
    cursor: usize,
}

impl<T> Thinned<T> {
    pub fn new(cap: usize) -> Self {
        Thinned {
            points: Vec::with_capacity(cap + 1),
            cap: cap.max(4),
            cursor: 1,
        }
    }

    pub fn push(&mut self, p: T) {
        self.points.push(p);
        if self.points.len() > self.cap {
            if self.cursor >= self.points.len() / 2 {
                self.cursor = 1;
            }
            self.points.remove(self.cursor);
            self.cursor += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use gpsdr_ipc_types::pose::pose_valid;

    fn pose(k: u64) -> PoseV1 {
        PoseV1 {
            valid_mask: pose_valid::POSITION,
            lat_deg: 48.0 + k as f64 * 1e-5,
            lon_deg: 11.0,
            ..PoseV1::default()
        }
    }

    fn names(sub: &Subscription) -> Vec<String> {
        sub.rx
            .try_iter()
            .map(|f| f.lines().next().unwrap_or_default().to_owned())
            .collect()
    }

    #[test]
    fn many_poses_between_broadcasts_become_one_frame_with_the_newest() {
        let hub = Hub::new(json!({}), None);
        let sub = hub.subscribe().unwrap();
        for k in 0..1000 {
            hub.offer_pose(&pose(k));
        }
        hub.broadcast();
        hub.broadcast(); // nothing new: no frame
        let frames: Vec<Frame> = sub.rx.try_iter().collect();
        assert_eq!(frames.len(), 2, "hello and one pose");
        assert!(frames[1].starts_with("event: pose\n"));
        assert!(frames[1].contains("\"n\":1000,"), "{}", frames[1]);
    }

    #[test]
    fn a_stalled_browser_loses_frames_counted_and_the_others_get_all() {
        let hub = Hub::new(json!({}), None);
        let stalled = hub.subscribe().unwrap();
        let reading = hub.subscribe().unwrap();
        let rounds = 100;
        let mut got = names(&reading).len();
        for k in 0..rounds {
            hub.offer_pose(&pose(k));
            hub.broadcast(); // returns at once although `stalled` never reads
            got += names(&reading).len();
        }
        assert_eq!(got, 1 + rounds as usize);
        // The stalled one holds its queue full; every later frame was dropped and counted.
        let held = names(&stalled);
        assert_eq!(held.len(), QUEUE_FRAMES + 4);
        let dropped = stalled.dropped.load(Ordering::Relaxed);
        assert_eq!(dropped as usize, 1 + rounds as usize - held.len());
        assert_eq!(hub.dropped_total(), dropped);
        assert_eq!(reading.dropped.load(Ordering::Relaxed), 0);
    }

    #[test]
    fn the_history_stays_at_its_size_and_spans_the_whole_drive() {
        let hub = Hub::new(json!({}), None);
        let n = 10 * HISTORY_POINTS as u64;
        for k in 0..n {
            hub.offer_pose(&pose(k));
            hub.broadcast();
        }
        let late = hub.subscribe().unwrap();
        let hello = late.rx.try_recv().unwrap();
        let data = hello.lines().nth(1).unwrap().trim_start_matches("data: ");
        let points = serde_json::from_str::<Value>(data).unwrap()["points"].clone();
        let north: Vec<f64> = points
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p[2].as_f64().unwrap())
            .collect();
        assert_eq!(north.len(), HISTORY_POINTS);
        // The first pose and the newest are there, in order, and the newer half is dense.
        assert_eq!(north[0], 0.0);
        assert!(north.windows(2).all(|w| w[0] < w[1]));
        let step = |k: u64| k as f64 * 1e-5 * 111_000.0;
        let last = *north.last().unwrap();
        assert!((last - step(n - 1)).abs() < 0.01 * step(n - 1), "{last}");
        let recent = &north[north.len() - 100..];
        assert!(
            recent
                .windows(2)
                .all(|w| (w[1] - w[0] - step(1)).abs() < 0.01)
        );
    }

    #[test]
    fn thinning_keeps_the_count_and_the_ends() {
        let mut t = Thinned::new(10);
        for k in 0..1000 {
            t.push(k);
            assert!(t.points.len() <= 10);
        }
        assert_eq!(t.points.len(), 10);
        assert_eq!(t.points[0], 0);
        assert_eq!(*t.points.last().unwrap(), 999);
        assert!(t.points.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn a_late_browser_gets_the_track_and_the_last_status_and_a_gone_one_frees_its_place() {
        let hub = Hub::new(json!({"kind": "test"}), None);
        for k in 0..5 {
            hub.offer_pose(&pose(k));
            hub.broadcast();
        }
        hub.offer_status_v1(&StatusV1::default());
        hub.broadcast();
        let late = hub.subscribe().unwrap();
        let frames: Vec<Frame> = late.rx.try_iter().collect();
        assert_eq!(frames.len(), 2);
        let hello: Value = serde_json::from_str(
            frames[0]
                .lines()
                .nth(1)
                .unwrap()
                .trim_start_matches("data: "),
        )
        .unwrap();
        assert_eq!(hello["points"].as_array().unwrap().len(), 5);
        assert_eq!(hello["source"]["kind"], "test");
        assert!(frames[1].starts_with("event: status\n"));

        let mut subs: Vec<Subscription> =
            (1..MAX_CLIENTS).map(|_| hub.subscribe().unwrap()).collect();
        assert!(hub.subscribe().is_none(), "more than MAX_CLIENTS");
        subs.pop();
        assert!(
            hub.subscribe().is_some(),
            "a closed stream's place is free again"
        );
    }
}
