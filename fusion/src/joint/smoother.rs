//! The fixed-interval smoother for recorded drives (issue 25, item 2): a
//! Rauch-Tung-Striebel pass backwards over what the joint filter did going forwards.
//!
//! Going forwards the filter is closed-loop: every update's estimated error is fed back
//! into the nominal state (the track, the gyro model, the odometer scale) and the error
//! estimate is zero again. So the log ([`SmootherLog`]) keeps, in the order they were
//! made:
//! - every change of the covariance that is not an update, as a transition
//!   `P_after = Phi P_before Phi' + Q`: the per-window propagation, the clone taken at a
//!   window's close (`CL := TH`), the resets of heading and position (their rows of `Phi`
//!   zero: the new error is independent of the old), the bias widened at a stop;
//! - every update's fed-back correction `x` (the estimated error, estimate minus truth);
//! - every pose, at the filter's time.
//!
//! Backwards, `dx` is the smoothed error of the nominal state in force at that point of
//! the log (the filter's own is 0 there), `Ps` its covariance. Across an update the
//! nominal before it differed from the one after by `x`: `dx += x`. Across a transition
//! the standard step with the filter's prediction of 0,
//! `C = P_before Phi' P_after^+`, `dx <- C dx`, `Ps <- P_before + C (Ps - P_after) C'`.
//! `P_after^+` is a generalised inverse: right after the clone is taken `P_after` is
//! singular (the clone equals the yaw), and the smoothed error always lies in its range.
//!
//! A pose between two transitions is corrected by the smoothed error at its point of the
//! log, moved along the next transition's change in proportion to the pose's time inside
//! it (the dead reckoning's error grows smoothly over one window of about a second).
//!
//! Memory: one transition per propagation (about 2 a second) and 16 bytes per pose in
//! the log; [`SmoothedTrack`] holds 11 numbers per pose. docs/fusion.md, "The smoother".

use super::state::{BI, K, Mat, N, PE, PN, SF, TH, Vect};
use crate::geodesy::GeoTrack;
use crate::pose::Pose;
use crate::position_filter::PositionFilter;
use crate::units::{Enu, EnuVelocity, wrap_deg_360};
use nalgebra::{Matrix2, SymmetricEigen};

/// Upper triangle of a symmetric 10 x 10 matrix, row by row.
const PACKED: usize = N * (N + 1) / 2;

#[derive(Clone, Debug, PartialEq)]
struct Packed([f64; PACKED]);

impl Packed {
    fn pack(m: &Mat) -> Self {
        let mut v = [0.0; PACKED];
        let mut k = 0;
        for r in 0..N {
            for c in r..N {
                v[k] = m[(r, c)];
                k += 1;
            }
        }
        Packed(v)
    }

    fn unpack(&self) -> Mat {
        let mut m = Mat::zeros();
        let mut k = 0;
        for r in 0..N {
            for c in r..N {
                m[(r, c)] = self.0[k];
                m[(c, r)] = self.0[k];
                k += 1;
            }
        }
        m
    }
}

/// One change of the covariance that is not an update: `P_after = Phi P_before Phi' + Q`
/// from the filter's time `t0_s` to `t1_s`.
#[derive(Clone, Debug, PartialEq)]
struct Transition {
    t0_s: f64,
    t1_s: f64,
    phi: Mat,
    p_before: Packed,
    p_after: Packed,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Step {
    /// Index into the transitions.
    Transition(u32),
    /// Index into the updates.
    Update(u32),
    /// A pose at the filter's time, s.
    Pose(f64),
}

/// What the filter did, in order (module docs). Grows by one step per pose and per
/// update, and by one transition per propagation.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SmootherLog {
    steps: Vec<Step>,
    transitions: Vec<Transition>,
    updates: Vec<Vect>,
    /// The covariance at the end of the drive (set by [`super::JointFilter::take_smoother_log`]).
    pub(super) p_end: Option<Mat>,
}

impl SmootherLog {
    /// A transition: adjacent ones with no update or pose between are one.
    pub(super) fn transition(
        &mut self,
        t0_s: f64,
        t1_s: f64,
        phi: &Mat,
        before: &Mat,
        after: &Mat,
    ) {
        if let Some(Step::Transition(i)) = self.steps.last()
            && let Some(last) = self.transitions.get_mut(*i as usize)
        {
            last.phi = phi * last.phi;
            last.t1_s = t1_s;
            last.p_after = Packed::pack(after);
            return;
        }
        self.steps
            .push(Step::Transition(self.transitions.len() as u32));
        self.transitions.push(Transition {
            t0_s,
            t1_s,
            phi: *phi,
            p_before: Packed::pack(before),
            p_after: Packed::pack(after),
        });
    }

    pub(super) fn update(&mut self, x: &Vect) {
        self.steps.push(Step::Update(self.updates.len() as u32));
        self.updates.push(*x);
    }

    pub(super) fn pose(&mut self, t_s: f64) {
        self.steps.push(Step::Pose(t_s));
    }

    /// Poses logged.
    pub fn poses(&self) -> usize {
        self.steps
            .iter()
            .filter(|s| matches!(s, Step::Pose(_)))
            .count()
    }

    /// Bytes held (the vectors' capacity).
    pub fn bytes(&self) -> usize {
        self.steps.capacity() * std::mem::size_of::<Step>()
            + self.transitions.capacity() * std::mem::size_of::<Transition>()
            + self.updates.capacity() * std::mem::size_of::<Vect>()
    }

    /// The backward pass: one correction per logged pose, in the poses' order.
    pub fn smooth(&self) -> SmoothedTrack {
        let n = self.poses();
        let mut out = vec![PoseCorrection::default(); n];
        let mut dx = Vect::zeros();
        let mut ps = self.p_end.unwrap_or_else(Mat::zeros);
        // The next transition that takes time (forwards): its start and length, and the
        // change of the smoothed error and covariance across it.
        let mut next: Option<(f64, f64, Vect, Mat)> = None;
        let mut i = n;
        for step in self.steps.iter().rev() {
            match *step {
                Step::Pose(t_s) => {
                    i -= 1;
                    let (d, p) = match &next {
                        Some((t0, len, dd, dp)) => {
                            let w = ((t_s - t0) / len).clamp(0.0, 1.0);
                            (dx + dd * w, ps + dp * w)
                        }
                        None => (dx, ps),
                    };
                    out[i] = PoseCorrection::new(&d, &p);
                }
                Step::Update(u) => dx += self.updates[u as usize],
                Step::Transition(k) => {
                    let tr = &self.transitions[k as usize];
                    let before = tr.p_before.unpack();
                    let after = tr.p_after.unpack();
                    let c = before * tr.phi.transpose() * generalised_inverse(&after);
                    let dx_b = c * dx;
                    let mut ps_b = before + c * (ps - after) * c.transpose();
                    crate::kalman::symmetrise(&mut ps_b);
                    let len = tr.t1_s - tr.t0_s;
                    if len > 0.0 {
                        next = Some((tr.t0_s, len, dx - dx_b, ps - ps_b));
                    }
                    dx = dx_b;
                    ps = ps_b;
                }
            }
        }
        SmoothedTrack { poses: out }
    }
}

/// A generalised inverse of a covariance: the pseudo-inverse of its correlation matrix
/// (so that states of very different units weigh alike), scaled back. Eigenvalues under
/// 1e-12 of the largest are taken as zero (a state that is an exact copy of another).
fn generalised_inverse(p: &Mat) -> Mat {
    let mut d = Vect::zeros();
    for i in 0..N {
        let v = p[(i, i)];
        d[i] = if v > 0.0 { 1.0 / v.sqrt() } else { 0.0 };
    }
    let mut r = Mat::zeros();
    for i in 0..N {
        for j in 0..N {
            r[(i, j)] = p[(i, j)] * d[i] * d[j];
        }
    }
    let e = SymmetricEigen::new(r);
    let top = e.eigenvalues.iter().fold(0.0f64, |a, &l| a.max(l));
    let mut inv = Mat::zeros();
    for k in 0..N {
        let l = e.eigenvalues[k];
        if l > 1e-12 * top {
            let v = e.eigenvectors.column(k);
            inv += v * v.transpose() / l;
        }
    }
    for i in 0..N {
        for j in 0..N {
            inv[(i, j)] *= d[i] * d[j];
        }
    }
    inv
}

/// The smoothed error of one pose's nominal state (estimate minus truth) and what is
/// left of its uncertainty.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PoseCorrection {
    /// East, north position error, m.
    pub d_position: [f64; 2],
    /// Yaw-angle error, deg (the heading gains it).
    pub d_yaw_deg: f64,
    pub d_sf: f64,
    pub d_bias_units: f64,
    pub d_odo_scale: f64,
    /// Smoothed position covariance ee, en, nn, m^2.
    pub position_cov_m2: [f64; 3],
    pub yaw_var_deg2: f64,
    pub bias_var_units2: f64,
}

impl PoseCorrection {
    fn new(d: &Vect, p: &Mat) -> Self {
        PoseCorrection {
            d_position: [d[PE], d[PN]],
            d_yaw_deg: d[TH],
            d_sf: d[SF],
            d_bias_units: d[BI],
            d_odo_scale: d[K],
            position_cov_m2: [p[(PE, PE)], p[(PE, PN)], p[(PN, PN)]],
            yaw_var_deg2: p[(TH, TH)],
            bias_var_units2: p[(BI, BI)],
        }
    }

    /// The pose as the smoother has it: position, heading, velocity, the calibration and
    /// the uncertainty corrected; the rest (class, mode, flags, counters) as it was.
    pub fn apply(&self, p: &mut Pose) {
        let Some(heading) = p.heading_deg else {
            return;
        };
        if let Some(pos) = p.position {
            let mut t = GeoTrack::new(pos, heading);
            t.shift(Enu::new(-self.d_position[0], -self.d_position[1]));
            p.position = Some(t.position);
        }
        let h = wrap_deg_360(heading + self.d_yaw_deg);
        p.heading_deg = Some(h);
        p.velocity = EnuVelocity::from_speed_heading(p.speed_mps, h);
        let bias_units = if p.gyro_sf != 0.0 {
            p.gyro_bias_dps / p.gyro_sf
        } else {
            0.0
        };
        p.gyro_sf -= self.d_sf;
        p.gyro_bias_dps = p.gyro_sf * (bias_units - self.d_bias_units);
        p.gyro_bias_sigma_dps = self.bias_var_units2.max(0.0).sqrt() * p.gyro_sf.abs();
        p.odo_scale -= self.d_odo_scale;
        let [ee, en, nn] = self.position_cov_m2;
        let mut f = PositionFilter::new(0.0, 0.0);
        f.p = Matrix2::new(ee, en, en, nn);
        p.position_cov_m2 = [[ee, en], [en, nn]];
        p.h_err_1sigma_m = Some(f.drms_m());
        p.ellipse = f.ellipse();
        p.heading_sigma_deg = Some(self.yaw_var_deg2.max(0.0).sqrt());
    }
}

/// The smoother's output: a correction per pose, in the order the filter made them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SmoothedTrack {
    pub poses: Vec<PoseCorrection>,
}

impl SmoothedTrack {
    /// The correction of the `i`-th pose of the drive.
    pub fn get(&self, i: usize) -> Option<&PoseCorrection> {
        self.poses.get(i)
    }

    pub fn bytes(&self) -> usize {
        self.poses.capacity() * std::mem::size_of::<PoseCorrection>()
    }
}

#[cfg(test)]
mod tests;
