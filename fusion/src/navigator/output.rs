//! The pose: what the core publishes for every gyro sample.

use super::*;

impl Navigator {
    pub(super) fn mode(&self, t: MonoTime) -> FusionMode {
        let gps_valid_recent = self
            .last_valid_fix
            .is_some_and(|tf| t - tf < GPS_TIMEOUT + Span::from_ms(500));
        FusionMode::of(
            self.track.is_some(),
            gps_valid_recent,
            self.gps_position.is_some(),
        )
    }

    pub(super) fn pose(&mut self, t: MonoTime) -> Pose {
        let pose = self.make_pose(t);
        if let Some(j) = self.joint.as_mut() {
            j.log_pose();
        }
        // "Since the last pose" flags.
        self.flags.reacquired = false;
        pose
    }

    /// The heading filter's sigma grown from the last window's close to `t`, as the
    /// next close will grow it: the pose's heading has drifted by the scale and bias
    /// errors over the yaw turned since then, which the filter's covariance does not
    /// hold until that close.
    fn heading_sigma_now_deg(&self, t: MonoTime) -> f64 {
        match (self.window_start, self.window_start_raw_int) {
            (Some(t0), Some(raw0)) if t > t0 => {
                let dt = (t - t0).as_secs_f64();
                let i_v = (self.raw_int - raw0) - self.gyro.bias_units * dt;
                self.heading_filter
                    .heading_sigma_after_deg(dt, i_v, self.gyro.sf_dps_per_unit)
            }
            _ => self.heading_filter.heading_sigma_deg(),
        }
    }

    fn make_pose(&mut self, t: MonoTime) -> Pose {
        let (position, heading) = match self.track {
            Some(tr) => (Some(tr.position), Some(tr.heading_deg)),
            None => (self.gps_position, None),
        };
        let position = position.map(|p| Geodetic {
            h_m: self.altitude_m.unwrap_or(p.h_m),
            ..p
        });
        let tracked = self.track.is_some();
        let (p, drms, ellipse, heading_sigma) = match self.joint_pose_sigmas() {
            Some((p, h)) => {
                let mut f = PositionFilter::new(0.0, 0.0);
                f.p = p;
                (p, f.drms_m(), f.ellipse(), h)
            }
            None => (
                self.position_filter.p,
                self.position_filter.drms_m(),
                self.position_filter.ellipse(),
                if tracked {
                    self.heading_sigma_now_deg(t)
                } else {
                    0.0
                },
            ),
        };
        Pose {
            t,
            utc_ns: self.utc_offset_ns.map(|o| t.as_ns() + o),
            position,
            altitude_held: true,
            velocity: heading.map_or_else(EnuVelocity::default, |h| {
                EnuVelocity::from_speed_heading(self.speed_mps, h)
            }),
            heading_deg: heading,
            speed_mps: self.speed_mps,
            yaw_rate_dps: self.yaw_rate_dps,
            distance_m: self.distance_m,
            motion_class: self.motion_class,
            mode: self.mode(t),
            gyro_bias_dps: self.gyro.bias_dps(),
            gyro_sf: self.gyro.sf_dps_per_unit,
            gyro_bias_sigma_dps: self.bias_sigma_units() * self.gyro.sf_dps_per_unit,
            odo_scale: self.odo_scale,
            position_cov_m2: [[p[(0, 0)], p[(0, 1)]], [p[(1, 0)], p[(1, 1)]]],
            h_err_1sigma_m: tracked.then_some(drms),
            ellipse,
            heading_sigma_deg: tracked.then_some(heading_sigma),
            flags: PoseFlags {
                gyro_gap: self
                    .last_gyro_gap
                    .is_some_and(|tg| t - tg < Span::from_ms(1_000)),
                noise_clamped: self.learnt.clamped,
                ..self.flags
            },
            init: self.init,
            faults: self.faults,
            gates: self.gates,
            learnt: self.learnt,
            updates: std::mem::take(&mut self.updates),
        }
    }
}
