//! CAN robustness: alive counters and checksums (where the DBC has them), lost frames,
//! pulse-counter wrap and reset, and kernel `CLOCK_REALTIME` stamps to the monotonic
//! base. Everything is counted; nothing panics.
//!
//! - **Alive counters**: a mapped message's signals named `*COUNTER*` or `*ALIVE*`
//!   (split `_LSB`/`_MSB` parts joined, as Hyundai's `WHL_SPD_AliveCounter_LSB/MSB`).
//!   A frame repeating the previous counter is *stale*; three or more in a row are
//!   *stuck*; a counter advancing by more than one means frames were lost.
//! - **Checksums**: signals named `*CHECKSUM*` or `*CRC*` are located; they are
//!   verified only when the mapping names the algorithm (`checksum = "honda"`:
//!   opendbc's nibble sum). The others' algorithms are not in the DBC.
//! - **Lost frames by time**: each mapped message's period is learnt (median of its
//!   first 16 intervals); an interval over 1.5 periods counts `round(dt/period) - 1`
//!   lost frames.
//! - **Pulse counters** ([`PulseTracker`]): raw counts wrap at the DBC's 2^bits; a
//!   delta is the forward difference modulo that, signed by the direction; a gap long
//!   enough to hide a whole wrap is declared a gap, an implausible jump (or a count
//!   going down while the car drives forward) a reset.
//!
//! Kernel receive stamps are moved to the monotonic clock where they are read, by
//! `gpsdr_can::receive_time` (docs/time.md).

use gpsdr_units::time::{MonoTime, Span};

use crate::can_mapping::{CarMapping, FrameFit, Travel};
use crate::can_signal::SignalLayout;
use crate::candump::CanRecord;

/// A checksum algorithm gpsdr can verify.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChecksumKind {
    /// opendbc's `honda_checksum`: 8 minus the nibble sum of the id and the data
    /// (the checksum nibble excluded), plus 3 for extended ids, modulo 16.
    Honda,
}

/// One mapped message's alive counter and checksum.
#[derive(Clone, Debug, PartialEq)]
pub struct MessageIntegrity {
    pub id: u32,
    /// Counter parts, least significant first, and the counter's modulus.
    pub counter: Vec<SignalLayout>,
    pub counter_modulus: u64,
    pub checksum: Option<SignalLayout>,
    pub checksum_kind: Option<ChecksumKind>,
}

impl MessageIntegrity {
    pub(crate) fn from_dbc(m: &can_dbc::Message, kind: Option<ChecksumKind>) -> Option<Self> {
        let size = m.size;
        let mut lsb = Vec::new();
        let mut msb = Vec::new();
        let mut checksum = None;
        for s in &m.signals {
            let n = s.name.to_ascii_uppercase();
            let Ok(l) = SignalLayout::from_dbc(s, size) else {
                continue;
            };
            if n.contains("CHECKSUM") || n.contains("CRC") {
                checksum = Some(l);
            } else if n.contains("COUNTER") || n.contains("ALIVE") {
                if n.ends_with("MSB") {
                    msb.push(l)
                } else {
                    lsb.push(l)
                }
            }
        }
        lsb.extend(msb);
        if lsb.is_empty() && checksum.is_none() {
            return None;
        }
        let bits: u32 = lsb.iter().map(|l| u32::from(l.size)).sum();
        Some(MessageIntegrity {
            id: crate::can_mapping::message_id(m),
            counter_modulus: 1u64 << bits.min(63),
            counter: lsb,
            checksum,
            checksum_kind: checksum.and(kind),
        })
    }

    /// The alive counter's value, parts joined.
    pub fn counter_value(&self, data: &[u8]) -> Option<u64> {
        if self.counter.is_empty() {
            return None;
        }
        let mut v = 0u64;
        let mut shift = 0u32;
        for l in &self.counter {
            v |= l.raw(data)? << shift;
            shift += u32::from(l.size);
        }
        Some(v)
    }

    /// `Some(ok)` when the checksum can be verified.
    pub fn checksum_ok(&self, id: u32, extended: bool, data: &[u8]) -> Option<bool> {
        let sig = self.checksum?;
        let got = sig.raw(data)?;
        let want = match self.checksum_kind? {
            ChecksumKind::Honda => honda_checksum(id, extended, data),
        };
        Some(got == u64::from(want))
    }
}

/// opendbc's Honda checksum over a frame whose checksum is the last byte's low nibble.
pub fn honda_checksum(id: u32, extended: bool, data: &[u8]) -> u8 {
    let mut s: i32 = 0;
    let mut a = id;
    while a > 0 {
        s += (a & 0xF) as i32;
        a >>= 4;
    }
    for (i, &b) in data.iter().enumerate() {
        let x = if i + 1 == data.len() { b >> 4 } else { b };
        s += i32::from(x & 0xF) + i32::from(x >> 4);
    }
    let mut c = 8 - s;
    if extended {
        c += 3;
    }
    (c & 0xF) as u8
}

/// What [`CanMonitor`] counted.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MonitorCounts {
    /// Mapped frames seen.
    pub frames: u64,
    /// Frames shorter than their DBC message (decoded zero-padded).
    pub zero_padded: u64,
    /// Frames repeating the previous alive counter.
    pub stale: u64,
    /// Stale frames that were the third or later in a row.
    pub stuck: u64,
    /// Frames lost as the alive counters tell.
    pub lost_by_counter: u64,
    /// Frames lost as the intervals tell (periods learnt per message).
    pub lost_by_time: u64,
    /// Intervals with lost frames.
    pub gaps: u64,
    pub checksums_checked: u64,
    pub bad_checksums: u64,
}

#[derive(Clone, Debug, Default)]
struct MsgState {
    last_t: Option<MonoTime>,
    intervals: Vec<i64>,
    period_ns: Option<i64>,
    last_counter: Option<u64>,
    repeats: u32,
}

/// Checks each mapped frame; see the module docs.
#[derive(Clone, Debug)]
pub struct CanMonitor {
    integrity: Vec<MessageIntegrity>,
    ids: Vec<u32>,
    state: Vec<MsgState>,
    counts: MonitorCounts,
    last_gap_frames: u64,
}

impl CanMonitor {
    pub fn new(mapping: &CarMapping) -> Self {
        let ids = mapping.ids();
        CanMonitor {
            integrity: mapping.integrity().to_vec(),
            state: vec![MsgState::default(); ids.len()],
            ids,
            counts: MonitorCounts::default(),
            last_gap_frames: 0,
        }
    }

    pub fn counts(&self) -> MonitorCounts {
        self.counts
    }

    /// Frames lost just before the last checked frame (0 if none).
    pub fn lost_before_last(&self) -> u64 {
        self.last_gap_frames
    }

    /// Checks one frame of a mapped id (others are ignored). Returns whether the
    /// frame is trustworthy: not stale and its checksum (if checked) right.
    pub fn check(&mut self, r: &CanRecord, fit: FrameFit) -> bool {
        self.last_gap_frames = 0;
        let Some(k) = self.ids.iter().position(|i| *i == r.id) else {
            return true;
        };
        self.counts.frames += 1;
        if matches!(fit, FrameFit::ZeroPadded { .. }) {
            self.counts.zero_padded += 1;
        }
        let st = &mut self.state[k];
        let mut lost = 0u64;
        if let Some(prev) = st.last_t {
            let dt = (r.t - prev).as_ns();
            match st.period_ns {
                None => {
                    if dt > 0 {
                        st.intervals.push(dt);
                    }
                    if st.intervals.len() >= 16 {
                        st.intervals.sort_unstable();
                        st.period_ns = Some(st.intervals[st.intervals.len() / 2]);
                    }
                }
                // In i128: stamps span all of i64 (a log's garbage stamps too).
                Some(p) if p > 0 && i128::from(dt) * 2 > i128::from(p) * 3 => {
                    lost = ((dt as f64 / p as f64).round() as u64).saturating_sub(1);
                    self.counts.lost_by_time += lost;
                }
                Some(_) => {}
            }
        }
        st.last_t = Some(r.t);
        let mut ok = true;
        let data = r.data();
        if let Some(mi) = self.integrity.iter().find(|m| m.id == r.id) {
            if let Some(c) = mi.counter_value(data) {
                if let Some(p) = st.last_counter {
                    let step = (c + mi.counter_modulus - p) % mi.counter_modulus;
                    if step == 0 {
                        st.repeats += 1;
                        self.counts.stale += 1;
                        if st.repeats >= 2 {
                            self.counts.stuck += 1;
                        }
                        ok = false;
                    } else {
                        st.repeats = 0;
                        if step > 1 {
                            self.counts.lost_by_counter += step - 1;
                            lost = lost.max(step - 1);
                        }
                    }
                }
                st.last_counter = Some(c);
            }
            if let Some(good) = mi.checksum_ok(r.id, r.extended, data) {
                self.counts.checksums_checked += 1;
                if !good {
                    self.counts.bad_checksums += 1;
                    ok = false;
                }
            }
        }
        if lost > 0 {
            self.counts.gaps += 1;
        }
        self.last_gap_frames = lost;
        ok
    }
}

/// Signed wheel pulses since the previous frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PulseDelta {
    pub t: MonoTime,
    /// Time since the previous counter frame.
    pub dt: Span,
    /// Pulses per wheel, negative when reversing; `None` where unmapped or unknown.
    pub delta: [Option<i64>; 4],
}

/// What [`PulseTracker`] counted.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PulseCounts {
    pub deltas: u64,
    /// Frames whose counters passed their wrap.
    pub wraps: u64,
    /// Intervals too long to resolve the wrap: declared gaps, no delta.
    pub gaps: u64,
    /// Implausible jumps (a counter reset): no delta, the tracker restarts.
    pub resets: u64,
}

/// Raw wrapping pulse counters to signed deltas; see the module docs.
#[derive(Clone, Debug)]
pub struct PulseTracker {
    modulus: u64,
    /// Most pulses a wheel can give per second (sets the gap and reset limits).
    pub max_pulses_per_s: f64,
    last: Option<(MonoTime, [Option<u64>; 4])>,
    counts: PulseCounts,
    lost_noted: bool,
}

impl PulseTracker {
    /// `modulus` is [`CarMapping::pulse_modulus`]; `max_pulses_per_s` the fastest a
    /// wheel's counter can run (e.g. 2,000: 48 teeth at 40 rev/s, 70 m/s).
    pub fn new(modulus: u64, max_pulses_per_s: f64) -> Self {
        PulseTracker {
            modulus: modulus.max(2),
            max_pulses_per_s,
            last: None,
            counts: PulseCounts::default(),
            lost_noted: false,
        }
    }

    pub fn counts(&self) -> PulseCounts {
        self.counts
    }

    /// Frames were lost before the next one: if the interval cannot be resolved, the
    /// next update is a gap (the time test below decides; this only records it).
    pub fn note_gap(&mut self) {
        self.lost_noted = true;
    }

    /// One counter frame. `None` for the first frame, a gap or a reset.
    pub fn update(
        &mut self,
        t: MonoTime,
        count: [Option<u64>; 4],
        travel: Travel,
    ) -> Option<PulseDelta> {
        let prev = self.last.replace((t, count));
        let lost = core::mem::take(&mut self.lost_noted);
        let (t0, c0) = prev?;
        let dt = t - t0;
        let max = self.max_pulses_per_s * dt.as_secs_f64().max(0.0);
        if max >= self.modulus as f64 || (lost && 2.0 * max >= self.modulus as f64) {
            self.counts.gaps += 1;
            return None;
        }
        let sign = if travel == Travel::Reverse { -1 } else { 1 };
        let mut delta = [None; 4];
        let mut wrapped = false;
        for i in 0..4 {
            let (Some(a), Some(b)) = (c0[i], count[i]) else {
                continue;
            };
            let (a, b) = (a % self.modulus, b % self.modulus);
            let d = (b + self.modulus - a) % self.modulus;
            // Reversing counters may count down instead: the shorter way round wins.
            let back = (self.modulus - d) % self.modulus;
            let (d, down) = if back < d { (back, true) } else { (d, false) };
            // A counter going down while the car drives forward is not a reversal but a
            // reset to a value just below the old one (an ECU reset to 0 from a small
            // count): found on vcan, it moved the distance back and flagged reversing.
            if d as f64 > max + 2.0 || (down && travel == Travel::Forward) {
                self.counts.resets += 1;
                return None;
            }
            wrapped |= (!down && b < a) || (down && b > a);
            let d = d as i64 * if down { -1 } else { 1 };
            delta[i] = Some(if down { d } else { d * sign });
        }
        self.counts.deltas += 1;
        self.counts.wraps += u64::from(wrapped);
        Some(PulseDelta { t, dt, delta })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::candump::Iface;

    fn dir() -> std::path::PathBuf {
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/dbc")
    }

    fn mapping(name: &str, dbc: &str, extra: &str) -> CarMapping {
        let m = std::fs::read_to_string(dir().join(name)).unwrap();
        let d = std::fs::read_to_string(dir().join(dbc)).unwrap();
        CarMapping::load(&format!("{extra}\n{m}"), &d).unwrap()
    }

    fn rec(t_ms: i64, id: u32, data: &[u8]) -> CanRecord {
        CanRecord::new(
            MonoTime::from_ns(t_ms * 1_000_000),
            Iface::new("can0").unwrap(),
            id,
            false,
            data,
        )
        .unwrap()
    }

    /// Found by fuzzing (tests/fuzz, target drive_inputs): a frame stamped a few
    /// centuries after (or before) the last overflowed the lost-frame test's `dt * 2`.
    #[test]
    fn fuzz_frame_interval_of_centuries_does_not_overflow() {
        let m = mapping("toyota_2017_base.mapping.toml", "toyota_2017_base.dbc", "");
        let mut mon = CanMonitor::new(&m);
        let at = |ns: i64| {
            CanRecord::new(
                MonoTime::from_ns(ns),
                Iface::new("can0").unwrap(),
                0xAA,
                false,
                &[0; 8],
            )
            .unwrap()
        };
        for k in 0..17 {
            assert!(mon.check(&at(k * 10_000_000), FrameFit::Full));
        }
        assert!(mon.check(&at(i64::MAX), FrameFit::Full));
        assert!(mon.check(&at(0), FrameFit::Full));
        assert!(mon.check(&at(i64::MAX), FrameFit::Full));
        assert!(mon.counts().lost_by_time > 0);
    }

    #[test]
    fn hyundai_split_alive_counter_stale_stuck_and_lost() {
        let m = mapping("hyundai_can.speeds.mapping.toml", "hyundai_can.dbc", "");
        let mi = m.integrity().iter().find(|i| i.id == 0x386).unwrap();
        assert_eq!(mi.counter_modulus, 16);
        let mut mon = CanMonitor::new(&m);
        let frame = |c: u64| {
            let mut d = [0u8; 8];
            d[1] = ((c & 3) << 6) as u8;
            d[3] = ((c >> 2) << 6) as u8;
            d
        };
        assert_eq!(mi.counter_value(&frame(13)), Some(13));
        // Counters 14, 15, 0 (wrap), 0, 0, 0 (stuck), 3 (two lost), every 20 ms.
        let seq = [14, 15, 0, 0, 0, 0, 3];
        let ok: Vec<bool> = seq
            .iter()
            .enumerate()
            .map(|(k, c)| mon.check(&rec(k as i64 * 20, 0x386, &frame(*c)), FrameFit::Full))
            .collect();
        assert_eq!(ok, [true, true, true, false, false, false, true]);
        let c = mon.counts();
        assert_eq!((c.stale, c.stuck, c.lost_by_counter, c.gaps), (3, 2, 2, 1));
        assert_eq!(c.checksums_checked, 0, "Hyundai's algorithm is not named");
    }

    #[test]
    fn honda_checksum_by_hand_and_lost_frames_by_time() {
        let m = mapping(
            "honda_common.mapping.toml",
            "honda_common.dbc",
            "checksum = \"honda\"",
        );
        let mut mon = CanMonitor::new(&m);
        // id 0x1D0: nibbles 1 + 13 + 0 = 14; zero data; 8 - 14 = -6 = 0xA (mod 16).
        let mut good = [0u8; 8];
        good[7] = 0x0A;
        assert_eq!(honda_checksum(0x1D0, false, &good), 0x0A);
        for k in 0..20 {
            assert!(mon.check(&rec(k * 10, 0x1D0, &good), FrameFit::Full));
        }
        let mut bad = good;
        bad[0] = 0x10;
        assert!(!mon.check(&rec(200, 0x1D0, &bad), FrameFit::Full));
        // 40 ms after a 10 ms period: three frames lost.
        assert!(mon.check(&rec(240, 0x1D0, &good), FrameFit::Full));
        let c = mon.counts();
        assert_eq!((c.checksums_checked, c.bad_checksums), (22, 1));
        assert_eq!((c.lost_by_time, c.gaps), (3, 1));
        assert!(CarMapping::load(
            "checksum = \"crc9\"\ndbc = \"x\"\n[wheel_speed]\nmessage = \"WHEEL_SPEEDS\"\nfl = \"WHEEL_SPEED_FL\"",
            &std::fs::read_to_string(dir().join("honda_common.dbc")).unwrap()
        )
        .is_err());
    }

    #[test]
    fn pulses_wrap_reverse_gap_and_reset() {
        let ms = |x: i64| MonoTime::from_ns(x * 1_000_000);
        let mut p = PulseTracker::new(256, 2000.0);
        let w = |c: u64| [Some(c), Some(c), None, None];
        assert_eq!(p.update(ms(0), w(250), Travel::Forward), None);
        let d = p.update(ms(20), w(4), Travel::Forward).unwrap();
        assert_eq!(d.delta, [Some(10), Some(10), None, None], "250 -> 4 wraps");
        let d = p.update(ms(40), w(9), Travel::Reverse).unwrap();
        assert_eq!(d.delta[0], Some(-5), "up-counting while reversing");
        let d = p.update(ms(60), w(6), Travel::Reverse).unwrap();
        assert_eq!(d.delta[0], Some(-3), "down-counting counter");
        assert_eq!(
            p.update(ms(260), w(7), Travel::Forward),
            None,
            "200 ms: 400 pulses possible"
        );
        assert_eq!(
            p.update(ms(280), w(120), Travel::Forward),
            None,
            "113 in 20 ms"
        );
        assert_eq!(
            p.update(ms(300), w(2), Travel::Forward),
            None,
            "118 in 20 ms"
        );
        assert_eq!(
            p.update(ms(320), w(20), Travel::Forward).unwrap().delta[0],
            Some(18)
        );
        // An ECU reset to 0 from 20 while driving forward: 20 down is the short way
        // round, but not a reversal (found on vcan: the distance went back).
        assert_eq!(p.update(ms(340), w(0), Travel::Forward), None, "a reset");
        let d = p.update(ms(360), w(3), Travel::Forward).unwrap();
        assert_eq!(d.delta[0], Some(3), "counting on from the reset");
        let c = p.counts();
        assert_eq!((c.deltas, c.wraps, c.gaps, c.resets), (5, 1, 1, 3));
    }
}
