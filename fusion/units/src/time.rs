//! The one time base of gpsdr: signed nanoseconds on the monotonic clock.
//!
//! Every sample carries its *time of validity* ([`MonoTime`]): the instant the
//! measured quantity was true, not the instant its bytes arrived. Sensor
//! processes stamp the receive time from the kernel (or the first byte of an NMEA
//! epoch) and subtract a configurable per-signal [`Latency`] to get it.
//! The core never reads a clock: time always comes in as an argument.

use core::fmt;
use core::ops::{Add, AddAssign, Sub, SubAssign};

/// An instant on the monotonic clock (`CLOCK_MONOTONIC`), in nanoseconds.
///
/// Signed so that differences and "before the first sample" are plain arithmetic.
/// i64 nanoseconds cover 292 years.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct MonoTime {
    ns: i64,
}

/// A signed span between two [`MonoTime`]s, in nanoseconds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Span {
    ns: i64,
}

const NS_PER_S: f64 = 1e9;

impl MonoTime {
    /// The clock's origin (boot, for `CLOCK_MONOTONIC`).
    pub const ZERO: MonoTime = MonoTime { ns: 0 };

    pub const fn from_ns(ns: i64) -> Self {
        MonoTime { ns }
    }

    pub const fn as_ns(self) -> i64 {
        self.ns
    }

    /// From seconds, rounded to the nearest nanosecond (for logs stamped in seconds).
    pub fn from_secs_f64(s: f64) -> Self {
        MonoTime {
            ns: (s * NS_PER_S).round() as i64,
        }
    }

    pub fn as_secs_f64(self) -> f64 {
        self.ns as f64 / NS_PER_S
    }

    /// `self - earlier` in seconds (negative if `earlier` is later).
    pub fn secs_since(self, earlier: MonoTime) -> f64 {
        (self - earlier).as_secs_f64()
    }
}

impl Span {
    pub const ZERO: Span = Span { ns: 0 };

    pub const fn from_ns(ns: i64) -> Self {
        Span { ns }
    }

    pub const fn from_ms(ms: i64) -> Self {
        Span { ns: ms * 1_000_000 }
    }

    pub fn from_secs_f64(s: f64) -> Self {
        Span {
            ns: (s * NS_PER_S).round() as i64,
        }
    }

    /// A configured or measured [`core::time::Duration`]; one too long for i64
    /// nanoseconds (292 years) saturates at the longest span.
    pub fn from_duration(d: core::time::Duration) -> Self {
        Span {
            ns: i64::try_from(d.as_nanos()).unwrap_or(i64::MAX),
        }
    }

    pub const fn as_ns(self) -> i64 {
        self.ns
    }

    pub fn as_secs_f64(self) -> f64 {
        self.ns as f64 / NS_PER_S
    }

    pub const fn abs(self) -> Span {
        Span { ns: self.ns.abs() }
    }
}

impl Sub for MonoTime {
    type Output = Span;
    fn sub(self, rhs: MonoTime) -> Span {
        Span {
            ns: self.ns.saturating_sub(rhs.ns),
        }
    }
}

impl Add<Span> for MonoTime {
    type Output = MonoTime;
    fn add(self, rhs: Span) -> MonoTime {
        MonoTime {
            ns: self.ns.saturating_add(rhs.ns),
        }
    }
}

impl Sub<Span> for MonoTime {
    type Output = MonoTime;
    fn sub(self, rhs: Span) -> MonoTime {
        MonoTime {
            ns: self.ns.saturating_sub(rhs.ns),
        }
    }
}

impl AddAssign<Span> for MonoTime {
    fn add_assign(&mut self, rhs: Span) {
        *self = *self + rhs;
    }
}

impl SubAssign<Span> for MonoTime {
    fn sub_assign(&mut self, rhs: Span) {
        *self = *self - rhs;
    }
}

impl Add for Span {
    type Output = Span;
    fn add(self, rhs: Span) -> Span {
        Span {
            ns: self.ns.saturating_add(rhs.ns),
        }
    }
}

impl Sub for Span {
    type Output = Span;
    fn sub(self, rhs: Span) -> Span {
        Span {
            ns: self.ns.saturating_sub(rhs.ns),
        }
    }
}

impl fmt::Display for MonoTime {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:.9} s", self.as_secs_f64())
    }
}

impl fmt::Display for Span {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:.6} s", self.as_secs_f64())
    }
}

/// A signal's fixed latency: how long before its receive time the value was valid.
///
/// Configured per signal (a GPS receiver's output delay, a CAN ECU's filter lag).
/// Never negative: a value cannot be received before it was true.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Latency(Span);

/// A latency that would put the time of validity after the receive time.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NegativeLatency {
    pub latency_ns: i64,
}

impl fmt::Display for NegativeLatency {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "latency must be >= 0 ns, got {} ns", self.latency_ns)
    }
}

impl std::error::Error for NegativeLatency {}

impl Latency {
    pub const NONE: Latency = Latency(Span::ZERO);

    pub fn new(span: Span) -> Result<Self, NegativeLatency> {
        if span.as_ns() < 0 {
            Err(NegativeLatency {
                latency_ns: span.as_ns(),
            })
        } else {
            Ok(Latency(span))
        }
    }

    pub fn span(self) -> Span {
        self.0
    }

    /// Time of validity of a value received at `t_receive`.
    pub fn time_of_validity(self, t_receive: MonoTime) -> MonoTime {
        t_receive - self.0
    }
}

/// A value with its time of validity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stamped<T> {
    pub t_valid: MonoTime,
    pub value: T,
}

impl<T> Stamped<T> {
    pub fn new(t_valid: MonoTime, value: T) -> Self {
        Stamped { t_valid, value }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn span_arithmetic_is_signed() {
        let a = MonoTime::from_ns(1_000);
        let b = MonoTime::from_ns(4_000);
        assert_eq!((a - b).as_ns(), -3_000);
        assert_eq!(a + (b - a), b);
        assert!((b.secs_since(a) - 3e-6).abs() < 1e-15);
    }

    #[test]
    fn latency_moves_validity_earlier_and_rejects_negative() {
        let lat = Latency::new(Span::from_ms(200)).unwrap();
        let t = lat.time_of_validity(MonoTime::from_secs_f64(10.0));
        assert_eq!(t, MonoTime::from_secs_f64(9.8));
        assert_eq!(
            Latency::new(Span::from_ns(-1)),
            Err(NegativeLatency { latency_ns: -1 })
        );
    }

    #[test]
    fn durations_become_spans_saturating() {
        use core::time::Duration;
        assert_eq!(
            Span::from_duration(Duration::from_millis(250)),
            Span::from_ms(250)
        );
        assert_eq!(Span::from_duration(Duration::MAX).as_ns(), i64::MAX);
    }

    #[test]
    fn seconds_round_to_nearest_ns() {
        // candump stamps are microseconds in an f64: 1533183112.123456 s must not lose a µs.
        let t = MonoTime::from_secs_f64(1_533_183_112.123_456);
        assert_eq!(t.as_ns() / 1_000, 1_533_183_112_123_456);
    }
}
