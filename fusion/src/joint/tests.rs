use super::state::{BI, GE, K, PE, PN, SF, TH};
use super::*;
use crate::error_coupling::ErrorCoupling;
use crate::heading_filter::{HeadingFilter, HeadingNoise};
use crate::position_filter::PositionFilter;
use crate::units::Enu;
use crate::velocity_filter::VelocityFilter;

fn quiet() -> HeadingNoise {
    HeadingNoise::quiet()
}

fn noise(h: HeadingNoise) -> JointNoise {
    JointNoise {
        heading: h,
        odo_scale_random_walk_per_rt_s: 0.0,
        position_random_walk_m2_per_m: 0.0,
    }
}

const GPS: GpsErrorModel = GpsErrorModel {
    tau_s: 60.0,
    sigma_m: 3.0,
};

/// Deterministic noise for the property tests (xorshift64); the smoother's tests too.
pub(in crate::joint) struct Rng(pub(in crate::joint) u64);
impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    pub(in crate::joint) fn gauss(&mut self, s: f64) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        s * (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// Propagated once over a window of steps, the joint covariance is what the cascade's
/// coupling grows step by step (`error_coupling.rs`, itself tested against geometry),
/// for the position, the yaw and the odometer scale, turning and with a bias and scale
/// error: the sums per window lose nothing.
#[test]
fn one_propagation_per_window_equals_the_cascades_growth_per_step() {
    let sf = 1.0;
    let mut j = JointFilter::new(1.0, 0.02, 0.05, 0.004, 0.0, GPS);
    let mut head = HeadingFilter::new(1.0, 0.02, 0.05, quiet());
    let mut pos = PositionFilter::new(0.0, 0.0);
    let mut vel = VelocityFilter::new(0.004, 0.0);
    let mut c = ErrorCoupling::default();
    // The cascade's heading filter moves at window closes; to compare step by step,
    // its Phi is applied per step (the same transition, finer).
    let dt = 0.01;
    let mut h = 30.0;
    for step in 0..200 {
        let rate = if step < 100 { 0.0 } else { 20.0 };
        let v_units = rate / sf;
        // The cascade: position grows from the heading state at the step's middle.
        head.predict(0.5 * dt, v_units * 0.5 * dt, sf);
        let turn = -rate * dt;
        let h_mid = h + 0.5 * turn;
        c.dr_step(&mut pos, &mut head, &mut vel, 0.2, h_mid, 0.4203);
        head.predict(0.5 * dt, v_units * 0.5 * dt, sf);
        j.dr_step(dt, v_units, 0.2, h_mid, 0.4203);
        h += turn;
    }
    c.sync(&mut pos, &mut head, &mut vel);
    j.propagate(None, sf, &noise(quiet()));
    let jp = j.p;
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs()));
    for (r, cr) in [(PE, 0), (PN, 1)] {
        for (s, cs) in [(PE, 0), (PN, 1)] {
            assert!(
                close(jp[(r, s)], pos.p[(cr, cs)]),
                "pos {r},{s}: {} vs {}",
                jp[(r, s)],
                pos.p[(cr, cs)]
            );
        }
        for (s, cs) in [(TH, 0), (SF, 1), (BI, 2)] {
            assert!(
                close(jp[(r, s)], c.c_heading[(cr, cs)]),
                "cross {r},{s}: {} vs {}",
                jp[(r, s)],
                c.c_heading[(cr, cs)]
            );
        }
        assert!(close(jp[(r, K)], c.c_scale[cr]));
    }
    for (s, cs) in [(TH, 0), (SF, 1), (BI, 2)] {
        assert!(close(jp[(TH, s)], head.p[(0, cs)]));
    }
    // The GPS error states and the clone did not move the position.
    assert_eq!(jp[(PE, GE)], 0.0);
    assert!(jp[(PE, PE)] > 0.1, "{}", jp[(PE, PE)]);
}

/// Property: whatever the sequence of steps, propagations, updates of every kind, clones
/// and resets, with whatever finite inputs, the covariance stays symmetric, positive
/// semi-definite, and definite without the clone.
#[test]
fn the_covariance_stays_symmetric_and_positive_definite_under_any_sequence() {
    let mut rng = Rng(0x5EED_1234_5678_9ABC);
    let hn = HeadingNoise::typical();
    let n = JointNoise {
        heading: hn,
        odo_scale_random_walk_per_rt_s: 1e-5 * 0.4203,
        position_random_walk_m2_per_m: 0.01,
    };
    for case in 0..200 {
        let mut j = JointFilter::new(
            rng.uniform() * 180.0,
            rng.uniform() * 0.05,
            rng.uniform() * 2.0,
            rng.uniform() * 0.02,
            rng.uniform() * 50.0,
            GPS,
        );
        for _ in 0..300 {
            let dt = 0.01 + rng.uniform() * 2.0;
            match (rng.uniform() * 10.0) as u32 {
                0 | 1 => {
                    for _ in 0..(rng.uniform() * 200.0) as u32 {
                        j.dr_step(
                            0.01,
                            rng.gauss(20.0),
                            rng.uniform() * 0.5,
                            rng.uniform() * 360.0,
                            0.4203,
                        );
                    }
                }
                2 => {
                    let i = if rng.uniform() < 0.5 {
                        None
                    } else {
                        Some(rng.gauss(50.0))
                    };
                    j.propagate(i, 1.0 + rng.gauss(0.02), &n);
                    if rng.uniform() < 0.7 {
                        j.take_clone();
                    }
                }
                3 => {
                    let total = rng.uniform().powi(2) * 0.1 * dt;
                    let _ = j.update_zero_rate(
                        rng.gauss(1.0),
                        dt,
                        rng.uniform() * 0.5,
                        1.0,
                        ZeroRateNoise {
                            total_var: total,
                            reference_var: total * rng.uniform(),
                        },
                        0.01,
                    );
                }
                4 => {
                    let m = TurnMeasurement {
                        gyro_dtheta_deg: rng.gauss(90.0),
                        ref_dtheta_deg: rng.gauss(90.0),
                        ref_sigma_deg: 0.3 + rng.uniform(),
                        dt_s: dt * 10.0,
                    };
                    let _ = j.update_turn(m, 1.0, 0.01, Some(10.8));
                }
                5 => {
                    let _ = j.update_absolute(rng.gauss(5.0), 0.3 + rng.uniform(), None);
                }
                6 => {
                    let _ = j.update_position(
                        Enu::new(rng.gauss(20.0), rng.gauss(20.0)),
                        rng.uniform() * 360.0,
                        0.1 + rng.uniform() * 3.0,
                    );
                }
                7 => {
                    let _ = j.update_speed(
                        15.0 + rng.gauss(0.5),
                        15.0,
                        35.0,
                        0.06 + rng.uniform() * 0.1,
                        Some(10.8),
                    );
                }
                8 => {
                    j.set_gps_model(GpsErrorModel {
                        tau_s: 5.0 + rng.uniform() * 300.0,
                        sigma_m: rng.uniform() * 10.0,
                    });
                    if rng.uniform() < 0.3 {
                        j.reset_position(0.1 + rng.uniform());
                    }
                }
                _ => match (rng.uniform() * 4.0) as u32 {
                    0 => j.reset_heading(rng.uniform() * 10.0 + 0.1),
                    1 => j.widen_bias(1.0 + rng.uniform() * 5.0),
                    2 => j.add_heading_var(rng.uniform() * 25.0),
                    _ => j.set_bias_var(rng.uniform() * 0.01 + 1e-6),
                },
            }
            let p = j.p;
            assert_eq!(p, p.transpose(), "case {case}: asymmetric");
            let without_clone = p.fixed_view::<9, 9>(0, 0).into_owned();
            let e8 = without_clone.symmetric_eigenvalues().min();
            let e9 = p.symmetric_eigenvalues().min();
            let scale = p.diagonal().max();
            assert!(
                e8 > -1e-12 * scale && e9 > -1e-10 * scale,
                "case {case}: eigenvalues {e8} {e9} (scale {scale})"
            );
            assert!(p.iter().all(|x| x.is_finite()), "case {case}");
        }
    }
}

/// The clone makes a zero-rate window's gyro noise the prediction's: after a window whose
/// yaw change was all white noise, the heading is corrected by it (the cascade's update
/// cannot: its H has no yaw), and the bias learns what the cascade's would.
#[test]
fn a_cloned_zero_rate_window_corrects_the_yaw_it_measured() {
    let hn = HeadingNoise {
        gyro_noise_dps_rt_hz: 0.1,
        ..quiet()
    };
    let n = noise(hn);
    let mut j = JointFilter::new(0.5, 0.0, 0.1, 0.0, 1.0, GPS);
    j.take_clone();
    for _ in 0..100 {
        j.dr_step(0.01, 0.0, 0.0, 0.0, 1.0);
    }
    j.propagate(Some(0.0), 1.0, &n);
    let before = j.p[(TH, TH)];
    let (c, inn) = j.update_zero_rate(
        0.1,
        1.0,
        0.0,
        1.0,
        ZeroRateNoise {
            total_var: 0.01 + 1e-6,
            reference_var: 1e-6,
        },
        0.1,
    );
    assert_eq!(inn.outcome, crate::kalman::Outcome::Applied);
    assert!(
        c.heading.d_theta_deg > 0.0 && c.heading.d_vbias < 0.0,
        "{c:?}"
    );
    assert!(j.p[(TH, TH)] < before);
    // The cascade's own bias gain from the same window, for comparison.
    let mut h = HeadingFilter::new(0.5, 0.0, 0.1, hn);
    h.predict(1.0, 0.0, 1.0);
    let (hc, _) = h.update_zero_rate(
        0.1,
        1.0,
        1.0,
        (true, crate::heading_filter::StopRateVar::Configured),
        0.0,
    );
    assert!(
        (hc.d_vbias - c.heading.d_vbias).abs() < 0.01 * hc.d_vbias.abs(),
        "{} vs {}",
        hc.d_vbias,
        c.heading.d_vbias
    );
}

/// A fix's residual is shared between the dead reckoning's position error and the GPS
/// error state; the GPS error estimate decays with the correlation time.
#[test]
fn the_gps_error_state_takes_part_of_a_fix_and_fades() {
    let mut j = JointFilter::new(1.0, 0.0, 0.0, 0.0, 3.0, GPS);
    let (c, _) = j.update_position(Enu::new(4.0, 0.0), 0.0, 0.5);
    let g = j.gps_error();
    assert!(c.d_position.east_m > 0.0 && g.east_m < 0.0, "{c:?} {g:?}");
    // 60 s later the estimate is down to exp(-1) of itself.
    for _ in 0..6000 {
        j.dr_step(0.01, 0.0, 0.0, 0.0, 1.0);
    }
    j.propagate(None, 1.0, &noise(quiet()));
    let faded = j.gps_error().east_m / g.east_m;
    assert!((faded - (-1.0f64).exp()).abs() < 1e-6, "{faded}");
}

/// The pose's sigmas between two closes are what the next propagation will make of the
/// steps since the last one (without changing the filter).
#[test]
fn the_poses_sigmas_are_the_next_propagations() {
    let hn = HeadingNoise {
        gyro_noise_dps_rt_hz: 0.05,
        sf_random_walk_per_rt_s: 1e-5,
        bias_random_walk_units_per_rt_s: 0.0017,
        ..quiet()
    };
    let n = JointNoise {
        heading: hn,
        odo_scale_random_walk_per_rt_s: 1e-5,
        position_random_walk_m2_per_m: 0.01,
    };
    let mut j = JointFilter::new(2.0, 0.02, 0.1, 0.01, 5.0, GPS);
    for i in 0..150 {
        j.dr_step(0.01, 15.0, 0.25, 10.0 + 0.15 * i as f64, 0.4203);
    }
    let before = j.clone();
    let pos = j.position_cov_now(1.0, &n);
    let head = j.heading_sigma_now_deg(1.0, &n);
    assert_eq!(j, before);
    j.propagate(None, 1.0, &n);
    for r in 0..2 {
        for c in 0..2 {
            let (a, b) = (pos[(r, c)], j.p[(r, c)]);
            assert!(
                (a - b).abs() < 1e-9 * (1.0 + b.abs()),
                "{r},{c}: {a} vs {b}"
            );
        }
    }
    assert!((head - j.heading_sigma_deg()).abs() < 1e-12);
}
