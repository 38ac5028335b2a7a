//! Units, frames and sign conventions, stated once.
//!
//! - Positions and displacements in the local frame are **ENU**: `east_m`, `north_m`
//!   (and `up_m` where needed), metres.
//! - **Heading** (and GPS course) is degrees **clockwise from true north**, in [0, 360).
//! - **Yaw rate** is degrees per second, **counter-clockwise positive** seen from above
//!   (ISO 8855: z up). A clockwise turn, heading increasing, has a negative yaw rate, so
//!   `d(heading_deg)/dt = -yaw_rate_ccw_dps`. Inputs of either sign convention are
//!   turned into this one by [`YawSign`], configured per input.
//! - Speeds are metres per second, **signed**: negative while reversing.

/// A position or displacement in a local East-North-Up frame, metres.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Enu {
    pub east_m: f64,
    pub north_m: f64,
}

impl Enu {
    pub const ZERO: Enu = Enu {
        east_m: 0.0,
        north_m: 0.0,
    };

    pub fn new(east_m: f64, north_m: f64) -> Self {
        Enu { east_m, north_m }
    }

    /// Horizontal length, metres.
    pub fn norm_m(self) -> f64 {
        self.east_m.hypot(self.north_m)
    }

    /// The displacement of `distance_m` along `heading_deg` (clockwise from north).
    pub fn along_heading(heading_deg: f64, distance_m: f64) -> Self {
        let h = heading_deg.to_radians();
        Enu {
            east_m: distance_m * h.sin(),
            north_m: distance_m * h.cos(),
        }
    }
}

impl core::ops::Add for Enu {
    type Output = Enu;
    fn add(self, o: Enu) -> Enu {
        Enu::new(self.east_m + o.east_m, self.north_m + o.north_m)
    }
}

impl core::ops::Sub for Enu {
    type Output = Enu;
    fn sub(self, o: Enu) -> Enu {
        Enu::new(self.east_m - o.east_m, self.north_m - o.north_m)
    }
}

/// A horizontal velocity in ENU, metres per second.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EnuVelocity {
    pub east_mps: f64,
    pub north_mps: f64,
}

impl EnuVelocity {
    /// Velocity of `speed_mps` along `heading_deg`.
    pub fn from_speed_heading(speed_mps: f64, heading_deg: f64) -> Self {
        let d = Enu::along_heading(heading_deg, speed_mps);
        EnuVelocity {
            east_mps: d.east_m,
            north_mps: d.north_m,
        }
    }

    /// Course over ground, degrees clockwise from north, in [0, 360).
    pub fn course_deg(self) -> f64 {
        wrap_deg_360(self.east_mps.atan2(self.north_mps).to_degrees())
    }

    pub fn speed_mps(self) -> f64 {
        self.east_mps.hypot(self.north_mps)
    }
}

/// An angle in degrees wrapped into [0, 360).
pub fn wrap_deg_360(deg: f64) -> f64 {
    // rem_euclid is the identity on [0, 360) (-0.0 included), and a software fmod: skip
    // it there (every dead-reckoning step wraps a heading that is almost always inside).
    if (0.0..360.0).contains(&deg) {
        return deg;
    }
    let w = deg.rem_euclid(360.0);
    // rem_euclid can return 360.0 for tiny negative inputs through rounding.
    if w >= 360.0 { 0.0 } else { w }
}

/// An angle in degrees wrapped into [-180, 180): the signed difference of two headings.
pub fn wrap_deg_180(deg: f64) -> f64 {
    let w = wrap_deg_360(deg + 180.0) - 180.0;
    if w >= 180.0 { w - 360.0 } else { w }
}

/// `a - b` for headings, the short way round, degrees in [-180, 180).
pub fn heading_diff_deg(a_deg: f64, b_deg: f64) -> f64 {
    wrap_deg_180(a_deg - b_deg)
}

/// The sign convention of a yaw-rate input, set per input in the config.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum YawSign {
    /// Counter-clockwise positive seen from above (ISO 8855, z up). gpsdr's own convention.
    #[default]
    CounterClockwisePositive,
    /// Clockwise positive (z down, as many IMUs and phone gyros report it).
    ClockwisePositive,
}

impl YawSign {
    /// A raw rate of this input's sign, as gpsdr's counter-clockwise-positive deg/s.
    pub fn to_ccw_dps(self, raw_dps: f64) -> f64 {
        match self {
            YawSign::CounterClockwisePositive => raw_dps,
            YawSign::ClockwisePositive => -raw_dps,
        }
    }
}

/// Heading change over `dt_s` produced by a counter-clockwise-positive yaw rate,
/// degrees clockwise (the heading convention).
pub fn heading_change_deg(yaw_rate_ccw_dps: f64, dt_s: f64) -> f64 {
    -yaw_rate_ccw_dps * dt_s
}

/// km/h to m/s.
pub fn kmh_to_mps(kmh: f64) -> f64 {
    kmh / 3.6
}

/// Knots (NMEA speed over ground) to m/s.
pub fn knots_to_mps(knots: f64) -> f64 {
    knots * 1852.0 / 3600.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrapping() {
        assert_eq!(wrap_deg_360(-10.0), 350.0);
        assert_eq!(wrap_deg_360(720.0), 0.0);
        assert_eq!(wrap_deg_180(190.0), -170.0);
        assert_eq!(wrap_deg_180(180.0), -180.0);
        assert_eq!(heading_diff_deg(5.0, 355.0), 10.0);
        assert_eq!(heading_diff_deg(355.0, 5.0), -10.0);
        assert_eq!(wrap_deg_360(-1e-18), 0.0);
    }

    /// The short cut inside [0, 360) gives the bits `rem_euclid` gave, -0.0 and the
    /// edges included.
    #[test]
    fn wrapping_bit_for_bit_as_rem_euclid() {
        let slow = |d: f64| {
            let w = d.rem_euclid(360.0);
            if w >= 360.0 { 0.0 } else { w }
        };
        let mut v = vec![
            0.0,
            -0.0,
            360.0,
            -360.0,
            359.999_999_999_999_94,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            1e-300,
            720.5,
        ];
        v.extend((-2_000..2_000).map(|i| i as f64 * 0.371_3));
        for d in v {
            assert_eq!(wrap_deg_360(d).to_bits(), slow(d).to_bits(), "{d:e}");
        }
        assert!(wrap_deg_360(f64::NAN).is_nan());
    }

    #[test]
    fn heading_is_clockwise_from_north() {
        let east = Enu::along_heading(90.0, 10.0);
        assert!((east.east_m - 10.0).abs() < 1e-12 && east.north_m.abs() < 1e-12);
        let v = EnuVelocity {
            east_mps: -1.0,
            north_mps: 0.0,
        };
        assert!((v.course_deg() - 270.0).abs() < 1e-12);
    }

    #[test]
    fn ccw_yaw_rate_turns_heading_left() {
        // Turning left (counter-clockwise) at 10 deg/s for 1 s: heading decreases by 10.
        assert_eq!(heading_change_deg(10.0, 1.0), -10.0);
        assert_eq!(YawSign::ClockwisePositive.to_ccw_dps(3.0), -3.0);
        assert_eq!(YawSign::CounterClockwisePositive.to_ccw_dps(3.0), 3.0);
    }

    #[test]
    fn speed_conversions() {
        assert!((kmh_to_mps(36.0) - 10.0).abs() < 1e-12);
        assert!((knots_to_mps(1.0) - 0.514_444_4).abs() < 1e-6);
    }
}
