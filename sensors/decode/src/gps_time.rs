//! A GPS fix's time of validity on the receive clock.
//!
//! A receiver stamps each fix with the UTC of its measurement; gpsdr receives the
//! epoch's first byte some time later on its own clock (monotonic, boot, or a log's).
//! [`ValidityClock`] learns the mapping UTC -> receive clock online:
//!
//! - every satellite fix gives one sample `d = t_receive - utc` (the clock offset plus
//!   that epoch's output latency and transport jitter);
//! - the estimate is a quantile (default the median) of the last
//!   [`ValidityConfig::window`] samples: robust to jitter and to the odd late epoch
//!   (a blocked reader only ever delays), and it follows slow clock drift;
//! - a sample more than [`ValidityConfig::step_threshold`] away from the estimate is an
//!   outlier; [`ValidityConfig::step_confirm`] such samples in a row mean the receive
//!   clock (or the receiver's UTC) stepped, and the window restarts from them.
//!
//! The offset estimate cannot tell the clock offset from the receiver's output latency:
//! both move `d` the same way. The latency is therefore configured per receiver
//! ([`ValidityConfig::latency`], by default 0.2 s: the median latency of the u-blox M8
//! on comma.ai's comma2k19 RAV4 minute, MIT licence: tests/data/rav4 and its
//! LICENSE.comma2k19; each fix arrives 0.18 to 0.24 s after its UTC), and
//!
//! `t_valid = utc + estimate - latency`.
//!
//! The configured latency must be the same statistic of the latency as the estimator's
//! quantile (the median by default).

use std::collections::VecDeque;

use chrono::NaiveDate;
use gpsdr_units::time::{Latency, MonoTime, Span};

use crate::gps_fix::ReceiverFix;

const DAY_NS: i64 = 86_400_000_000_000;

/// How the UTC -> receive-clock offset is estimated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ValidityConfig {
    /// The receiver's output latency: time of validity to first byte out (median).
    pub latency: Latency,
    /// Samples (satellite fixes) the estimate is taken over.
    pub window: usize,
    /// Quantile of the window's samples, 0 (minimum-latency tracking) to 1.
    pub quantile: f64,
    /// A sample this far from the estimate is an outlier.
    pub step_threshold: Span,
    /// Outliers in a row that restart the estimate (a clock step).
    pub step_confirm: u32,
}

/// Where the default latency comes from.
pub const DEFAULT_LATENCY_SOURCE: &str = "u-blox M8 on the comma2k19 RAV4 minute: fixes arrive 0.18 to 0.24 s after their UTC, median 0.20 s";

impl Default for ValidityConfig {
    fn default() -> Self {
        ValidityConfig {
            latency: Latency::new(Span::from_ms(200)).unwrap_or(Latency::NONE),
            window: 30,
            quantile: 0.5,
            step_threshold: Span::from_ms(1000),
            step_confirm: 3,
        }
    }
}

/// What the estimator has seen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ValidityCounts {
    /// Fixes that gave an offset sample.
    pub samples: u64,
    /// Samples set aside as outliers (they are not in the window).
    pub outliers: u64,
    /// Confirmed steps (the window restarted).
    pub steps: u64,
    /// Fixes stamped without a UTC time (no `t_valid`).
    pub no_utc: u64,
}

/// The online UTC -> receive-clock estimator; see the module docs.
#[derive(Clone, Debug)]
pub struct ValidityClock {
    cfg: ValidityConfig,
    window: VecDeque<i64>,
    pending: Vec<i64>,
    estimate: Option<i64>,
    last_date: Option<NaiveDate>,
    /// For fixes without a date: the time-of-day frame's day count and last time.
    tod_days: i64,
    last_tod_ns: Option<i64>,
    counts: ValidityCounts,
}

impl ValidityClock {
    pub fn new(cfg: ValidityConfig) -> Self {
        ValidityClock {
            cfg,
            window: VecDeque::with_capacity(cfg.window.max(1)),
            pending: Vec::new(),
            estimate: None,
            last_date: None,
            tod_days: 0,
            last_tod_ns: None,
            counts: ValidityCounts::default(),
        }
    }

    pub fn config(&self) -> &ValidityConfig {
        &self.cfg
    }

    pub fn counts(&self) -> ValidityCounts {
        self.counts
    }

    /// The current estimate of `t_receive - utc` (clock offset plus latency), in
    /// receive-clock nanoseconds minus Unix nanoseconds.
    pub fn offset(&self) -> Option<Span> {
        self.estimate.map(Span::from_ns)
    }

    /// One offset sample: a fix's UTC (Unix ns) and its first byte's receive time.
    pub fn observe(&mut self, utc_unix_ns: i64, t_receive: MonoTime) {
        let d = t_receive.as_ns() - utc_unix_ns;
        self.counts.samples += 1;
        if let Some(est) = self.estimate
            && (d - est).abs() > self.cfg.step_threshold.as_ns()
        {
            self.counts.outliers += 1;
            // Only outliers that agree with each other make a step.
            if self
                .pending
                .last()
                .is_some_and(|p| (d - p).abs() > self.cfg.step_threshold.as_ns())
            {
                self.pending.clear();
            }
            self.pending.push(d);
            if self.pending.len() >= self.cfg.step_confirm.max(1) as usize {
                self.counts.steps += 1;
                self.window.clear();
                let pending = core::mem::take(&mut self.pending);
                for p in pending {
                    self.push(p);
                }
            }
            return;
        }
        self.pending.clear();
        self.push(d);
    }

    fn push(&mut self, d: i64) {
        if self.window.len() >= self.cfg.window.max(1) {
            self.window.pop_front();
        }
        self.window.push_back(d);
        let mut v: Vec<i64> = self.window.iter().copied().collect();
        v.sort_unstable();
        let q = self.cfg.quantile.clamp(0.0, 1.0);
        let i = ((v.len() - 1) as f64 * q).round() as usize;
        self.estimate = Some(v[i]);
    }

    /// UTC (Unix ns) -> time of validity on the receive clock, once estimated.
    pub fn to_receive_clock(&self, utc_unix_ns: i64) -> Option<MonoTime> {
        let est = self.estimate?;
        Some(MonoTime::from_ns(
            utc_unix_ns + est - self.cfg.latency.span().as_ns(),
        ))
    }

    /// The fix's UTC in Unix ns; without a date, the last date seen (or, if none yet,
    /// a time-of-day frame that counts midnights), so GGA-only streams work too.
    fn utc_ns(&mut self, fix: &ReceiverFix) -> Option<i64> {
        if let Some(date) = fix.utc_date {
            self.last_date = Some(date);
            return fix.utc_unix_ns();
        }
        let time = fix.utc_time?;
        if let Some(date) = self.last_date {
            return date.and_time(time).and_utc().timestamp_nanos_opt();
        }
        let tod = i64::from(fix.time_of_day_ms()?) * 1_000_000
            + i64::from(chrono::Timelike::nanosecond(&time) % 1_000_000);
        if let Some(last) = self.last_tod_ns
            && tod < last - DAY_NS / 2
        {
            self.tod_days += 1;
        }
        self.last_tod_ns = Some(tod);
        Some(self.tod_days * DAY_NS + tod)
    }

    /// Learns from one fix (if it is a satellite fix) and returns its time of validity
    /// on the receive clock (`None` without a UTC time or before the first sample).
    pub fn stamp(&mut self, fix: &ReceiverFix) -> Option<MonoTime> {
        let Some(utc) = self.utc_ns(fix) else {
            self.counts.no_utc += 1;
            return None;
        };
        if fix.is_gps_fix() {
            self.observe(utc, fix.t_receive);
        }
        self.to_receive_clock(utc)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const UTC0: i64 = 1_533_226_488_000_000_000;

    #[test]
    fn median_of_jittered_samples_and_latency_subtracted() {
        let mut c = ValidityClock::new(ValidityConfig::default());
        assert_eq!(c.to_receive_clock(UTC0), None);
        // Receive clock = UTC - 1000 s; latencies 0.18..0.24 s, one epoch 0.9 s late.
        let lat_ms = [180, 200, 240, 190, 900, 210, 200, 220, 185];
        for (k, l) in lat_ms.iter().enumerate() {
            let utc = UTC0 + k as i64 * 1_000_000_000;
            c.observe(
                utc,
                MonoTime::from_ns(utc - 1_000_000_000_000 + l * 1_000_000),
            );
        }
        let latency_est_ms = (c.offset().unwrap().as_ns() + 1_000_000_000_000) / 1_000_000;
        assert_eq!(latency_est_ms, 200, "median of the nine");
        assert_eq!(
            c.to_receive_clock(UTC0),
            Some(MonoTime::from_ns(UTC0 - 1_000_000_000_000))
        );
        assert_eq!(c.counts().outliers, 0, "0.9 s is within the 1 s threshold");
    }

    #[test]
    fn a_clock_step_is_confirmed_then_followed() {
        let mut c = ValidityClock::new(ValidityConfig::default());
        for k in 0..10 {
            let utc = UTC0 + k * 1_000_000_000;
            c.observe(utc, MonoTime::from_ns(utc + 200_000_000));
        }
        // One wild sample is ignored...
        c.observe(
            UTC0 + 10_000_000_000,
            MonoTime::from_ns(UTC0 + 60_000_000_000),
        );
        assert_eq!(c.offset(), Some(Span::from_ms(200)));
        // ...three in a row after a 5 s step are a step.
        for k in 11..14 {
            let utc = UTC0 + k * 1_000_000_000;
            c.observe(utc, MonoTime::from_ns(utc + 5_200_000_000));
        }
        assert_eq!(c.offset(), Some(Span::from_ms(5200)));
        assert_eq!(c.counts().steps, 1);
        assert_eq!(c.counts().outliers, 4);
    }
}
