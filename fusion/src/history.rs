//! A short history of the dead-reckoned state, one entry per gyro sample, so that a
//! GPS fix can be compared with the state *at its time of validity* even though it
//! arrives later (receiver latency, about 0.2 s), and so that window integrals can be
//! taken over exactly the interval between two fixes.

use crate::geodesy::Geodetic;
use crate::time::MonoTime;
use crate::units::{Enu, heading_diff_deg, wrap_deg_360};
use std::collections::VecDeque;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HistoryEntry {
    pub t: MonoTime,
    /// Integral of the corrected yaw rate since start, deg (counter-clockwise, unwrapped).
    /// Never shifted by corrections: differences are pure gyro.
    pub gyro_yaw_deg: f64,
    /// Integral of the raw gyro input since start, input units x s. Filter measurements
    /// take it over an interval with the *current* model (`SF (integral V - V_bias T)`),
    /// so a correction made inside the interval cannot leak into the next measurement.
    pub raw_int: f64,
    /// Integral of the square of the yaw rate under the *nominal* model since start,
    /// (deg/s)^2 x s: with `raw_int` it gives the classifier the mean and standard
    /// deviation of the rate over exactly a filter measurement's interval.
    pub rate_sq_int: f64,
    /// Integral of the rear wheels' yaw rate since start, deg (counter-clockwise).
    pub wheel_yaw_deg: f64,
    /// Integral of the odometer's raw quantity: pulses, or raw wheel speed x s.
    pub odo_raw: f64,
    /// Signed distance travelled since start, m.
    pub distance_m: f64,
    /// Heading, deg clockwise from north (if known).
    pub heading_deg: Option<f64>,
    pub position: Option<Geodetic>,
}

#[derive(Clone, Debug)]
pub struct History {
    entries: VecDeque<HistoryEntry>,
    span_ns: i64,
}

impl History {
    pub fn new(span_s: f64) -> Self {
        History {
            entries: VecDeque::new(),
            span_ns: (span_s * 1e9) as i64,
        }
    }

    pub fn push(&mut self, e: HistoryEntry) {
        self.entries.push_back(e);
        while let Some(front) = self.entries.front() {
            if e.t.as_ns() - front.t.as_ns() > self.span_ns && self.entries.len() > 2 {
                self.entries.pop_front();
            } else {
                break;
            }
        }
    }

    pub fn latest(&self) -> Option<&HistoryEntry> {
        self.entries.back()
    }

    /// True if `t` lies within the history (between its oldest and newest entries).
    pub fn covers(&self, t: MonoTime) -> bool {
        matches!((self.entries.front(), self.entries.back()), (Some(a), Some(b)) if a.t <= t && t <= b.t)
    }

    /// The state at `t`, linearly interpolated between the two entries around it;
    /// clamped to the oldest or newest entry outside the history.
    pub fn at(&self, t: MonoTime) -> Option<HistoryEntry> {
        let n = self.entries.len();
        if n == 0 {
            return None;
        }
        let i = self.entries.partition_point(|e| e.t <= t);
        if i == 0 {
            return self.entries.front().copied();
        }
        if i == n {
            return self.entries.back().copied();
        }
        let (a, b) = (self.entries[i - 1], self.entries[i]);
        let span = (b.t - a.t).as_ns();
        if span <= 0 {
            return Some(b);
        }
        let f = (t - a.t).as_ns() as f64 / span as f64;
        let lerp = |x: f64, y: f64| x + f * (y - x);
        let heading_deg = match (a.heading_deg, b.heading_deg) {
            (Some(x), Some(y)) => Some(wrap_deg_360(x + f * heading_diff_deg(y, x))),
            (_, y) => y,
        };
        let position = match (a.position, b.position) {
            (Some(p), Some(q)) => Some(Geodetic {
                lat_deg: lerp(p.lat_deg, q.lat_deg),
                lon_deg: p.lon_deg + f * crate::geodesy::wrap_lon_deg(q.lon_deg - p.lon_deg),
                h_m: lerp(p.h_m, q.h_m),
            }),
            (_, q) => q,
        };
        Some(HistoryEntry {
            t,
            gyro_yaw_deg: lerp(a.gyro_yaw_deg, b.gyro_yaw_deg),
            raw_int: lerp(a.raw_int, b.raw_int),
            rate_sq_int: lerp(a.rate_sq_int, b.rate_sq_int),
            wheel_yaw_deg: lerp(a.wheel_yaw_deg, b.wheel_yaw_deg),
            odo_raw: lerp(a.odo_raw, b.odo_raw),
            distance_m: lerp(a.distance_m, b.distance_m),
            heading_deg,
            position,
        })
    }

    /// Apply a correction to the entries from `since` on: heading by `d_heading_deg`,
    /// position by `shift` (ENU metres), so later look-ups see the corrected past. Older
    /// entries keep their heading and position (only their integrals are still used).
    pub fn correct(&mut self, since: MonoTime, d_heading_deg: f64, shift: Enu) {
        let first = self.entries.partition_point(|e| e.t < since);
        for e in self.entries.range_mut(first..) {
            if let Some(h) = e.heading_deg.as_mut() {
                *h = wrap_deg_360(*h + d_heading_deg);
            }
            if let Some(p) = e.position.as_mut() {
                let mut t = crate::geodesy::GeoTrack::new(*p, 0.0);
                t.shift(shift);
                *p = t.position;
            }
        }
    }

    pub fn clear(&mut self) {
        self.entries.clear();
    }
}
