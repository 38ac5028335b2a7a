//! Does a car's rear-wheel differential yaw rate agree with its yaw-rate sensor?
//!
//! `(v_rr - v_rl) / track` (counter-clockwise) against the decoded gyro and the
//! folder's truth, over windows of a fixed length: each window's mean rate is the
//! change of the signal's trapezoid integral over the window divided by its length, so
//! no sample is counted twice and frames at different rates compare fairly. Fitted by
//! least squares as
//!
//! ```text
//! wheel = scale * reference + mismatch * v        (deg/s)
//! ```
//!
//! where the reference is the truth's course rate, or the gyro less its bias (its mean
//! difference from the truth over the drive), and `v` is the window's mean rear-axle
//! speed: a left/right rolling-radius mismatch
//! `e` reads `e v / track` rad/s of yaw that is not there, so `mismatch` (deg/s per m/s)
//! is `e / track` in degrees. The effective track is `track * scale`. docs/ACCURACY.md
//! ("The rear wheels as a yaw reference") has the method and the RAV4's figures.

use gpsdr_decode::can_mapping::CanSample;
use gpsdr_decode::drive_folder::{DriveConfig, DriveError, DriveFolder, DriveInput};
use gpsdr_decode::truth::TruthRow;
use std::path::Path;

/// A least-squares fit `y = scale x + mismatch v`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelFit {
    pub scale: f64,
    /// deg/s per m/s of speed.
    pub mismatch_dps_per_mps: f64,
    /// RMS of the residuals, deg/s.
    pub residual_rms_dps: f64,
    /// Pearson correlation of the wheel rate with the reference rate.
    pub correlation: f64,
    pub windows: usize,
}

/// The agreement figures for one window length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelYawAgreement {
    pub window_s: f64,
    /// Against the gyro (the decoded yaw rate less `gyro_bias_dps`).
    pub vs_gyro: WheelFit,
    /// Against the truth's course rate.
    pub vs_truth: WheelFit,
    /// The fit against the gyro, residuals over the windows where the truth turns at
    /// 0.3 deg/s or more, and under it: (rms, windows).
    pub turning: (f64, usize),
    pub straight: (f64, usize),
    /// The gyro's offset against the truth over the drive (its bias), deg/s.
    pub gyro_bias_dps: f64,
    /// Rear-left/right radius mismatch implied by `vs_truth`, relative (negative: the
    /// right wheel reads slower).
    pub radius_mismatch_rel: f64,
    /// The smallest step of `v_rr - v_rl` seen, as a yaw rate, deg/s (the quantum).
    pub quantum_dps: f64,
    /// Frame noise of the differential yaw rate: the standard deviation of consecutive
    /// differences over sqrt 2, deg/s.
    pub frame_sd_dps: f64,
    /// Mean rear-axle speed, m/s.
    pub mean_speed_mps: f64,
}

#[derive(Debug, thiserror::Error)]
pub enum WheelCheckError {
    #[error(transparent)]
    Drive(#[from] DriveError),
    #[error("the drive needs {0} for the wheel check")]
    Missing(&'static str),
}

/// A signal's trapezoid integral at its sample times.
struct Integral {
    t: Vec<f64>,
    cum: Vec<f64>,
}

impl Integral {
    fn new(samples: &[(f64, f64)]) -> Self {
        let mut cum = Vec::with_capacity(samples.len());
        let mut acc = 0.0;
        for (i, &(t, v)) in samples.iter().enumerate() {
            if i > 0 {
                let (t0, v0) = samples[i - 1];
                acc += 0.5 * (v + v0) * (t - t0);
            }
            cum.push(acc);
        }
        Integral {
            t: samples.iter().map(|s| s.0).collect(),
            cum,
        }
    }

    fn at(&self, t: f64) -> f64 {
        let i = self.t.partition_point(|&x| x <= t);
        if i == 0 {
            return self.cum[0];
        }
        if i >= self.t.len() {
            return self.cum[self.cum.len() - 1];
        }
        let f = (t - self.t[i - 1]) / (self.t[i] - self.t[i - 1]);
        self.cum[i - 1] + f * (self.cum[i] - self.cum[i - 1])
    }

    fn mean(&self, a: f64, b: f64) -> f64 {
        (self.at(b) - self.at(a)) / (b - a)
    }
}

fn correlation(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    let syy: f64 = y.iter().map(|b| (b - my).powi(2)).sum();
    sxy / (sxx * syy).sqrt()
}

/// Fit `y = s x + m v` (no constant: a radius mismatch reads nothing at rest); also
/// return the residuals.
fn fit(x: &[f64], v: &[f64], y: &[f64]) -> Option<(WheelFit, Vec<f64>)> {
    let (mut sxx, mut sxv, mut svv, mut sxy, mut svy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for i in 0..y.len() {
        sxx += x[i] * x[i];
        sxv += x[i] * v[i];
        svv += v[i] * v[i];
        sxy += x[i] * y[i];
        svy += v[i] * y[i];
    }
    let det = sxx * svv - sxv * sxv;
    if y.len() < 3 || det.abs() < 1e-12 {
        return None;
    }
    let s = (svv * sxy - sxv * svy) / det;
    let m = (sxx * svy - sxv * sxy) / det;
    let res: Vec<f64> = (0..y.len()).map(|i| y[i] - (s * x[i] + m * v[i])).collect();
    let rms = (res.iter().map(|r| r * r).sum::<f64>() / res.len() as f64).sqrt();
    Some((
        WheelFit {
            scale: s,
            mismatch_dps_per_mps: m,
            residual_rms_dps: rms,
            correlation: correlation(x, y),
            windows: y.len(),
        },
        res,
    ))
}

fn rms_of(res: &[f64], keep: impl Iterator<Item = bool>) -> (f64, usize) {
    let sel: Vec<f64> = res
        .iter()
        .zip(keep)
        .filter(|(_, k)| *k)
        .map(|(r, _)| *r)
        .collect();
    let n = sel.len();
    let rms = (sel.iter().map(|r| r * r).sum::<f64>() / n.max(1) as f64).sqrt();
    (rms, n)
}

/// The drive's yaw-rate samples, the rear wheels' differential yaw rate and mean speed
/// (`(t_s, value)`), and the rear speed differences, m/s.
struct WheelSeries {
    gyro: Vec<(f64, f64)>,
    wheel: Vec<(f64, f64)>,
    speed: Vec<(f64, f64)>,
    diffs_mps: Vec<f64>,
}

fn wheel_series(folder: &DriveFolder, track_m: f64) -> Result<WheelSeries, WheelCheckError> {
    let mut s = WheelSeries {
        gyro: Vec::new(),
        wheel: Vec::new(),
        speed: Vec::new(),
        diffs_mps: Vec::new(),
    };
    for input in folder.inputs(DriveConfig::default())? {
        let DriveInput::Can { sample, .. } = input? else {
            continue;
        };
        match sample {
            CanSample::YawRate {
                t,
                yaw_rate_ccw_dps,
            } => s.gyro.push((t.as_secs_f64(), yaw_rate_ccw_dps)),
            CanSample::WheelSpeeds {
                t,
                speed_mps: [_, _, Some(rl), Some(rr)],
            } => {
                let t = t.as_secs_f64();
                s.diffs_mps.push(rr - rl);
                s.wheel.push((t, ((rr - rl) / track_m).to_degrees()));
                s.speed.push((t, 0.5 * (rl + rr)));
            }
            _ => {}
        }
    }
    Ok(s)
}

/// The truth's counter-clockwise heading, unwrapped: `(t_s, yaw_deg)`.
fn unwrapped_truth_yaw(truth: &[TruthRow]) -> Vec<(f64, f64)> {
    let mut heading = Vec::new();
    let mut prev: Option<(f64, f64)> = None;
    for r in truth {
        let Some(h) = r.heading_deg else { continue };
        let yaw = match prev {
            Some((raw, un)) => un - ((h - raw + 540.0).rem_euclid(360.0) - 180.0),
            None => -h,
        };
        prev = Some((h, yaw));
        heading.push((r.t_s, yaw));
    }
    heading
}

/// The smallest step between distinct rear speed differences (the wheel speeds'
/// quantum), m/s.
fn quantum_of(diffs_mps: &[f64]) -> f64 {
    let mut steps: Vec<f64> = diffs_mps.to_vec();
    steps.sort_by(f64::total_cmp);
    steps.dedup_by(|x, y| (*x - *y).abs() < 1e-9);
    steps
        .windows(2)
        .map(|s| s[1] - s[0])
        .fold(f64::INFINITY, f64::min)
}

/// Consecutive differences / sqrt 2: the frames' own noise, not the car's turning.
fn frame_sd_of(wheel: &[(f64, f64)]) -> f64 {
    (wheel
        .windows(2)
        .map(|p| (p[1].1 - p[0].1).powi(2))
        .sum::<f64>()
        / (2.0 * (wheel.len() - 1) as f64))
        .sqrt()
}

/// Measure the agreement on the folder at `dir` with a nominal rear track `track_m`.
pub fn measure(
    dir: &Path,
    track_m: f64,
    window_s: f64,
) -> Result<WheelYawAgreement, WheelCheckError> {
    let folder = DriveFolder::open(dir)?;
    let WheelSeries {
        gyro,
        wheel,
        speed,
        diffs_mps,
    } = wheel_series(&folder, track_m)?;
    let truth = folder
        .truth()?
        .ok_or(WheelCheckError::Missing("truth.csv"))?;
    if gyro.len() < 2 || wheel.len() < 2 {
        return Err(WheelCheckError::Missing(
            "yaw-rate and rear wheel-speed samples",
        ));
    }
    let heading = unwrapped_truth_yaw(&truth);
    if heading.len() < 2 {
        return Err(WheelCheckError::Missing("truth headings"));
    }
    let (ig, iw, iv) = (
        Integral::new(&gyro),
        Integral::new(&wheel),
        Integral::new(&speed),
    );
    let t0 = gyro[0].0.max(wheel[0].0).max(heading[0].0);
    let t1 = gyro[gyro.len() - 1]
        .0
        .min(wheel[wheel.len() - 1].0)
        .min(heading[heading.len() - 1].0);
    let heading_at = |t: f64| {
        let i = heading
            .partition_point(|h| h.0 <= t)
            .clamp(1, heading.len() - 1);
        let (a, b) = (heading[i - 1], heading[i]);
        a.1 + (t - a.0) / (b.0 - a.0) * (b.1 - a.1)
    };
    let (mut g, mut w, mut v, mut tr) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut a = t0;
    while a + window_s <= t1 {
        let b = a + window_s;
        g.push(ig.mean(a, b));
        w.push(iw.mean(a, b));
        v.push(iv.mean(a, b));
        tr.push((heading_at(b) - heading_at(a)) / window_s);
        a = b;
    }
    let n = g.len() as f64;
    let gyro_bias_dps = g.iter().zip(&tr).map(|(a, b)| a - b).sum::<f64>() / n;
    let g: Vec<f64> = g.iter().map(|x| x - gyro_bias_dps).collect();
    let too_few = || WheelCheckError::Missing("at least three windows that differ");
    let (vs_gyro, res) = fit(&g, &v, &w).ok_or_else(too_few)?;
    let (vs_truth, _) = fit(&tr, &v, &w).ok_or_else(too_few)?;
    Ok(WheelYawAgreement {
        window_s,
        vs_gyro,
        vs_truth,
        turning: rms_of(&res, tr.iter().map(|r| r.abs() >= 0.3)),
        straight: rms_of(&res, tr.iter().map(|r| r.abs() < 0.3)),
        gyro_bias_dps,
        radius_mismatch_rel: vs_truth.mismatch_dps_per_mps.to_radians() * track_m,
        quantum_dps: (quantum_of(&diffs_mps) / track_m).to_degrees(),
        frame_sd_dps: frame_sd_of(&wheel),
        mean_speed_mps: v.iter().sum::<f64>() / n,
    })
}
