//! Percentiles (nearest rank) and how figures are printed.

/// Percentiles of a set of durations, ns.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Summary {
    pub n: usize,
    pub p50: i64,
    pub p90: i64,
    pub p99: i64,
    pub p999: i64,
    pub max: i64,
}

/// Nearest-rank percentile of sorted values.
pub fn percentile(sorted: &[i64], q: f64) -> i64 {
    if sorted.is_empty() {
        return 0;
    }
    let rank = (q * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

/// Sorts `v` and summarises it; `None` when empty.
pub fn summarize(v: &mut [i64]) -> Option<Summary> {
    if v.is_empty() {
        return None;
    }
    v.sort_unstable();
    Some(Summary {
        n: v.len(),
        p50: percentile(v, 0.50),
        p90: percentile(v, 0.90),
        p99: percentile(v, 0.99),
        p999: percentile(v, 0.999),
        max: v[v.len() - 1],
    })
}

/// A duration for a table: microseconds below a millisecond, else milliseconds.
pub fn fmt_ns(ns: i64) -> String {
    let us = ns as f64 / 1e3;
    if us.abs() < 1_000.0 {
        format!("{us:.0} us")
    } else {
        format!("{:.2} ms", us / 1e3)
    }
}

/// The median of a few values (the mean of the middle two for an even count).
pub fn median_f(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_percentiles_of_one_to_a_thousand() {
        let mut v: Vec<i64> = (1..=1000).rev().collect();
        let s = summarize(&mut v).unwrap();
        assert_eq!(
            (s.p50, s.p90, s.p99, s.p999, s.max),
            (500, 900, 990, 999, 1000)
        );
        assert_eq!(summarize(&mut []), None);
        assert_eq!(median_f(&mut [3.0, 1.0, 2.0, 10.0]), 2.5);
    }
}
