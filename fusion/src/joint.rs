//! The joint estimator (issue 25, `Estimator::Joint`): one error-state EKF in place of
//! the cascade's three filters (heading, velocity, position and their coupling).
//!
//! Error state, each *estimate minus truth* (the cascade's conventions, so the
//! navigator feeds corrections back the same way):
//!
//! | index | state | unit |
//! |---|---|---|
//! | 0, 1 | east, north position error of the dead reckoning | m |
//! | 2 | yaw-angle error (yaw = -heading, counter-clockwise) | deg |
//! | 3 | gyro scale-factor error | deg/s per input unit |
//! | 4 | gyro bias error (zero-rate output) | input units |
//! | 5 | odometer scale error | m/pulse, or dimensionless for wheel speeds |
//! | 6, 7 | error of the estimated GPS position error, east and north (a first-order Gauss-Markov process) | m |
//! | 8 | error of the antenna's estimated distance ahead of the rear axle | m |
//! | 9 | the yaw-angle error at the start of the current window (a stochastic clone) | deg |
//!
//! The covariance is propagated once per window (and before any update that comes
//! between), not per gyro sample: each dead-reckoning step only adds to a few sums
//! ([`state::Pending`]) from which the window's transition matrix is built exactly as the
//! per-step coupling of [`crate::error_coupling`] would grow it. Every update is a scalar
//! Joseph-form update ([`crate::kalman::scalar_update_gain`]) on the 10 states; the
//! matrices are nalgebra's fixed-size ones, nothing is allocated per sample.
//!
//! The window measurements (zero rate at stop and on straights) are differences of the
//! yaw over the window: with the clone they are `H = e_yaw - e_clone`, so the gyro's
//! white noise inside the window is the prediction's (it is in the process noise) and
//! not counted a second time as measurement noise; the measurement's own noise is only
//! what the reference (the car at rest, the road straight) leaves unknown.
//!
//! docs/fusion.md, "The joint estimator (issue 25)", has the models, the noise and what
//! it shares with the cascade.

mod measurements;
pub mod smoother;
mod state;

pub use measurements::{JointCorrection, TurnMeasurement, ZeroRateNoise};
pub use smoother::{PoseCorrection, SmoothedTrack, SmootherLog};
pub use state::{GpsErrorModel, JointFilter, JointNoise};

#[cfg(test)]
mod tests;
