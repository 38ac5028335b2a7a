//! The lazily corrected history against the eager rewrite it replaced: the same pushes
//! and corrections, every look-up compared bit for bit.

use super::*;

/// The eager history: every correction rewrites the entries from `since` on at once.
struct Eager {
    entries: VecDeque<HistoryEntry>,
    span_ns: i64,
}

impl Eager {
    fn push(&mut self, e: HistoryEntry) {
        self.entries.push_back(e);
        while let Some(front) = self.entries.front() {
            if e.t.as_ns() - front.t.as_ns() > self.span_ns && self.entries.len() > 2 {
                self.entries.pop_front();
            } else {
                break;
            }
        }
    }

    fn correct(&mut self, since: MonoTime, d_heading_deg: f64, shift: Enu) {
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

    /// As `History::at` was, on the eagerly corrected entries.
    fn at(&self, t: MonoTime) -> Option<HistoryEntry> {
        let mut h = History::new(1e6);
        for e in &self.entries {
            h.push(*e);
        }
        h.at(t)
    }
}

/// Every field's bits (so -0.0 and 0.0 differ, and NaN equals itself).
fn bits(e: &HistoryEntry) -> Vec<u64> {
    let mut v = vec![
        e.t.as_ns() as u64,
        e.gyro_yaw_deg.to_bits(),
        e.raw_int.to_bits(),
        e.rate_sq_int.to_bits(),
        e.wheel_yaw_deg.to_bits(),
        e.odo_raw.to_bits(),
        e.distance_m.to_bits(),
    ];
    v.extend(e.heading_deg.map(f64::to_bits));
    if let Some(p) = e.position {
        v.extend([p.lat_deg.to_bits(), p.lon_deg.to_bits(), p.h_m.to_bits()]);
    }
    v
}

/// A small deterministic generator (no dependency): numbers in [0, 1).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[test]
fn lazy_corrections_read_bit_for_bit_as_the_eager_rewrite() {
    let span_s = 4.0;
    let mut lazy = History::new(span_s);
    let mut eager = Eager {
        entries: VecDeque::new(),
        span_ns: (span_s * 1e9) as i64,
    };
    let mut rng = Lcg(17);
    let (mut lat, mut lon, mut heading) = (37.5, 179.9995, 359.9);
    let mut corrections = 0;
    let mut reads = 0;
    for k in 0..6_000i64 {
        let t = MonoTime::from_ns(k * 10_000_000);
        lat += 1e-6 * (rng.next() - 0.3);
        lon = crate::geodesy::wrap_lon_deg(lon + 2e-6 * rng.next());
        heading = wrap_deg_360(heading + 0.5 * (rng.next() - 0.5));
        // No heading or position at first (before initialisation), as in the navigator.
        let known = k >= 150;
        let e = HistoryEntry {
            t,
            gyro_yaw_deg: k as f64 * 0.01,
            raw_int: k as f64 * 0.5,
            rate_sq_int: k as f64 * 0.25,
            wheel_yaw_deg: -(k as f64) * 0.01,
            odo_raw: k as f64,
            distance_m: k as f64 * 0.1,
            heading_deg: known.then_some(heading),
            position: known.then_some(Geodetic::new(lat, lon, 30.0)),
        };
        lazy.push(e);
        eager.push(e);
        // Corrections of the last 3 s at irregular moments, some in the same sample,
        // some reaching before the oldest entry or after the newest.
        while rng.next() < 0.04 {
            let back_ns = (rng.next() * 5e9) as i64 - 500_000_000;
            let since = MonoTime::from_ns(t.as_ns() - back_ns);
            let d_heading = if rng.next() < 0.5 {
                0.0
            } else {
                4.0 * (rng.next() - 0.5)
            };
            let shift = Enu::new(3.0 * (rng.next() - 0.5), 3.0 * (rng.next() - 0.5));
            lazy.correct(since, d_heading, shift);
            eager.correct(since, d_heading, shift);
            corrections += 1;
        }
        if k % 7 == 0 {
            // Look-ups anywhere in (and just outside) the history, between samples.
            for _ in 0..3 {
                let q = MonoTime::from_ns(t.as_ns() - (rng.next() * 4.5e9) as i64 + 3_000_000);
                let (a, b) = (lazy.at(q), eager.at(q));
                assert_eq!(
                    a.map(|e| bits(&e)),
                    b.map(|e| bits(&e)),
                    "at {q:?}, sample {k}"
                );
                reads += 1;
            }
            assert_eq!(
                lazy.latest().map(|e| bits(&e)),
                eager.entries.back().map(bits)
            );
        }
    }
    assert!(
        corrections > 200 && reads > 2_000,
        "{corrections} corrections, {reads} reads"
    );
    // Only the corrections the entries still need are kept.
    assert!(
        lazy.corrections.len() < 40,
        "{} kept",
        lazy.corrections.len()
    );
    lazy.clear();
    assert!(lazy.at(MonoTime::ZERO).is_none() && lazy.corrections.is_empty());
}
