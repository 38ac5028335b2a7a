//! Receive-order merging of the sensor streams, independent of IPC scheduling.
//!
//! Each publishing process (a header's `source` and `source_instance`) numbers its
//! messages with one sequence across its services and sends them in that order; the
//! merger keeps one queue per process, ordered by that number, and feeds the core the
//! front with the smallest [`crate::convert::order_key`] (receive time, CAN before GPS,
//! sequence number), but only while every active process has a message waiting: then
//! nothing earlier can still arrive from it. This is how `gpsdr replay` merges the CAN
//! log and the GPS log (it compares their next inputs), so the core sees the same
//! sequence however the processes were scheduled.
//!
//! A process stops holding the others back (becomes inactive) when its publisher is
//! gone, when the next message to feed is more than its deadline past its last message
//! (data clock), or when [`Merger::break_stall`] is called (the daemon does so
//! when nothing has arrived for a while, wall clock, while messages wait). Its next
//! message makes it active again.
//!
//! `max_wait`: a live system does not wait for a slow source longer than this (data
//! clock); `Some(0)` feeds in arrival order (sorted within each wake-up).

use std::collections::BTreeMap;

use gpsdr_ipc_types::{GpsFixV1, GyroSampleV1, HeaderV1, WheelSampleV1};

use crate::convert::order_key;

/// One sensor message from the bus.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Input {
    Gyro(GyroSampleV1),
    Wheel(WheelSampleV1),
    Gps(GpsFixV1),
}

impl Input {
    pub fn header(&self) -> &HeaderV1 {
        match self {
            Input::Gyro(m) => &m.header,
            Input::Wheel(m) => &m.header,
            Input::Gps(m) => &m.header,
        }
    }
}

/// What a sensor process publishes, as the daemon receives it.
impl From<gpsdr_messages::drive::DriveMessage> for Input {
    fn from(m: gpsdr_messages::drive::DriveMessage) -> Self {
        use gpsdr_messages::{Out, drive::DriveMessage};
        match m {
            DriveMessage::Can(Out::Gyro(g)) => Input::Gyro(g),
            DriveMessage::Can(Out::Wheel(w)) => Input::Wheel(w),
            DriveMessage::Gps(f) => Input::Gps(f),
        }
    }
}

/// A publishing process: (`source`, `source_instance`).
pub type SourceId = (u16, u16);

#[derive(Clone, Debug)]
struct SourceQueue {
    id: SourceId,
    /// Waiting messages by (sequence number, arrival).
    queue: BTreeMap<(u64, u64), Input>,
    last_t_ns: i64,
    active: bool,
    /// Expected ([`Merger::expect`]) but not heard from yet.
    unseen: bool,
    /// Longest silence (data clock) before it no longer holds the others back.
    deadline_ns: i64,
}

/// What the merger counted.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MergeCounts {
    /// Messages that arrived after later ones had been released (fed late).
    pub late: u64,
    /// Times a source stopped holding the others back, by reason.
    pub expired_deadline: u64,
    pub expired_stall: u64,
    pub expired_gone: u64,
}

#[derive(Debug)]
pub struct Merger {
    sources: Vec<SourceQueue>,
    arrivals: u64,
    released_ns: Option<i64>,
    newest_ns: i64,
    max_wait_ns: Option<i64>,
    counts: MergeCounts,
}

impl Merger {
    /// `max_wait_ns`: `None` waits for every active source (exact replay order).
    pub fn new(max_wait_ns: Option<i64>) -> Self {
        Merger {
            sources: Vec::new(),
            arrivals: 0,
            released_ns: None,
            newest_ns: i64::MIN,
            max_wait_ns,
            counts: MergeCounts::default(),
        }
    }

    pub fn counts(&self) -> MergeCounts {
        self.counts
    }

    /// Per source: id, waiting messages, front receive time, last receive time, active.
    pub fn describe(&self) -> Vec<(SourceId, usize, Option<i64>, i64, bool)> {
        self.sources
            .iter()
            .map(|s| {
                let front = s.queue.values().next().map(|m| m.header().t_receive_ns);
                (s.id, s.queue.len(), front, s.last_t_ns, s.active)
            })
            .collect()
    }

    pub fn pending(&self) -> usize {
        self.sources.iter().map(|s| s.queue.len()).sum()
    }

    /// A message from the bus. `deadline_ns`: its service's deadline.
    pub fn push(&mut self, input: Input, deadline_ns: i64) {
        let h = *input.header();
        let id = (h.source, h.source_instance);
        let i = match self.sources.iter().position(|s| s.id == id) {
            Some(i) => i,
            None => {
                self.sources.push(SourceQueue {
                    id,
                    queue: BTreeMap::new(),
                    last_t_ns: h.t_receive_ns,
                    active: true,
                    unseen: false,
                    deadline_ns,
                });
                self.sources.len() - 1
            }
        };
        let s = &mut self.sources[i];
        s.last_t_ns = h.t_receive_ns;
        s.active = true;
        s.unseen = false;
        s.deadline_ns = s.deadline_ns.max(deadline_ns);
        if self.released_ns.is_some_and(|r| h.t_receive_ns < r) {
            self.counts.late += 1;
        }
        self.newest_ns = self.newest_ns.max(h.t_receive_ns);
        self.arrivals += 1;
        s.queue.insert((h.seq, self.arrivals), input);
    }

    /// A source to wait for before it has sent anything (exact order from the first
    /// message: the other sources' first messages wait for it). Only
    /// [`Merger::break_stall`] with `unseen` gives up on it.
    pub fn expect(&mut self, id: SourceId, deadline_ns: i64) {
        if self.sources.iter().all(|s| s.id != id) {
            self.sources.push(SourceQueue {
                id,
                queue: BTreeMap::new(),
                last_t_ns: i64::MIN,
                active: true,
                unseen: true,
                deadline_ns,
            });
        }
    }

    /// The publisher of `source` is gone (dropped or found dead): it holds nothing back.
    pub fn source_gone(&mut self, source: u16) {
        for s in self
            .sources
            .iter_mut()
            .filter(|s| s.id.0 == source && s.active)
        {
            s.active = false;
            self.counts.expired_gone += 1;
        }
    }

    /// Nothing arrived for a while (wall clock) with messages waiting: the sources that
    /// hold them back are taken to be silent.
    /// `unseen`: also give up on expected sources never heard from.
    pub fn break_stall(&mut self, unseen: bool) -> Vec<SourceId> {
        if self.pending() == 0 {
            return Vec::new();
        }
        let mut out = Vec::new();
        for s in self
            .sources
            .iter_mut()
            .filter(|s| s.active && s.queue.is_empty() && (unseen || !s.unseen))
        {
            s.active = false;
            self.counts.expired_stall += 1;
            out.push(s.id);
        }
        out
    }

    /// The next message to feed, in receive order, if it can be fed now.
    pub fn pop(&mut self) -> Option<Input> {
        let best = self
            .sources
            .iter()
            .enumerate()
            .filter_map(|(i, s)| s.queue.values().next().map(|m| (order_key(m.header()), i)))
            .min()?;
        let t = (best.0).0;
        let waited_enough = self.max_wait_ns.is_some_and(|w| self.newest_ns - t >= w);
        if !waited_enough {
            for s in self
                .sources
                .iter_mut()
                .filter(|s| s.active && s.queue.is_empty())
            {
                // On the data clock only a sparse source (a deadline of a second or
                // more: GPS, silent in every tunnel) expires in exact mode; a dense one
                // (CAN) whose queue is momentarily empty is only slower, in wall time,
                // than a publisher that runs ahead (a paced replay sends fixes early):
                // its departure or the wall-clock stall breaker releases it.
                let sparse = s.deadline_ns >= 1_000_000_000;
                let may_expire = self.max_wait_ns.is_some() || sparse;
                if may_expire && !s.unseen && t.saturating_sub(s.last_t_ns) > s.deadline_ns {
                    s.active = false;
                    self.counts.expired_deadline += 1;
                    continue;
                }
                return None;
            }
        }
        self.released_ns = Some(self.released_ns.map_or(t, |r| r.max(t)));
        self.sources[best.1].queue.pop_first().map(|(_, m)| m)
    }

    /// Everything still pending, in order (at exit): no source holds anything back.
    pub fn drain_all(&mut self) -> Vec<Input> {
        for s in &mut self.sources {
            s.active = false;
        }
        std::iter::from_fn(|| self.pop()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use gpsdr_ipc_types::header::source;

    fn gyro(t: i64, seq: u64) -> Input {
        let mut m = GyroSampleV1::default();
        m.header.t_receive_ns = t;
        m.header.seq = seq;
        m.header.source = source::CAN_READER;
        Input::Gyro(m)
    }

    fn fix(t: i64, seq: u64) -> Input {
        let mut m = GpsFixV1::default();
        m.header.t_receive_ns = t;
        m.header.seq = seq;
        m.header.source = source::GPS_READER;
        Input::Gps(m)
    }

    fn t_of(i: &Input) -> i64 {
        i.header().t_receive_ns
    }

    #[test]
    fn a_fix_received_after_later_gyro_samples_is_still_fed_in_receive_order() {
        let mut m = Merger::new(None);
        m.push(fix(0, 0), 1_500);
        m.push(gyro(10, 0), 100);
        m.push(gyro(20, 1), 100);
        assert_eq!(m.pop().map(|i| t_of(&i)), Some(0));
        // GPS has not come past 10: the gyro samples wait for it.
        assert_eq!(m.pop(), None);
        m.push(fix(15, 1), 1_500);
        assert_eq!(m.pop().map(|i| t_of(&i)), Some(10));
        assert_eq!(m.pop().map(|i| t_of(&i)), Some(15));
        assert_eq!(m.pop(), None, "GPS watermark 15 < 20");
        m.push(fix(25, 2), 1_500);
        assert_eq!(m.pop().map(|i| t_of(&i)), Some(20));
        assert_eq!(m.counts().late, 0);
    }

    #[test]
    fn a_tie_puts_can_before_gps_and_a_source_keeps_its_own_order() {
        let mut m = Merger::new(None);
        m.push(fix(10, 0), 1_500);
        m.push(gyro(10, 5), 100);
        m.push(gyro(10, 4), 100);
        // A stamp going backwards inside a source keeps the source's order (seq 6 after 5).
        m.push(gyro(9, 6), 100);
        m.push(fix(30, 1), 1_500);
        let order: Vec<_> = std::iter::from_fn(|| m.pop())
            .map(|i| (i.header().source, i.header().seq))
            .collect();
        assert_eq!(
            order,
            [
                (source::CAN_READER, 4),
                (source::CAN_READER, 5),
                (source::CAN_READER, 6),
            ]
        );
        // The fixes wait for CAN's next message, until CAN's publisher leaves.
        m.source_gone(source::CAN_READER);
        assert_eq!(m.pop().map(|i| i.header().seq), Some(0));
        assert_eq!(m.pop().map(|i| i.header().seq), Some(1));
    }

    #[test]
    fn a_silent_source_stops_holding_back_by_deadline_stall_or_departure() {
        // Times in ms (M ns); the fix's deadline is 1 s: a sparse source, it expires on
        // the data clock (a dense one with a 100 ms deadline would not, in exact mode).
        const M: i64 = 1_000_000;
        let mut m = Merger::new(None);
        m.push(fix(0, 0), 1_000 * M);
        m.push(gyro(500 * M, 0), 100 * M);
        assert_eq!(m.pop().map(|i| t_of(&i)), Some(0));
        assert_eq!(
            m.pop(),
            None,
            "500 is within the GPS deadline of the fix at 0"
        );
        m.push(fix(400 * M, 1), 1_000 * M);
        assert_eq!(m.pop().map(|i| t_of(&i)), Some(400 * M));
        m.push(gyro(1_401 * M, 1), 100 * M);
        m.push(fix(1_450 * M, 2), 1_000 * M);
        assert_eq!(m.pop().map(|i| t_of(&i)), Some(500 * M));
        assert_eq!(m.pop().map(|i| t_of(&i)), Some(1_401 * M));
        m.push(gyro(2_451 * M, 2), 100 * M);
        assert_eq!(m.pop().map(|i| t_of(&i)), Some(1_450 * M));
        // 2451 is more than the deadline past the last fix at 1450.
        assert_eq!(m.pop().map(|i| t_of(&i)), Some(2_451 * M));
        assert_eq!(m.counts().expired_deadline, 1);
        // It comes back, then stalls: break_stall releases the gyro.
        m.push(fix(2_500 * M, 3), 1_000 * M);
        m.push(gyro(2_600 * M, 3), 100 * M);
        assert_eq!(m.pop().map(|i| t_of(&i)), Some(2_500 * M));
        assert_eq!(m.pop(), None);
        assert_eq!(m.break_stall(false), vec![(source::GPS_READER, 0)]);
        assert_eq!(m.pop().map(|i| t_of(&i)), Some(2_600 * M));
        // It comes back, then leaves.
        m.push(fix(2_700 * M, 4), 1_000 * M);
        m.push(gyro(2_800 * M, 4), 100 * M);
        assert_eq!(m.pop().map(|i| t_of(&i)), Some(2_700 * M));
        assert_eq!(m.pop(), None);
        m.source_gone(source::GPS_READER);
        assert_eq!(m.pop().map(|i| t_of(&i)), Some(2_800 * M));
    }

    #[test]
    fn an_expected_source_holds_the_first_messages_back_until_it_comes() {
        let mut m = Merger::new(None);
        m.expect((source::CAN_READER, 0), 100);
        m.push(fix(0, 0), 1_000);
        m.push(fix(5_000, 1), 1_000);
        assert_eq!(m.pop(), None, "CAN has not said anything yet");
        assert_eq!(m.break_stall(false), vec![]);
        m.push(gyro(-10, 0), 100);
        assert_eq!(m.pop().map(|i| t_of(&i)), Some(-10));
        assert_eq!(m.pop(), None);
        m.push(gyro(10, 1), 100);
        assert_eq!(m.pop().map(|i| t_of(&i)), Some(0));
    }

    #[test]
    fn live_mode_feeds_in_arrival_order() {
        let mut m = Merger::new(Some(0));
        m.push(fix(0, 0), 1_500);
        m.push(gyro(10, 0), 100);
        assert_eq!(m.pop().map(|i| t_of(&i)), Some(0));
        assert_eq!(m.pop().map(|i| t_of(&i)), Some(10));
        m.push(fix(5, 1), 1_500);
        assert_eq!(m.pop().map(|i| t_of(&i)), Some(5));
        assert_eq!(m.counts().late, 1);
    }
}
