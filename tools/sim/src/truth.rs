//! The truth: a car's path on the WGS-84 ellipsoid, integrated from a script of legs.
//!
//! The vehicle reference point is the centre of the rear axle, which moves along the
//! car's heading (no side slip). Each 1/rate_hz step advances speed by the commanded
//! acceleration, heading by the yaw rate (at mid-step), and position along the geodesic
//! with the mid-step azimuth; the geodesic's forward azimuth at the end carries the
//! heading on, so meridian convergence is exact. Grade turns road distance into
//! horizontal distance and height.
//!
//! Conventions: heading clockwise from true north in degrees; yaw rate
//! counter-clockwise positive (a left turn is positive) in deg/s; speed signed along
//! the car's axis (negative reversing).

use gpsdr_units::MonoTime;

use crate::geo::{Ellipsoid, wrap_360};
use crate::table::TruthParams;

/// One leg of a drive script.
#[derive(Clone, Debug, PartialEq)]
pub enum Leg {
    /// Stand still (speed must be 0).
    Hold { duration_s: f64 },
    /// Change speed at the given acceleration magnitude, going straight.
    Speed { to_mps: f64, accel_mps2: f64 },
    /// Constant speed; `radius_m` 0 for a geodesic, else signed (+ bends left).
    Cruise {
        duration_s: f64,
        radius_m: f64,
        grade: f64,
    },
    /// A turn at the current speed by `angle_deg` (+ left), yaw rate ramped in and out
    /// over up to 1 s so the path is clothoid-like.
    Turn {
        angle_deg: f64,
        radius_m: f64,
        grade: f64,
    },
    /// Change `lanes` lanes (+ left) at the current speed, heading back to its start.
    LaneChange { lanes: f64 },
    /// Brake at `decel_mps2` to a standstill, then hold `hold_s`.
    Stop { decel_mps2: f64, hold_s: f64 },
    /// From standstill: reverse `distance_m` at up to `speed_mps`, turning by
    /// `angle_deg` (+ heading turns left), and stop.
    Reverse {
        distance_m: f64,
        speed_mps: f64,
        angle_deg: f64,
    },
}

/// Where a drive starts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Start {
    pub lat_deg: f64,
    pub lon_deg: f64,
    pub h_m: f64,
    pub heading_deg: f64,
}

/// The truth at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TruthSample {
    pub t: MonoTime,
    pub lat_deg: f64,
    pub lon_deg: f64,
    pub h_m: f64,
    pub heading_deg: f64,
    pub yaw_rate_dps: f64,
    /// Signed, along the car's axis and the road (3-D).
    pub speed_mps: f64,
    pub accel_mps2: f64,
    /// Road distance travelled, always increasing.
    pub odometer_m: f64,
    pub grade: f64,
}

impl TruthSample {
    /// Horizontal speed, signed.
    pub fn horizontal_speed_mps(&self) -> f64 {
        self.speed_mps / (1.0 + self.grade * self.grade).sqrt()
    }
    pub fn lat_accel_mps2(&self) -> f64 {
        self.speed_mps * self.yaw_rate_dps.to_radians()
    }
}

/// Why a script cannot be driven.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum TruthError {
    #[error("leg {leg}: {what} {value:.3} exceeds the car's limit {limit:.3}")]
    Limit {
        leg: usize,
        what: &'static str,
        value: f64,
        limit: f64,
    },
    #[error("leg {leg}: {why}")]
    BadLeg { leg: usize, why: &'static str },
}

/// A generated truth: samples every 1/rate_hz from t = 0.
#[derive(Clone, Debug)]
pub struct Trajectory {
    pub dt_s: f64,
    pub samples: Vec<TruthSample>,
    /// When each leg began, and (last) the end of the drive.
    pub leg_start_s: Vec<f64>,
}

impl Trajectory {
    pub fn duration_s(&self) -> f64 {
        self.samples.last().map_or(0.0, |s| s.t.as_secs_f64())
    }

    /// The truth at `t`, linearly interpolated between steps (clamped at the ends).
    /// Latitude and longitude are interpolated too: steps are centimetres long.
    pub fn at(&self, t_s: f64) -> TruthSample {
        let n = self.samples.len();
        let t0 = self.samples[0].t.as_secs_f64();
        let x = ((t_s - t0) / self.dt_s).max(0.0);
        let i = (x.floor() as usize).min(n - 1);
        if i + 1 >= n {
            return self.samples[n - 1];
        }
        let f = x - i as f64;
        let a = &self.samples[i];
        let b = &self.samples[i + 1];
        let lerp = |p: f64, q: f64| p + (q - p) * f;
        let dh = crate::geo::wrap_180(b.heading_deg - a.heading_deg);
        TruthSample {
            t: MonoTime::from_secs_f64(t_s),
            lat_deg: lerp(a.lat_deg, b.lat_deg),
            lon_deg: lerp(a.lon_deg, b.lon_deg),
            h_m: lerp(a.h_m, b.h_m),
            heading_deg: wrap_360(a.heading_deg + dh * f),
            yaw_rate_dps: lerp(a.yaw_rate_dps, b.yaw_rate_dps),
            speed_mps: lerp(a.speed_mps, b.speed_mps),
            accel_mps2: b.accel_mps2,
            odometer_m: lerp(a.odometer_m, b.odometer_m),
            grade: b.grade,
        }
    }
}

enum Yaw {
    /// rad/s, ccw positive
    Rate(f64),
    /// 1/m, + left
    Curvature(f64),
}

struct Integrator<'a> {
    p: &'a TruthParams,
    geo: Ellipsoid,
    dt: f64,
    step: i64,
    leg: usize,
    cur: TruthSample,
    out: Vec<TruthSample>,
}

impl Integrator<'_> {
    fn step(&mut self, accel: f64, yaw: Yaw, grade: f64) -> Result<(), TruthError> {
        let dt = self.dt;
        let v0 = self.cur.speed_mps;
        let v1 = v0 + accel * dt;
        let vm = 0.5 * (v0 + v1);
        let omega = match yaw {
            Yaw::Rate(w) => w,
            Yaw::Curvature(k) => vm * k,
        };
        let limit = |what, value: f64, limit: f64, leg| {
            if value.abs() > limit + 1e-9 {
                Err(TruthError::Limit {
                    leg,
                    what,
                    value: value.abs(),
                    limit,
                })
            } else {
                Ok(())
            }
        };
        limit(
            "yaw rate (deg/s)",
            omega.to_degrees(),
            self.p.max_yaw_rate_dps,
            self.leg,
        )?;
        limit(
            "lateral acceleration (m/s^2)",
            vm * omega,
            self.p.max_lat_accel_mps2,
            self.leg,
        )?;
        let accel_limit = if accel * vm.signum() >= 0.0 {
            self.p.max_long_accel_mps2
        } else {
            self.p.max_decel_mps2
        };
        limit(
            "longitudinal acceleration (m/s^2)",
            accel,
            accel_limit,
            self.leg,
        )?;

        let ds = vm * dt;
        let cos_g = 1.0 / (1.0 + grade * grade).sqrt();
        let ds_h = ds * cos_g;
        let dpsi_cw_deg = -(omega * dt).to_degrees();
        let azi_mid = self.cur.heading_deg + 0.5 * dpsi_cw_deg;
        let (lat, lon, heading) = if ds_h != 0.0 {
            let (lat, lon, azi2) =
                self.geo
                    .direct(self.cur.lat_deg, self.cur.lon_deg, azi_mid, ds_h);
            (lat, lon, azi2 + 0.5 * dpsi_cw_deg)
        } else {
            (
                self.cur.lat_deg,
                self.cur.lon_deg,
                azi_mid + 0.5 * dpsi_cw_deg,
            )
        };
        self.step += 1;
        self.cur = TruthSample {
            t: MonoTime::from_ns((self.step as f64 * dt * 1e9).round() as i64),
            lat_deg: lat,
            lon_deg: lon,
            h_m: self.cur.h_m + ds * grade * cos_g,
            heading_deg: wrap_360(heading),
            yaw_rate_dps: omega.to_degrees(),
            speed_mps: v1,
            accel_mps2: accel,
            odometer_m: self.cur.odometer_m + ds.abs(),
            grade,
        };
        self.out.push(self.cur);
        Ok(())
    }

    fn steps_for(&self, duration_s: f64) -> usize {
        (duration_s / self.dt).round().max(0.0) as usize
    }

    /// Reach speed `to` at constant acceleration magnitude `a`, with yaw `curv` (1/m).
    fn ramp_speed(&mut self, to: f64, a: f64, curv: f64, grade: f64) -> Result<(), TruthError> {
        let dv = to - self.cur.speed_mps;
        let n = (dv.abs() / (a * self.dt)).ceil() as usize;
        if n == 0 {
            return Ok(());
        }
        let acc = dv / (n as f64 * self.dt);
        for _ in 0..n {
            self.step(acc, Yaw::Curvature(curv), grade)?;
        }
        self.cur.speed_mps = to; // remove rounding residue
        if let Some(last) = self.out.last_mut() {
            last.speed_mps = to;
        }
        Ok(())
    }

    fn leg(&mut self, leg: &Leg) -> Result<(), TruthError> {
        let bad = |why| TruthError::BadLeg { leg: self.leg, why };
        match *leg {
            Leg::Hold { duration_s } => {
                if self.cur.speed_mps != 0.0 {
                    return Err(bad("hold while moving"));
                }
                for _ in 0..self.steps_for(duration_s) {
                    self.step(0.0, Yaw::Rate(0.0), 0.0)?;
                }
            }
            Leg::Speed { to_mps, accel_mps2 } => {
                if accel_mps2 <= 0.0 {
                    return Err(bad("acceleration must be > 0"));
                }
                self.ramp_speed(to_mps, accel_mps2, 0.0, 0.0)?;
            }
            Leg::Cruise {
                duration_s,
                radius_m,
                grade,
            } => {
                let k = if radius_m == 0.0 { 0.0 } else { 1.0 / radius_m };
                for _ in 0..self.steps_for(duration_s) {
                    self.step(0.0, Yaw::Curvature(k), grade)?;
                }
            }
            Leg::Turn {
                angle_deg,
                radius_m,
                grade,
            } => {
                let v = self.cur.speed_mps;
                if v <= 0.0 || radius_m <= 0.0 {
                    return Err(bad("a turn needs forward speed and a positive radius"));
                }
                let w_max = v / radius_m; // rad/s
                let angle = angle_deg.abs().to_radians();
                let sign = angle_deg.signum();
                let t_ramp = (angle / w_max).min(1.0);
                let t_hold = angle / w_max - t_ramp;
                let total = 2.0 * t_ramp + t_hold;
                let n = self.steps_for(total).max(1);
                let dt = total / n as f64;
                // Scale so the integral of the discrete profile is exactly the angle.
                let profile = |t: f64| {
                    if t < t_ramp {
                        t / t_ramp
                    } else if t > t_ramp + t_hold {
                        (total - t) / t_ramp
                    } else {
                        1.0
                    }
                };
                let sum: f64 =
                    (0..n).map(|i| profile((i as f64 + 0.5) * dt)).sum::<f64>() * self.dt;
                let scale = angle / (w_max * sum);
                for i in 0..n {
                    let w = sign * w_max * scale * profile((i as f64 + 0.5) * dt);
                    self.step(0.0, Yaw::Rate(w), grade)?;
                }
            }
            Leg::LaneChange { lanes } => {
                let v = self.cur.speed_mps;
                if v <= 0.0 {
                    return Err(bad("a lane change needs forward speed"));
                }
                let t_lc = self.p.lane_change_s;
                let d = lanes * self.p.lane_width_m;
                // yaw rate W sin(2 pi t / T): heading returns to its start, offset d.
                let w = core::f64::consts::TAU * d / (v * t_lc * t_lc);
                let n = self.steps_for(t_lc);
                for i in 0..n {
                    let t = (i as f64 + 0.5) * self.dt;
                    self.step(
                        0.0,
                        Yaw::Rate(w * (core::f64::consts::TAU * t / t_lc).sin()),
                        0.0,
                    )?;
                }
            }
            Leg::Stop { decel_mps2, hold_s } => {
                if decel_mps2 <= 0.0 {
                    return Err(bad("deceleration must be > 0"));
                }
                self.ramp_speed(0.0, decel_mps2, 0.0, 0.0)?;
                for _ in 0..self.steps_for(hold_s) {
                    self.step(0.0, Yaw::Rate(0.0), 0.0)?;
                }
            }
            Leg::Reverse {
                distance_m,
                speed_mps,
                angle_deg,
            } => {
                if self.cur.speed_mps != 0.0 || distance_m <= 0.0 || speed_mps <= 0.0 {
                    return Err(bad("reverse from standstill, positive distance and speed"));
                }
                // Heading change = k * (signed distance) = -k * distance.
                let k = -angle_deg.to_radians() / distance_m;
                let a = 0.5;
                let ramp_d = speed_mps * speed_mps / (2.0 * a);
                let v = if 2.0 * ramp_d > distance_m {
                    (a * distance_m).sqrt()
                } else {
                    speed_mps
                };
                let cruise_d = (distance_m - v * v / a).max(0.0);
                self.ramp_speed(-v, a, k, 0.0)?;
                for _ in 0..self.steps_for(cruise_d / v) {
                    self.step(0.0, Yaw::Curvature(k), 0.0)?;
                }
                self.ramp_speed(0.0, a, k, 0.0)?;
            }
        }
        Ok(())
    }
}

/// Drive `legs` from `start`.
pub fn generate(start: Start, legs: &[Leg], p: &TruthParams) -> Result<Trajectory, TruthError> {
    let dt = 1.0 / p.rate_hz;
    let first = TruthSample {
        t: MonoTime::ZERO,
        lat_deg: start.lat_deg,
        lon_deg: start.lon_deg,
        h_m: start.h_m,
        heading_deg: wrap_360(start.heading_deg),
        yaw_rate_dps: 0.0,
        speed_mps: 0.0,
        accel_mps2: 0.0,
        odometer_m: 0.0,
        grade: 0.0,
    };
    let mut it = Integrator {
        p,
        geo: Ellipsoid::default(),
        dt,
        step: 0,
        leg: 0,
        cur: first,
        out: vec![first],
    };
    let mut leg_start_s = Vec::with_capacity(legs.len() + 1);
    for (i, leg) in legs.iter().enumerate() {
        leg_start_s.push(it.cur.t.as_secs_f64());
        it.leg = i;
        it.leg(leg)?;
    }
    leg_start_s.push(it.cur.t.as_secs_f64());
    Ok(Trajectory {
        dt_s: dt,
        samples: it.out,
        leg_start_s,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::table::SensorTable;

    fn params() -> TruthParams {
        SensorTable::committed().unwrap().truth
    }

    const START: Start = Start {
        lat_deg: 37.5665,
        lon_deg: 126.978,
        h_m: 40.0,
        heading_deg: 90.0,
    };

    #[test]
    fn a_geodesic_cruise_matches_geographiclib_direct() {
        let legs = [
            Leg::Speed {
                to_mps: 20.0,
                accel_mps2: 2.0,
            },
            Leg::Cruise {
                duration_s: 500.0,
                radius_m: 0.0,
                grade: 0.0,
            },
        ];
        let tr = generate(START, &legs, &params()).unwrap();
        let end = tr.samples.last().unwrap();
        let g = Ellipsoid::default();
        // 100 m during the ramp (v^2 / 2a) + 10 km cruising.
        let (lat, lon, azi2) = g.direct(START.lat_deg, START.lon_deg, 90.0, 100.0 + 10_000.0);
        let (miss, _, _) = g.inverse(lat, lon, end.lat_deg, end.lon_deg);
        assert!(miss < 0.01, "miss {miss} m");
        assert!(
            (end.heading_deg - azi2).abs() < 1e-6,
            "{} vs {azi2}",
            end.heading_deg
        );
        assert!((end.odometer_m - 10_100.0).abs() < 1e-6);
    }

    #[test]
    fn a_turn_turns_by_its_angle_on_its_radius() {
        let legs = [
            Leg::Speed {
                to_mps: 8.0,
                accel_mps2: 2.0,
            },
            Leg::Turn {
                angle_deg: -90.0,
                radius_m: 20.0,
                grade: 0.0,
            },
        ];
        let tr = generate(START, &legs, &params()).unwrap();
        let end = tr.samples.last().unwrap();
        // Exact but for the meridian convergence over the turn's 20 m (1e-4 deg here).
        assert!(
            (end.heading_deg - 180.0).abs() < 1e-3,
            "heading {}",
            end.heading_deg
        );
        let peak = tr
            .samples
            .iter()
            .map(|s| s.yaw_rate_dps.abs())
            .fold(0.0, f64::max);
        assert!(
            (peak - (8.0f64 / 20.0).to_degrees()).abs() < 0.5,
            "peak {peak}"
        );
    }

    #[test]
    fn a_lane_change_moves_sideways_by_a_lane_and_keeps_the_heading() {
        let p = params();
        let legs = [
            Leg::Speed {
                to_mps: 25.0,
                accel_mps2: 2.5,
            },
            Leg::LaneChange { lanes: 1.0 },
        ];
        let tr = generate(START, &legs, &p).unwrap();
        let before = tr.samples[(10.0 / tr.dt_s) as usize];
        let end = tr.samples.last().unwrap();
        let g = Ellipsoid::default();
        let (e, n) = g.east_north(before.lat_deg, before.lon_deg, end.lat_deg, end.lon_deg);
        // Heading east: left is north.
        assert!((n - p.lane_width_m).abs() < 0.05, "lateral {n}");
        assert!(e > 100.0);
        // Back to the start's heading but for meridian convergence (0.002 deg over 300 m).
        assert!(
            (end.heading_deg - 90.0).abs() < 0.005,
            "{}",
            end.heading_deg
        );
    }

    #[test]
    fn reversing_turns_the_heading_and_the_car_moves_backwards() {
        let legs = [Leg::Reverse {
            distance_m: 10.0,
            speed_mps: 1.5,
            angle_deg: 90.0,
        }];
        let tr = generate(START, &legs, &params()).unwrap();
        let end = tr.samples.last().unwrap();
        assert_eq!(end.speed_mps, 0.0);
        assert!(
            (end.odometer_m - 10.0).abs() < 0.05,
            "odo {}",
            end.odometer_m
        );
        assert!(
            (end.heading_deg - 0.0).abs() < 0.5 || (end.heading_deg - 360.0).abs() < 0.5,
            "{}",
            end.heading_deg
        );
        // Started facing east and backed up: the car is now west of its start.
        let g = Ellipsoid::default();
        let (e, _) = g.east_north(START.lat_deg, START.lon_deg, end.lat_deg, end.lon_deg);
        assert!(e < -4.0, "east {e}");
    }

    #[test]
    fn a_turn_beyond_the_lateral_limit_is_refused() {
        let legs = [
            Leg::Speed {
                to_mps: 20.0,
                accel_mps2: 2.0,
            },
            Leg::Turn {
                angle_deg: 90.0,
                radius_m: 30.0,
                grade: 0.0,
            },
        ];
        assert!(matches!(
            generate(START, &legs, &params()),
            Err(TruthError::Limit { leg: 1, .. })
        ));
    }
}
