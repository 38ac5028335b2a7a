//! The joint filter's measurements: each the cascade's, with its H over the joint state.
//! z = sensor - reference throughout (decision 5), so every `H` below has the cascade's
//! signs.

use super::state::{AR, BI, CL, GE, GN, JointFilter, K, PE, PN, SF, TH, Vect};
use crate::heading_filter::HeadingCorrection;
use crate::kalman::{Innovation, Outcome, scalar_update_gain};
use crate::units::Enu;
use nalgebra::{Matrix2, Vector2};

/// The estimated errors of one update, to be fed back by the navigator as the cascade's
/// are: the position shifted by minus `d_position`, the gyro model and the heading by
/// `heading`, the odometer scale by minus `d_scale`. The GPS error estimate is corrected
/// inside the filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointCorrection {
    pub d_position: Enu,
    pub heading: HeadingCorrection,
    pub d_scale: f64,
}

impl JointCorrection {
    pub const ZERO: JointCorrection = JointCorrection {
        d_position: Enu::ZERO,
        heading: HeadingCorrection {
            d_theta_deg: 0.0,
            d_sf: 0.0,
            d_vbias: 0.0,
        },
        d_scale: 0.0,
    };

    fn from(x: &Vect) -> Self {
        JointCorrection {
            d_position: Enu::new(x[PE], x[PN]),
            heading: HeadingCorrection {
                d_theta_deg: x[TH],
                d_sf: x[SF],
                d_vbias: x[BI],
            },
            d_scale: x[K],
        }
    }

    fn add(self, o: JointCorrection) -> JointCorrection {
        JointCorrection {
            d_position: self.d_position + o.d_position,
            heading: HeadingCorrection {
                d_theta_deg: self.heading.d_theta_deg + o.heading.d_theta_deg,
                d_sf: self.heading.d_sf + o.heading.d_sf,
                d_vbias: self.heading.d_vbias + o.heading.d_vbias,
            },
            d_scale: self.d_scale + o.d_scale,
        }
    }
}

/// A turn's yaw changes over one interval: the gyro's (current model) and the
/// reference's (GPS course, or the rear wheels) with its sigma, deg; its length, s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TurnMeasurement {
    pub gyro_dtheta_deg: f64,
    pub ref_dtheta_deg: f64,
    pub ref_sigma_deg: f64,
    pub dt_s: f64,
}

/// A zero-rate window's noise as the cascade takes it
/// ([`crate::heading_filter::HeadingFilter::zero_rate_var`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ZeroRateNoise {
    /// The cascade's whole measurement variance: the gyro's noise over the window (as
    /// configured or learnt at stops) plus the true rate's, deg^2.
    pub total_var: f64,
    /// The true rate's part alone ((rate sigma x T)^2: vibration at rest, the road's
    /// curvature and lane keeping on a straight), deg^2.
    pub reference_var: f64,
}

impl JointFilter {
    /// [`Self::update_raw`] as the correction fed back.
    fn update(
        &mut self,
        h: &Vect,
        z: f64,
        r: f64,
        gate_nis: Option<f64>,
    ) -> (JointCorrection, Innovation) {
        let (x, inn) = self.update_raw(h, z, r, gate_nis);
        (JointCorrection::from(&x), inn)
    }

    /// Zero rate (eq. 3) over the window that ends now: `gyro_dtheta_deg` the gyro's yaw
    /// change over it with the current model, `window_s` its length and `mismatch_s`
    /// how far its ends are from the clone's and the present's (a fix's latency: the
    /// gyro's white noise over that much is in the measurement but not in the clone's
    /// difference, or the other way round). With the clone,
    /// `z = yaw error now - yaw error at the clone` (`H = e_yaw - e_clone`) and the
    /// measurement noise is the reference's alone; without one (a gap, a reset in the
    /// window) the cascade's `H = [0, 0, -SF T]` over the gyro states and its noise.
    pub fn update_zero_rate(
        &mut self,
        gyro_dtheta_deg: f64,
        window_s: f64,
        mismatch_s: f64,
        sf: f64,
        noise: ZeroRateNoise,
        arw_dps_rt_hz: f64,
    ) -> (JointCorrection, Innovation) {
        let mut h = Vect::zeros();
        if self.clone_valid {
            h[TH] = 1.0;
            h[CL] = -1.0;
            // The gyro's noise over the window is the prediction's now; what the
            // measurement adds is the reference's, and never less.
            let arw2 = arw_dps_rt_hz.powi(2);
            let r = (noise.total_var - arw2 * window_s).max(noise.reference_var)
                + arw2 * mismatch_s.abs();
            let z = gyro_dtheta_deg - self.clone_offset_deg;
            self.update(&h, z, r, None)
        } else {
            h[BI] = -sf * window_s;
            self.update(&h, gyro_dtheta_deg, noise.total_var, None)
        }
    }

    /// Turn (eq. 4): the gyro's yaw change against the GPS's (or the wheels') over the
    /// same interval, `H = [.., GPS yaw change / SF, -SF T, ..]` on the gyro states; the
    /// turn spans several windows, so no clone (the gyro's white noise over a 10 s turn,
    /// 0.001 deg^2 at 0.01 deg/s/sqrt(Hz), is under 1 % of two course variances).
    pub fn update_turn(
        &mut self,
        m: TurnMeasurement,
        sf: f64,
        arw_dps_rt_hz: f64,
        gate_nis: Option<f64>,
    ) -> (JointCorrection, Innovation) {
        let mut h = Vect::zeros();
        h[SF] = m.ref_dtheta_deg / sf;
        h[BI] = -sf * m.dt_s;
        let r = arw_dps_rt_hz.powi(2) * m.dt_s + m.ref_sigma_deg.powi(2);
        self.update(&h, m.gyro_dtheta_deg - m.ref_dtheta_deg, r, gate_nis)
    }

    /// Absolute course (eq. 5): `z` = gyro yaw - GPS yaw, deg; `H = e_yaw`.
    pub fn update_absolute(
        &mut self,
        z_deg: f64,
        sigma_deg: f64,
        gate_nis: Option<f64>,
    ) -> (JointCorrection, Innovation) {
        let mut h = Vect::zeros();
        h[TH] = 1.0;
        self.update(&h, z_deg, sigma_deg.powi(2), gate_nis)
    }

    /// Odometer scale (eqs. 6, 7): `z = V_odo - V_GPS`, `H = x e_scale` (x pulses per
    /// second, or the raw wheel speed).
    pub fn update_speed(
        &mut self,
        odo_speed_mps: f64,
        gps_speed_mps: f64,
        x: f64,
        sigma_mps: f64,
        gate_nis: Option<f64>,
    ) -> (JointCorrection, Innovation) {
        let mut h = Vect::zeros();
        h[K] = x;
        self.update(
            &h,
            odo_speed_mps - gps_speed_mps,
            sigma_mps.powi(2),
            gate_nis,
        )
    }

    /// The innovation `DR + antenna - (GPS - estimated GPS error)`, ENU m; `ahead` the
    /// unit vector of the heading at the fix, (east, north).
    fn position_innovation(&self, dr_minus_gps: Enu, ahead: Vector2<f64>) -> Vector2<f64> {
        Vector2::new(
            dr_minus_gps.east_m + self.gps_error[0],
            dr_minus_gps.north_m + self.gps_error[1],
        ) + ahead * self.antenna_m
    }

    /// The position measurement's rows: position, GPS error and the antenna along the
    /// heading.
    fn position_h(ahead: Vector2<f64>) -> [Vect; 2] {
        let mut he = Vect::zeros();
        he[PE] = 1.0;
        he[GE] = 1.0;
        he[AR] = ahead[0];
        let mut hn = Vect::zeros();
        hn[PN] = 1.0;
        hn[GN] = 1.0;
        hn[AR] = ahead[1];
        [he, hn]
    }

    /// The 2-D normalised innovation squared of a fix (`dr_minus_gps`, its white sigma
    /// per axis), S = H P H' + R with `H = [I, 0.., I, ..]` (position and GPS error).
    pub fn position_nis(&self, dr_minus_gps: Enu, heading_deg: f64, sigma_white_m: f64) -> f64 {
        let s = self.position_s(heading_deg, sigma_white_m);
        let v = self.position_innovation(dr_minus_gps, ahead(heading_deg));
        match s.try_inverse() {
            Some(si) => (v.transpose() * si * v)[(0, 0)],
            None => f64::INFINITY,
        }
    }

    /// The innovation covariance of a fix at `heading_deg`, m^2.
    pub fn position_s(&self, heading_deg: f64, sigma_white_m: f64) -> Matrix2<f64> {
        let h = Self::position_h(ahead(heading_deg));
        let mut s = Matrix2::identity() * sigma_white_m.powi(2);
        for r in 0..2 {
            for c in 0..2 {
                s[(r, c)] += h[r].dot(&(self.p * h[c]));
            }
        }
        s
    }

    /// GPS position: `z = DR + antenna - GPS + estimated GPS error = d_pos + d_gps_error +
    /// d_antenna u - v` (`u` the heading's unit vector at the fix), east then north (the
    /// second sees the first's correction), R = white sigma^2.
    pub fn update_position(
        &mut self,
        dr_minus_gps: Enu,
        heading_deg: f64,
        sigma_white_m: f64,
    ) -> (JointCorrection, [Innovation; 2]) {
        let u = ahead(heading_deg);
        let v = self.position_innovation(dr_minus_gps, u);
        let r = sigma_white_m.powi(2);
        let [he, hn] = Self::position_h(u);
        let (ce, ie) = self.update_raw(&he, v[0], r, None);
        let (cn, inn) = self.update_raw(&hn, v[1] - hn.dot(&ce), r, None);
        (
            JointCorrection::from(&ce).add(JointCorrection::from(&cn)),
            [ie, inn],
        )
    }

    /// One scalar Joseph-form update returning the whole state correction; the GPS error
    /// estimate and the clone's offset take their part of it here.
    fn update_raw(
        &mut self,
        h: &Vect,
        z: f64,
        r: f64,
        gate_nis: Option<f64>,
    ) -> (Vect, Innovation) {
        let (x, inn, _) = scalar_update_gain(&mut self.p, h, z, r, gate_nis);
        if inn.outcome == Outcome::Applied {
            self.gps_error -= Vector2::new(x[GE], x[GN]);
            self.antenna_m -= x[AR];
            if self.clone_valid {
                self.clone_offset_deg += x[TH] - x[CL];
            }
            if let Some(l) = self.log.as_mut() {
                l.update(&x);
            }
            (x, inn)
        } else {
            (Vect::zeros(), inn)
        }
    }
}

/// The unit vector of a heading (clockwise from north) in (east, north).
fn ahead(heading_deg: f64) -> Vector2<f64> {
    let (s, c) = heading_deg.to_radians().sin_cos();
    Vector2::new(s, c)
}
