//! The navigator's side of the joint estimator ([`crate::joint`]): what the cascade's
//! three filters would be asked, asked of the one joint filter instead, and its
//! corrections fed back into the gyro model, the odometer scale, the heading and the
//! position.

use super::*;
use crate::joint::{GpsErrorModel, JointCorrection, JointFilter, JointNoise};

/// The GPS position error's correlation time before the learner has fitted one, s: a
/// consumer receiver's error is correlated over 30 to 100 s (multipath, atmosphere,
/// satellite geometry; issue 5), and 60 s is the middle of the learner's grid
/// (`noise_learning/gps_position.rs`). Replaced by the learnt one as soon as it exists.
pub(super) const GPS_TAU_PRIOR_S: f64 = 60.0;
/// The white (fix-to-fix) part of the GPS position sigma before it is learnt, as a
/// share of the whole: a receiver's fix-to-fix noise is decimetres (carrier-smoothed
/// code), its error metres, so with the configured `correlated_fraction` of 1 the white
/// part would be 0. One tenth of the sigma (1 % of the variance) keeps R positive and
/// says the fixes' jitter is small against their slow error. Replaced by the learnt
/// split (the variogram's white part) once fitted.
const GPS_WHITE_SHARE_FLOOR: f64 = 0.1;

impl Navigator {
    /// The joint filter for `cfg`, or `None` for the cascade.
    pub(super) fn joint_for(cfg: &NavConfig) -> Option<JointFilter> {
        if cfg.estimator != crate::config::Estimator::Joint {
            return None;
        }
        let g = cfg.gyro.model;
        let scale = cfg.odometer.kind.nominal_scale();
        Some(JointFilter::new(
            180.0,
            cfg.gyro.sf_sigma_rel * g.sf_dps_per_unit,
            cfg.gyro.bias_sigma_dps / g.sf_dps_per_unit,
            cfg.odometer.scale_sigma_rel * scale,
            10.0,
            GpsErrorModel {
                tau_s: GPS_TAU_PRIOR_S,
                sigma_m: cfg.gps.uere_m * cfg.gps.correlated_fraction,
            },
        ))
    }

    /// Log what the fixed-interval smoother needs from now on (a recorded drive; the
    /// joint estimator only, [`crate::joint::smoother`]). `false` with the cascade.
    pub fn record_for_smoothing(&mut self) -> bool {
        match self.joint.as_mut() {
            Some(j) => {
                j.record_for_smoothing();
                true
            }
            None => false,
        }
    }

    /// The smoother's log of the drive so far, ending now: one step per pose made since
    /// [`Self::record_for_smoothing`].
    pub fn take_smoother_log(&mut self) -> Option<crate::joint::SmootherLog> {
        self.joint.as_mut()?.take_smoother_log()
    }

    /// The joint filter's process noise: the heading filter's (learnt online into it) and
    /// the configured odometer and position random walks.
    pub(super) fn joint_noise(&self) -> JointNoise {
        JointNoise {
            heading: self.heading_filter.noise,
            odo_scale_random_walk_per_rt_s: self.cfg.odometer.scale_random_walk_rel_per_rt_s
                * self.cfg.odometer.kind.nominal_scale(),
            position_random_walk_m2_per_m: self.cfg.position_random_walk_m2_per_m,
        }
    }

    /// The GPS position sigma at `hdop` split into its white part (the update's R) and
    /// its correlated part (the Gauss-Markov state's), m; the model is set in the filter.
    pub(super) fn joint_gps_split(&mut self, hdop: f64) -> f64 {
        let sigma = self.noise.gps_uere_m() * hdop;
        let (tau, white_share) = match self.noise.gps_error_shape() {
            Some((tau, white_var_share)) => (tau, white_var_share.sqrt()),
            None => (
                GPS_TAU_PRIOR_S,
                (1.0 - self.cfg.gps.correlated_fraction.clamp(0.0, 1.0).powi(2)).sqrt(),
            ),
        };
        let white_share = white_share.max(GPS_WHITE_SHARE_FLOOR);
        let white = sigma * white_share;
        let corr = sigma * (1.0 - white_share * white_share).max(0.0).sqrt();
        if let Some(j) = self.joint.as_mut() {
            j.set_gps_model(GpsErrorModel {
                tau_s: tau,
                sigma_m: corr,
            });
        }
        white
    }

    /// The bias sigma of whichever estimator runs, input units.
    pub(super) fn bias_sigma_units(&self) -> f64 {
        match &self.joint {
            Some(j) => j.bias_sigma_units(),
            None => self.heading_filter.bias_sigma_units(),
        }
    }

    /// Propagate the joint filter over the steps since its last propagation (before an
    /// update that does not close a window).
    pub(super) fn joint_flush(&mut self) {
        let noise = self.joint_noise();
        let sf = self.gyro.sf_dps_per_unit;
        if let Some(j) = self.joint.as_mut() {
            j.propagate(None, sf, &noise);
        }
    }

    /// Feed a joint correction back (closed loop): the gyro model and the heading as the
    /// heading filter's, the odometer scale as the velocity filter's, the position as
    /// the position filter's.
    pub(super) fn apply_joint(&mut self, c: JointCorrection) {
        self.apply_heading(c.heading);
        self.odo_scale -= c.d_scale;
        if c.d_position != crate::units::Enu::ZERO
            && let Some(mut t) = self.track
        {
            let shift = crate::units::Enu::new(-c.d_position.east_m, -c.d_position.north_m);
            t.shift(shift);
            self.track = Some(t);
            self.gps_corrections = self.gps_corrections + shift;
            let since = self.correction_horizon();
            self.history.correct(since, 0.0, shift);
        }
    }

    /// The pose's position covariance and heading sigma from the joint filter, grown over
    /// the steps since its last propagation.
    pub(super) fn joint_pose_sigmas(&self) -> Option<(nalgebra::Matrix2<f64>, f64)> {
        let j = self.joint.as_ref()?;
        let noise = self.joint_noise();
        let sf = self.gyro.sf_dps_per_unit;
        Some((
            j.position_cov_now(sf, &noise),
            j.heading_sigma_now_deg(sf, &noise),
        ))
    }
}
