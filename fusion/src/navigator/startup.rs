//! Start-up (issue 8): when the heading becomes known, warm-start checks, and the
//! reverse inference for cars without a direction signal.

use super::*;
use crate::startup::{HeadingInit, PositionInit};

impl Navigator {
    /// Returns true when dead reckoning started at this fix (so it is not also used
    /// as a position update).
    pub(super) fn start_up(&mut self, fix: &GpsFix, fref: &FixRef, valid: bool) -> bool {
        let Some(p) = fix.position.filter(|_| valid) else {
            self.course_run_start = None;
            return false;
        };
        if self.init.position == PositionInit::Unknown || self.track.is_none() {
            self.gps_position = Some(p);
            self.init.position = PositionInit::Gps;
        }
        // A warm-start heading meets its first usable course.
        if self.warm_heading_unchecked
            && fref.usable_course
            && let (Some(c), Some(h)) = (
                fix.course_deg,
                self.history.at(fix.t_valid).and_then(|e| e.heading_deg),
            )
        {
            self.warm_heading_unchecked = false;
            let off = wrap_deg_180(c - h);
            if off.abs() > WARM_HEADING_MAX_ERROR_DEG {
                self.reset_heading_to(off, fref.course_sigma_deg);
                self.init.heading = HeadingInit::StoredRejected;
            } else {
                self.init.heading = HeadingInit::StoredConfirmed;
            }
        }
        if self.track.is_some() {
            return false;
        }
        let gyro_yaw_at = |n: &Navigator, t: MonoTime| n.history.at(t).map(|e| e.gyro_yaw_deg);
        let yaw_now = gyro_yaw_at(self, fix.t_valid).unwrap_or(self.gyro_yaw_deg);

        // Heading from 3 s of usable course at a low yaw rate.
        let low_yaw = self
            .prev_fix
            .and_then(|pf| {
                let dt = (fix.t_valid - pf.t_valid).as_secs_f64();
                let y0 = gyro_yaw_at(self, pf.t_valid)?;
                (dt > 0.0).then(|| ((yaw_now - y0) / dt).abs() < INIT_MAX_YAW_RATE_DPS)
            })
            .unwrap_or(false);
        if fref.usable_course && low_yaw {
            let start = *self.course_run_start.get_or_insert(fix.t_valid);
            if fix.t_valid - start >= COURSE_INIT_SPAN
                && let Some(c) = fix.course_deg
            {
                self.start_dead_reckoning(p, c, fref.course_sigma_deg, fix);
                self.init.heading = HeadingInit::GpsCourse;
                return true;
            }
        } else if fref.usable_course {
            self.course_run_start = Some(fix.t_valid);
        } else {
            self.course_run_start = None;
        }

        // Heading from 30 m of straight displacement (slow, or no course from the receiver).
        let forward = self.speed_mps >= 0.0;
        match self.displacement_anchor {
            Some((_, p0, y0)) if forward && (yaw_now - y0).abs() < 3.0 => {
                let d = crate::geodesy::enu_offset(p0, p);
                if d.norm_m() >= DISPLACEMENT_INIT_M {
                    let bearing = crate::units::EnuVelocity {
                        east_mps: d.east_m,
                        north_mps: d.north_m,
                    }
                    .course_deg();
                    let sigma_m = self.noise.gps_uere_m() * fix.quality.hdop.unwrap_or(1.0);
                    let sigma_deg = (2f64.sqrt() * sigma_m / d.norm_m()).atan().to_degrees();
                    self.start_dead_reckoning(p, bearing, sigma_deg, fix);
                    self.init.heading = HeadingInit::GpsDisplacement;
                    return true;
                }
            }
            _ => self.displacement_anchor = forward.then_some((fix.t_valid, p, yaw_now)),
        }
        false
    }

    fn start_dead_reckoning(
        &mut self,
        p: Geodetic,
        heading_deg: f64,
        sigma_deg: f64,
        fix: &GpsFix,
    ) {
        self.track = Some(self.track_now_from_fix(p, heading_deg, fix));
        self.noise.gps_break_run();
        self.heading_filter.reset_heading(sigma_deg);
        self.coupling = Default::default();
        self.position_filter = PositionFilter::new(
            self.noise.gps_uere_m() * fix.quality.hdop.unwrap_or(1.0),
            self.cfg.position_random_walk_m2_per_m,
        );
        if self.joint.is_some() {
            self.joint_flush();
            let white = self.joint_gps_split(fix.quality.hdop.unwrap_or(1.0));
            if let Some(j) = self.joint.as_mut() {
                j.reset_heading(sigma_deg);
                j.reset_position(white);
            }
        }
        self.displacement_anchor = None;
        self.course_run_start = None;
    }

    /// The track at the newest gyro sample from a fix's position and heading at its time
    /// of validity: carried forward by the odometer's distance and the gyro's turn since
    /// then. A fix arrives 0.2 to 0.7 s after its time of validity (latency and a 4800
    /// baud epoch), 2.5 to 9 m at 12.5 m/s: a track started at the fix's position as it
    /// arrives is that far behind the car, which the next fix then shows as a residual
    /// along the track (the joint filter, sure of its position at the reset, took it for
    /// the antenna's offset: 7 m on a simulated garage drive).
    fn track_now_from_fix(&self, p: Geodetic, heading_deg: f64, fix: &GpsFix) -> GeoTrack {
        let mut track = GeoTrack::new(p, heading_deg);
        if let Some(e) = self.history.at(fix.t_valid) {
            let distance = (self.distance_m - self.pending_distance_m) - e.distance_m;
            let turn_deg = -(self.gyro_yaw_deg - e.gyro_yaw_deg);
            if distance.is_finite() && turn_deg.is_finite() {
                track.advance(distance, turn_deg);
            }
        }
        track
    }

    /// Without a direction signal: GPS velocity about 180 deg from the heading at
    /// 1.5 m/s or more means reversing; within 30 deg means forward.
    pub(super) fn infer_reverse(&mut self, fix: &GpsFix, valid: bool) {
        if self.cfg.odometer.has_direction || !valid {
            return;
        }
        let (Some(course), Some(speed), Some(h)) = (
            fix.course_deg,
            fix.speed_mps,
            self.track.map(|t| t.heading_deg),
        ) else {
            return;
        };
        if speed < REVERSE_INFER_MIN_SPEED_MPS {
            return;
        }
        let off = wrap_deg_180(course - h).abs();
        if off > 150.0 {
            self.inferred_reverse = true;
        } else if off < 30.0 {
            self.inferred_reverse = false;
        }
        self.flags.reversing_inferred = self.inferred_reverse;
    }
}
