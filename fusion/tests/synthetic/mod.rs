//! A small synthetic car for the core's own tests: piecewise-constant speed and yaw
//! rate, sensors with stated errors, events in receive order. (The whole-drive tests
//! use the separate simulator in tools/sim, whose models are independent of the core.)
#![allow(dead_code)]

use gpsdr_fusion::geodesy::{GeoTrack, Geodetic};
use gpsdr_fusion::{
    GpsFix, GpsQuality, GyroSample, MonoTime, OdometerReading, OdometerSample, Span,
};

/// Deterministic noise (xorshift64 + Box-Muller).
pub struct Noise(u64);
impl Noise {
    pub fn new(seed: u64) -> Self {
        Noise(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    pub fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    pub fn gauss(&mut self, sigma: f64) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        sigma * (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// One leg of the drive: `secs` at `speed_mps` (start -> end, linear) turning at
/// `yaw_ccw_dps`.
#[derive(Clone, Copy, Debug)]
pub struct Leg {
    pub secs: f64,
    pub speed_start_mps: f64,
    pub speed_end_mps: f64,
    pub yaw_ccw_dps: f64,
}

pub fn leg(secs: f64, speed_mps: f64, yaw_ccw_dps: f64) -> Leg {
    Leg {
        secs,
        speed_start_mps: speed_mps,
        speed_end_mps: speed_mps,
        yaw_ccw_dps,
    }
}

pub fn ramp(secs: f64, from_mps: f64, to_mps: f64) -> Leg {
    Leg {
        secs,
        speed_start_mps: from_mps,
        speed_end_mps: to_mps,
        yaw_ccw_dps: 0.0,
    }
}

/// A straight drive from a standstill of `still_s`: each `(ramp_s, to_mps, hold_s)` a
/// linear ramp to `to_mps`, then `hold_s` at it.
pub fn straight(still_s: f64, steps: &[(f64, f64, f64)]) -> Vec<Leg> {
    let mut legs = vec![leg(still_s, 0.0, 0.0)];
    let mut v = 0.0;
    for &(ramp_s, to_mps, hold_s) in steps {
        legs.push(ramp(ramp_s, v, to_mps));
        legs.push(leg(hold_s, to_mps, 0.0));
        v = to_mps;
    }
    legs
}

#[derive(Clone, Debug)]
pub struct Sensors {
    pub gyro_bias_dps: f64,
    /// The bias jumps to this value at this time (s), as after a temperature change.
    pub gyro_bias_step: Option<(f64, f64)>,
    pub gyro_sf_err: f64,
    pub gyro_noise_dps: f64,
    pub gyro_lsb_dps: f64,
    pub gyro_hz: f64,
    /// True metres per pulse (the filter assumes the nominal 0.4203).
    pub metres_per_pulse: f64,
    pub odo_hz: f64,
    pub gps_latency_s: f64,
    pub gps_pos_sigma_m: f64,
    pub gps_course_sigma_deg: f64,
    pub gps_speed_sigma_mps: f64,
    /// GPS is off in these [start, end) intervals, seconds from the start.
    pub outages: Vec<(f64, f64)>,
    pub gps: bool,
    /// The odometer carries the direction of travel (else pulses are always positive).
    pub direction_signal: bool,
    /// GPS fixes carry a course (some receivers at low speed do not).
    pub gps_course: bool,
}

impl Default for Sensors {
    fn default() -> Self {
        Sensors {
            gyro_bias_dps: 0.0,
            gyro_bias_step: None,
            gyro_sf_err: 0.0,
            gyro_noise_dps: 0.1,
            gyro_lsb_dps: 0.01,
            gyro_hz: 100.0,
            metres_per_pulse: 0.4203,
            odo_hz: 50.0,
            gps_latency_s: 0.2,
            gps_pos_sigma_m: 1.0,
            gps_course_sigma_deg: 0.3,
            gps_speed_sigma_mps: 0.05,
            outages: Vec::new(),
            gps: true,
            direction_signal: true,
            gps_course: true,
        }
    }
}

#[derive(Clone, Copy, Debug)]
pub enum Event {
    Gyro(GyroSample),
    Odo(OdometerSample),
    Gps(GpsFix),
}

#[derive(Clone, Copy, Debug)]
pub struct Truth {
    pub t: MonoTime,
    pub position: Geodetic,
    pub heading_deg: f64,
    pub speed_mps: f64,
}

pub struct Drive {
    /// (receive time, event), sorted by receive time.
    pub events: Vec<(MonoTime, Event)>,
    /// Truth at every gyro sample.
    pub truth: Vec<Truth>,
}

pub const START: Geodetic = Geodetic {
    lat_deg: 37.5,
    lon_deg: 127.0,
    h_m: 50.0,
};
const T0_S: f64 = 100.0;

pub fn simulate(legs: &[Leg], heading0_deg: f64, s: &Sensors, seed: u64) -> Drive {
    let mut noise = Noise::new(seed);
    let dt = 1.0 / s.gyro_hz;
    let mut truth_track = GeoTrack::new(START, heading0_deg);
    let mut events = Vec::new();
    let mut truth = Vec::new();
    let mut t = 0.0;
    let mut pulse_acc = 0.0;
    let mut pulses_since = 0i64;
    let mut next_odo = 0.0;
    let mut next_gps = 1.0;
    let total: f64 = legs.iter().map(|l| l.secs).sum();
    let n = (total / dt).round() as usize;
    let mut leg_i = 0;
    let mut leg_t0 = 0.0;
    for _ in 0..n {
        while leg_i + 1 < legs.len() && t >= leg_t0 + legs[leg_i].secs - 1e-9 {
            leg_t0 += legs[leg_i].secs;
            leg_i += 1;
        }
        let l = legs[leg_i];
        let f = ((t - leg_t0) / l.secs).clamp(0.0, 1.0);
        let speed = l.speed_start_mps + f * (l.speed_end_mps - l.speed_start_mps);
        let yaw = l.yaw_ccw_dps;
        // Advance the truth over [t, t + dt].
        truth_track.advance(speed * dt, -yaw * dt);
        pulse_acc += speed.abs() * dt / s.metres_per_pulse;
        t += dt;
        let tv = MonoTime::from_secs_f64(T0_S + t);
        let bias = match s.gyro_bias_step {
            Some((t_step, b)) if t >= t_step => b,
            _ => s.gyro_bias_dps,
        };
        let mut g = yaw * (1.0 + s.gyro_sf_err) + bias + noise.gauss(s.gyro_noise_dps);
        if s.gyro_lsb_dps > 0.0 {
            g = (g / s.gyro_lsb_dps).round() * s.gyro_lsb_dps;
        }
        events.push((
            tv,
            Event::Gyro(GyroSample {
                t_valid: tv,
                raw: g,
            }),
        ));
        truth.push(Truth {
            t: tv,
            position: truth_track.position,
            heading_deg: truth_track.heading_deg,
            speed_mps: speed,
        });
        let whole = pulse_acc.floor();
        pulses_since += whole as i64;
        pulse_acc -= whole;
        if t >= next_odo - 1e-9 {
            next_odo += 1.0 / s.odo_hz;
            let sign = if speed < 0.0 && s.direction_signal {
                -1
            } else {
                1
            };
            events.push((
                tv,
                Event::Odo(OdometerSample {
                    t_valid: tv,
                    reading: OdometerReading::Pulses {
                        delta: (sign * pulses_since) as f64,
                    },
                }),
            ));
            pulses_since = 0;
        }
        if s.gps && t >= next_gps - 1e-9 {
            next_gps += 1.0;
            if !s.outages.iter().any(|&(a, b)| t >= a && t < b) {
                let tr = truth_track;
                let p = Geodetic {
                    lat_deg: tr.position.lat_deg + noise.gauss(s.gps_pos_sigma_m) / 111_000.0,
                    lon_deg: tr.position.lon_deg + noise.gauss(s.gps_pos_sigma_m) / 88_000.0,
                    h_m: tr.position.h_m,
                };
                let rx = tv + Span::from_secs_f64(s.gps_latency_s);
                let fix = GpsFix {
                    t_valid: tv,
                    t_receive: rx,
                    utc_ns: Some(1_700_000_000_000_000_000 + (t * 1e9) as i64),
                    position: Some(p),
                    speed_mps: Some((speed.abs() + noise.gauss(s.gps_speed_sigma_mps)).max(0.0)),
                    // GPS course is the direction of travel: backwards while reversing.
                    course_deg: {
                        let back = if speed < 0.0 { 180.0 } else { 0.0 };
                        let c = (tr.heading_deg + back + noise.gauss(s.gps_course_sigma_deg))
                            .rem_euclid(360.0);
                        s.gps_course.then_some(c)
                    },
                    quality: GpsQuality {
                        gga_quality: 1,
                        rmc_active: Some(true),
                        satellites: Some(9),
                        hdop: Some(0.9),
                        speed_mps: Some(speed.abs()),
                    },
                };
                events.push((rx, Event::Gps(fix)));
            }
        }
    }
    // Receive order; a stable sort keeps same-time samples in emission order.
    events.sort_by_key(|(t, _)| *t);
    Drive { events, truth }
}

/// Feed every event to `nav`, returning the poses (one per gyro sample).
pub fn run(nav: &mut gpsdr_fusion::Navigator, drive: &Drive) -> Vec<gpsdr_fusion::Pose> {
    let mut poses = Vec::with_capacity(drive.truth.len());
    for (_, e) in &drive.events {
        match *e {
            Event::Gyro(g) => poses.push(nav.on_gyro(g)),
            Event::Odo(o) => nav.on_odometer(o),
            Event::Gps(f) => nav.on_gps(f),
        }
    }
    poses
}
