//! The machine's own stalls: a thread that does nothing but read the clock and records
//! every gap in its own progress (the vCPU descheduled by the host, interrupts, other
//! work). It spins, so it runs alone, interleaved with the latency runs, never beside them.

use crate::clock::mono_ns;

/// Gaps shorter than this are the loop itself.
pub const GAP_MIN_NS: i64 = 20_000;

#[derive(Clone, Debug, Default)]
pub struct StallReport {
    pub span_ns: i64,
    /// Every gap of at least [`GAP_MIN_NS`], ns.
    pub gaps: Vec<i64>,
}

/// Spins for `duration_ns`.
pub fn measure(duration_ns: i64) -> StallReport {
    let mut gaps = Vec::with_capacity(1 << 20);
    let start = mono_ns();
    let end = start + duration_ns;
    let mut prev = start;
    loop {
        let t = mono_ns();
        let gap = t - prev;
        if gap >= GAP_MIN_NS && gaps.len() < gaps.capacity() {
            gaps.push(gap);
        }
        prev = t;
        if t >= end {
            break;
        }
    }
    StallReport {
        span_ns: prev - start,
        gaps,
    }
}

impl StallReport {
    /// Share of the span lost in gaps.
    pub fn lost_fraction(&self) -> f64 {
        self.gaps.iter().sum::<i64>() as f64 / self.span_ns.max(1) as f64
    }

    pub fn count_over(&self, ns: i64) -> usize {
        self.gaps.iter().filter(|&&g| g > ns).count()
    }

    pub fn max(&self) -> i64 {
        self.gaps.iter().copied().max().unwrap_or(0)
    }

    /// The wait a message arriving at a uniformly random instant would see from this
    /// thread's stalls alone (the rest of the gap it lands in): the `q` quantile.
    /// P(wait > x) = sum over gaps of max(0, g - x) / span.
    pub fn residual_quantile(&self, q: f64) -> i64 {
        let tail = 1.0 - q;
        let exceed = |x: i64| {
            self.gaps.iter().map(|&g| (g - x).max(0)).sum::<i64>() as f64
                / self.span_ns.max(1) as f64
        };
        if exceed(0) <= tail {
            return 0;
        }
        let (mut lo, mut hi) = (0i64, self.max());
        while hi - lo > 1_000 {
            let mid = lo + (hi - lo) / 2;
            if exceed(mid) > tail {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        hi
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn residual_wait_of_one_long_gap() {
        // One 10 ms gap in 1 s: 1 % of instants wait, uniformly 0..10 ms.
        let r = StallReport {
            span_ns: 1_000_000_000,
            gaps: vec![10_000_000],
        };
        assert!((r.lost_fraction() - 0.01).abs() < 1e-12);
        assert_eq!(r.residual_quantile(0.98), 0);
        let p995 = r.residual_quantile(0.995);
        assert!((p995 - 5_000_000).abs() <= 1_000, "{p995}");
    }
}
