//! Which way the car moves now, from the last direction signal: held for a while, then
//! unknown.
//!
//! The one rule every path uses (gpsdr-can's wheel messages, a drive folder's pulse
//! deltas, `gpsdr replay`'s wheel speeds). A direction signal that has stopped arriving
//! (a lost frame source, a gateway that went quiet) says nothing about the car now:
//! after [`DEFAULT_GEAR_HOLD`] the travel is [`Travel::Unknown`], which the consumers
//! take as forward (never reverse), as a car without a direction signal is taken. A
//! direction signal comes at 10 to 100 Hz on the cars gpsdr knows, so the hold only
//! ends when the signal itself is gone.

use gpsdr_units::time::{MonoTime, Span};

use crate::can_mapping::Travel;

/// How long a direction sample stands for the car's travel (gpsdr-can's `gear_hold_ms`
/// default): 3.5 s, so that two consecutive lost frames of the slowest direction signal
/// gpsdr knows are bridged. That is the RAV4's GEAR_PACKET at about 1 Hz (measured with
/// `gpsdr decode can` on tests/data/rav4/drive: 66 samples in the minute, largest gap
/// 1.031 s; three periods 3.09 s); Hyundai's per-wheel direction bits come with every
/// WHL_PUL11 frame (50 Hz), the simulated Toyota gear frame at 1.1 Hz (largest gap
/// 0.909 s). A shorter hold turns one lost 1 Hz frame into a moment of "unknown";
/// a longer one only matters once the signal itself is gone.
pub const DEFAULT_GEAR_HOLD: Span = Span::from_ms(3_500);

/// The last direction sample, valid for `hold` after its stamp.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TravelHold {
    hold: Span,
    last: Option<(MonoTime, Travel)>,
}

impl Default for TravelHold {
    fn default() -> Self {
        TravelHold::new(DEFAULT_GEAR_HOLD)
    }
}

impl TravelHold {
    pub fn new(hold: Span) -> Self {
        TravelHold { hold, last: None }
    }

    /// A direction sample stamped `t`.
    pub fn set(&mut self, t: MonoTime, travel: Travel) {
        self.last = Some((t, travel));
    }

    /// The travel at `t`: the last direction sample if it is at most `hold` old (and
    /// not later than `t`), else unknown.
    pub fn at(&self, t: MonoTime) -> Travel {
        match self.last {
            Some((t_dir, travel)) if t - t_dir <= self.hold => travel,
            _ => Travel::Unknown,
        }
    }

    /// Whether the travel at `t` is reverse (the sign of a wheel speed or pulse delta).
    pub fn reversing(&self, t: MonoTime) -> bool {
        self.at(t) == Travel::Reverse
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_direction_holds_for_the_hold_then_is_unknown() {
        let mut h = TravelHold::new(Span::from_ms(2_000));
        let t0 = MonoTime::from_ns(5_000_000_000);
        assert_eq!(h.at(t0), Travel::Unknown);
        h.set(t0, Travel::Reverse);
        assert!(h.reversing(t0 + Span::from_ms(2_000)));
        assert_eq!(h.at(t0 + Span::from_ms(2_001)), Travel::Unknown);
        h.set(t0 + Span::from_ms(3_000), Travel::Forward);
        assert_eq!(h.at(t0 + Span::from_ms(3_500)), Travel::Forward);
    }
}
