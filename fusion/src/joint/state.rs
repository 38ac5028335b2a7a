//! The joint filter's state, its covariance and its propagation per window.

use super::smoother::SmootherLog;
use crate::heading_filter::HeadingNoise;
use crate::units::Enu;
use nalgebra::{Matrix2, SMatrix, SVector, Vector2};

/// Number of error states.
pub const N: usize = 10;
pub const PE: usize = 0;
pub const PN: usize = 1;
/// Yaw-angle error, deg.
pub const TH: usize = 2;
pub const SF: usize = 3;
pub const BI: usize = 4;
/// Odometer scale error.
pub const K: usize = 5;
pub const GE: usize = 6;
pub const GN: usize = 7;
/// Error of the antenna's estimated distance ahead of the rear axle, m.
pub const AR: usize = 8;
/// The yaw-angle error at the window's start (the clone).
pub const CL: usize = 9;
/// The antenna's distance ahead of the rear axle before any fix, m: 0 +- 2 m, the prior
/// the course smoothing's lever arm is learnt with (`noise_learning/course_smoothing.rs`):
/// a receiver on the dashboard or the roof sits between the axles, within 2 m of the
/// rear one's point ahead or behind for most cars.
pub const ANTENNA_PRIOR_SIGMA_M: f64 = 2.0;

pub type Mat = SMatrix<f64, N, N>;
pub type Vect = SVector<f64, N>;

/// The process noise of the joint filter. The gyro's is the heading filter's
/// ([`HeadingNoise`], learnt online as the cascade learns it); the odometer scale's and
/// the position's random walk are the configured ones (`NavConfig`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointNoise {
    pub heading: HeadingNoise,
    /// Odometer scale random walk, scale units/sqrt(s).
    pub odo_scale_random_walk_per_rt_s: f64,
    /// Position random walk per metre travelled (slip, grade), m^2/m.
    pub position_random_walk_m2_per_m: f64,
}

/// The GPS position error's correlated part: a first-order Gauss-Markov process of
/// correlation time `tau_s` and sigma `sigma_m` per axis (at the current HDOP), from the
/// learnt GPS position noise (`noise_learning/gps_position.rs`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GpsErrorModel {
    pub tau_s: f64,
    pub sigma_m: f64,
}

/// What the dead-reckoning steps since the last propagation add up to. A step of `dd`
/// metres along heading `h` at `tau` seconds after the propagation adds
/// `g (d_yaw0 + d_sf iv(tau) - SF tau d_bias + w(tau)) + gk d_scale` to the position
/// error, with `g = -dd (pi/180) [cos h, -sin h]` and `gk = (dd / scale) [sin h, cos h]`
/// (the cascade's coupling, `error_coupling.rs`); summed over the window these are the
/// transition's position rows, and `m` the double sum `g_i g_j' min(tau_i, tau_j)` the
/// gyro's white noise puts into the position.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pending {
    /// Time since the last propagation, s.
    pub t_s: f64,
    /// `integral (V - V_bias) dt` since the last propagation, input units x s.
    pub iv: f64,
    /// Distance driven since, m (unsigned).
    pub dist_m: f64,
    a: Vector2<f64>,
    b: Vector2<f64>,
    c: Vector2<f64>,
    d: Vector2<f64>,
    m: Matrix2<f64>,
}

impl Default for Pending {
    fn default() -> Self {
        Pending {
            t_s: 0.0,
            iv: 0.0,
            dist_m: 0.0,
            a: Vector2::zeros(),
            b: Vector2::zeros(),
            c: Vector2::zeros(),
            d: Vector2::zeros(),
            m: Matrix2::zeros(),
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct JointFilter {
    /// Covariance of the 10 error states (module docs).
    pub p: Mat,
    pub(super) pending: Pending,
    /// The estimated GPS position error (ENU m): fixes are used less it. Its error is
    /// states 6 and 7; it decays with the Gauss-Markov correlation time.
    pub(super) gps_error: Vector2<f64>,
    pub(super) gps_model: GpsErrorModel,
    /// The antenna's estimated distance ahead of the rear axle (the dead reckoning's
    /// point), m: fixes are compared with the dead reckoning carried there. Its error is
    /// state 8.
    pub(super) antenna_m: f64,
    /// The clone holds the yaw error at the last window close.
    pub(super) clone_valid: bool,
    /// The sum of (yaw correction - clone correction) fed back since the clone: the
    /// nominal yaw's change over the window less the gyro's (the measurement's part).
    pub(super) clone_offset_deg: f64,
    /// Time of the clone and of the last propagation, s (the gyro's clock).
    pub(super) clone_t_s: f64,
    pub(super) t_s: f64,
    /// What the filter does, for the smoother ([`super::smoother`]), when asked for.
    pub(super) log: Option<SmootherLog>,
}

impl JointFilter {
    /// Initial sigmas: heading (deg), gyro scale (deg/s per unit), gyro bias (units),
    /// odometer scale, position (m); the GPS error model's prior.
    pub fn new(
        sigma_heading_deg: f64,
        sigma_sf: f64,
        sigma_bias_units: f64,
        sigma_scale: f64,
        sigma_position_m: f64,
        gps: GpsErrorModel,
    ) -> Self {
        let mut d = Vect::zeros();
        d[PE] = sigma_position_m.powi(2);
        d[PN] = sigma_position_m.powi(2);
        d[TH] = sigma_heading_deg.powi(2);
        d[SF] = sigma_sf.powi(2);
        d[BI] = sigma_bias_units.powi(2);
        d[K] = sigma_scale.powi(2);
        d[GE] = gps.sigma_m.powi(2);
        d[GN] = gps.sigma_m.powi(2);
        d[AR] = ANTENNA_PRIOR_SIGMA_M.powi(2);
        d[CL] = sigma_heading_deg.powi(2);
        let mut p = Mat::from_diagonal(&d);
        p[(TH, CL)] = d[TH];
        p[(CL, TH)] = d[TH];
        JointFilter {
            p,
            pending: Pending::default(),
            gps_error: Vector2::zeros(),
            gps_model: gps,
            antenna_m: 0.0,
            clone_valid: false,
            clone_offset_deg: 0.0,
            clone_t_s: 0.0,
            t_s: 0.0,
            log: None,
        }
    }

    /// Log from now on what the smoother needs ([`super::smoother`]): a recorded drive.
    pub fn record_for_smoothing(&mut self) {
        self.log.get_or_insert_with(SmootherLog::default);
    }

    /// The log so far, with the covariance now as its end (`None` if not recording).
    pub fn take_smoother_log(&mut self) -> Option<SmootherLog> {
        let mut log = self.log.take()?;
        log.p_end = Some(self.p);
        Some(log)
    }

    /// A pose is made now (the smoother corrects it).
    pub fn log_pose(&mut self) {
        if let Some(l) = self.log.as_mut() {
            l.pose(self.t_s);
        }
    }

    /// The covariance now, to log a change of it: only while the smoother's log is on
    /// (no copy otherwise).
    fn p_if_logging(&self) -> Option<Mat> {
        self.log.as_ref().map(|_| self.p)
    }

    /// The covariance was `before` at `t0_s` and is `P = Phi before Phi' + Q` now.
    fn log_transition(&mut self, t0_s: f64, phi: &Mat, before: Option<Mat>) {
        if let (Some(l), Some(b)) = (self.log.as_mut(), before) {
            l.transition(t0_s, self.t_s, phi, &b, &self.p);
        }
    }

    /// A change of the covariance at this instant with `Phi` the identity but for
    /// `rows`, which are zero (a reset: the new error is independent of the old).
    fn log_reset(&mut self, rows: &[usize], before: Option<Mat>) {
        if before.is_some() {
            let mut phi = Mat::identity();
            for &r in rows {
                phi[(r, r)] = 0.0;
            }
            self.log_transition(self.t_s, &phi, before);
        }
    }

    /// One gyro sample's interval of `dt_s` (`v_units` = V - V_bias over it) and the
    /// dead-reckoning step of `distance_m` along `heading_deg` made in it.
    pub fn dr_step(
        &mut self,
        dt_s: f64,
        v_units: f64,
        distance_m: f64,
        heading_deg: f64,
        scale: f64,
    ) {
        let q = &mut self.pending;
        // The step's midpoint.
        let tau = q.t_s + 0.5 * dt_s;
        let iv = q.iv + 0.5 * v_units * dt_s;
        q.t_s += dt_s;
        q.iv += v_units * dt_s;
        self.t_s += dt_s;
        if distance_m == 0.0 {
            return;
        }
        let (s, c) = heading_deg.to_radians().sin_cos();
        let g = Vector2::new(c, -s) * (-distance_m * std::f64::consts::PI / 180.0);
        let scale = if scale.abs() > 1e-12 { scale } else { 1e-12 };
        let gk = Vector2::new(s, c) * (distance_m / scale);
        q.m += g * g.transpose() * tau + g * q.c.transpose() + q.c * g.transpose();
        q.a += g;
        q.b += g * iv;
        q.c += g * tau;
        q.d += gk;
        q.dist_m += distance_m.abs();
    }

    /// Propagate the covariance over the steps since the last propagation. `i_sf` is
    /// the best estimate of the *true* `integral (V - V_bias,true) dt` over them (the
    /// cascade's decision 6: 0 in stop and straight windows, the GPS yaw change over SF
    /// where the course gives it); `None` takes the gyro's own.
    pub fn propagate(&mut self, i_sf: Option<f64>, sf: f64, noise: &JointNoise) {
        let q = std::mem::take(&mut self.pending);
        if q.t_s <= 0.0 && q.dist_m == 0.0 {
            return;
        }
        let t = q.t_s;
        let i_true = i_sf.unwrap_or(q.iv);
        // The true integral's difference from the gyro's is a constant rate over the
        // interval (the bias error): the position's scale column moves with it.
        let b = if t > 0.0 {
            q.b + q.c * ((i_true - q.iv) / t)
        } else {
            q.b
        };
        let mut phi = Mat::identity();
        phi[(TH, SF)] = i_true;
        phi[(TH, BI)] = -sf * t;
        for r in 0..2 {
            phi[(r, TH)] = q.a[r];
            phi[(r, SF)] = b[r];
            phi[(r, BI)] = -sf * q.c[r];
            phi[(r, K)] = q.d[r];
        }
        let gm = &self.gps_model;
        let fade = if gm.tau_s > 0.0 {
            (-t / gm.tau_s).exp()
        } else {
            0.0
        };
        phi[(GE, GE)] = fade;
        phi[(GN, GN)] = fade;
        self.gps_error *= fade;
        let n = &noise.heading;
        let arw2 = n.gyro_noise_dps_rt_hz.powi(2);
        let mut qm = Mat::zeros();
        qm[(TH, TH)] = arw2 * t;
        qm[(SF, SF)] = n.sf_random_walk_per_rt_s.powi(2) * t;
        qm[(BI, BI)] = n.bias_random_walk_units_per_rt_s.powi(2) * t;
        qm[(K, K)] = noise.odo_scale_random_walk_per_rt_s.powi(2) * t;
        let rw = noise.position_random_walk_m2_per_m * q.dist_m;
        for r in 0..2 {
            for c in 0..2 {
                qm[(r, c)] = arw2 * q.m[(r, c)];
            }
            qm[(r, r)] += rw;
            qm[(r, TH)] = arw2 * q.c[r];
            qm[(TH, r)] = arw2 * q.c[r];
        }
        let gps_q = (1.0 - fade * fade) * gm.sigma_m.powi(2);
        qm[(GE, GE)] = gps_q;
        qm[(GN, GN)] = gps_q;
        let before = self.p_if_logging();
        self.p = phi * self.p * phi.transpose() + qm;
        crate::kalman::symmetrise(&mut self.p);
        self.log_transition(self.t_s - t, &phi, before);
    }

    /// The yaw error now becomes the clone: the start of the next window.
    pub fn take_clone(&mut self) {
        let before = self.p_if_logging();
        let row = self.p.row(TH).into_owned();
        self.p.set_row(CL, &row);
        let col = self.p.column(TH).into_owned();
        self.p.set_column(CL, &col);
        self.p[(CL, CL)] = self.p[(TH, TH)];
        self.clone_valid = true;
        self.clone_offset_deg = 0.0;
        self.clone_t_s = self.t_s;
        if before.is_some() {
            let mut phi = Mat::identity();
            phi[(CL, CL)] = 0.0;
            phi[(CL, TH)] = 1.0;
            self.log_transition(self.t_s, &phi, before);
        }
    }

    /// The window's yaw change is unknown (a gyro gap, a heading reset): no clone.
    pub fn invalidate_clone(&mut self) {
        self.clone_valid = false;
    }

    /// The time since the clone, s, and since the last propagation.
    pub fn since_clone_s(&self) -> f64 {
        self.t_s - self.clone_t_s
    }

    pub fn pending(&self) -> &Pending {
        &self.pending
    }

    /// The GPS error model for what comes next (the learnt correlation time and sigma at
    /// the current HDOP).
    pub fn set_gps_model(&mut self, m: GpsErrorModel) {
        if m.tau_s.is_finite() && m.sigma_m.is_finite() && m.sigma_m >= 0.0 {
            self.gps_model = m;
        }
    }

    /// The antenna's estimated distance ahead of the rear axle, m.
    pub fn antenna_m(&self) -> f64 {
        self.antenna_m
    }

    /// The estimated GPS position error, ENU m.
    pub fn gps_error(&self) -> Enu {
        Enu::new(self.gps_error[0], self.gps_error[1])
    }

    /// A heading adopted from an absolute reference with `sigma_deg`: independent of
    /// everything before.
    pub fn reset_heading(&mut self, sigma_deg: f64) {
        let before = self.p_if_logging();
        for i in 0..N {
            self.p[(TH, i)] = 0.0;
            self.p[(i, TH)] = 0.0;
        }
        self.p[(TH, TH)] = sigma_deg.powi(2);
        self.invalidate_clone();
        self.log_reset(&[TH], before);
    }

    /// The position was set to a fix whose error is white `sigma_white_m` plus the
    /// correlated part of the GPS model: the dead reckoning's error is then that fix's
    /// error, and the GPS error state's is minus its correlated part (the estimate is 0).
    pub fn reset_position(&mut self, sigma_white_m: f64) {
        let s2 = self.gps_model.sigma_m.powi(2);
        let before = self.p_if_logging();
        for i in 0..N {
            for r in [PE, PN, GE, GN] {
                self.p[(r, i)] = 0.0;
                self.p[(i, r)] = 0.0;
            }
        }
        for (pi, gi) in [(PE, GE), (PN, GN)] {
            self.p[(pi, pi)] = s2 + sigma_white_m.powi(2);
            self.p[(gi, gi)] = s2;
            self.p[(pi, gi)] = -s2;
            self.p[(gi, pi)] = -s2;
        }
        self.gps_error = Vector2::zeros();
        self.log_reset(&[PE, PN, GE, GN], before);
    }

    /// The bias variance times `factor` (at least 1), as process noise.
    pub fn widen_bias(&mut self, factor: f64) {
        if factor.is_finite() && factor > 1.0 {
            let before = self.p_if_logging();
            self.p[(BI, BI)] *= factor;
            self.log_reset(&[], before);
        }
    }

    /// Set the bias variance (a warm start's stored sigma), units^2.
    pub fn set_bias_var(&mut self, var: f64) {
        let before = self.p_if_logging();
        for i in 0..N {
            self.p[(BI, i)] = 0.0;
            self.p[(i, BI)] = 0.0;
        }
        self.p[(BI, BI)] = var;
        self.log_reset(&[BI], before);
    }

    /// A gyro gap: the heading is uncertain by `var_deg2` more.
    pub fn add_heading_var(&mut self, var_deg2: f64) {
        let before = self.p_if_logging();
        self.p[(TH, TH)] += var_deg2;
        self.log_reset(&[], before);
        self.invalidate_clone();
    }

    pub fn bias_sigma_units(&self) -> f64 {
        self.p[(BI, BI)].max(0.0).sqrt()
    }

    pub fn heading_sigma_deg(&self) -> f64 {
        self.p[(TH, TH)].max(0.0).sqrt()
    }

    /// The heading sigma with the steps since the last propagation, deg.
    pub fn heading_sigma_now_deg(&self, sf: f64, noise: &JointNoise) -> f64 {
        let q = &self.pending;
        let row = [(TH, 1.0), (SF, q.iv), (BI, -sf * q.t_s)];
        let mut var = noise.heading.gyro_noise_dps_rt_hz.powi(2) * q.t_s;
        for &(i, ri) in &row {
            for &(j, rj) in &row {
                var += ri * self.p[(i, j)] * rj;
            }
        }
        var.max(0.0).sqrt()
    }

    /// The position covariance with the steps since the last propagation, m^2.
    pub fn position_cov_now(&self, sf: f64, noise: &JointNoise) -> Matrix2<f64> {
        let q = &self.pending;
        // Only the position rows of the transition: over position, yaw, scale, bias
        // and the odometer (the GPS states and the clone do not move the position).
        let cols = [PE, PN, TH, SF, BI, K];
        let mut rows = [[0.0; 6]; 2];
        for (r, row) in rows.iter_mut().enumerate() {
            *row = [
                if r == 0 { 1.0 } else { 0.0 },
                if r == 1 { 1.0 } else { 0.0 },
                q.a[r],
                q.b[r],
                -sf * q.c[r],
                q.d[r],
            ];
        }
        // rows P: two 6-vectors, then their products with the rows.
        let mut rp = [[0.0; 6]; 2];
        for (r, out_r) in rp.iter_mut().enumerate() {
            for (j, &cj) in cols.iter().enumerate() {
                let mut v = 0.0;
                for (i, &ci) in cols.iter().enumerate() {
                    v += rows[r][i] * self.p[(ci, cj)];
                }
                out_r[j] = v;
            }
        }
        let dot = |a: &[f64; 6], b: &[f64; 6]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        let off = dot(&rp[0], &rows[1]);
        let mut out = Matrix2::new(dot(&rp[0], &rows[0]), off, off, dot(&rp[1], &rows[1]));
        let arw2 = noise.heading.gyro_noise_dps_rt_hz.powi(2);
        out += q.m * arw2 + Matrix2::identity() * (noise.position_random_walk_m2_per_m * q.dist_m);
        out[(1, 0)] = out[(0, 1)];
        out
    }
}
