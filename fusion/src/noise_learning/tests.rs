use super::*;
use crate::units::Enu;

/// A deterministic normal(0, 1) stream (Box-Muller over a small LCG).
struct Noise(u64);

impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// One stop window of `n` samples of white noise `sigma` around `bias`: (mean, std).
fn stop_window(rng: &mut Noise, n: u32, bias: f64, sigma: f64) -> (f64, f64) {
    let v: Vec<f64> = (0..n).map(|_| bias + sigma * rng.normal()).collect();
    let mean = v.iter().sum::<f64>() / f64::from(n);
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / f64::from(n);
    (mean, var.sqrt())
}

#[test]
fn a_phone_gyro_at_10_hz_is_learnt_from_60_s_of_stops() {
    // 0.11 deg/s per sample at 10 Hz: 0.035 deg/s/sqrt(Hz). The seed is an ESC's 0.011.
    let mut l = NoiseLearner::new(true, 0.011, 0.0017, 0.01, 3.33);
    let mut rng = Noise(7);
    for k in 0..60 {
        let w = stop_window(&mut rng, 10, 0.65, 0.11);
        l.on_window(f64::from(k), 10, 1.0, Some(w), k > 0);
    }
    let d = l.gyro_density_dps_rt_hz().unwrap();
    assert!((d / 0.0348 - 1.0).abs() < 0.2, "density {d}");
    let var = l.stop_mean_var(1.0, 0.11).unwrap();
    assert!(
        (var.sqrt() / 0.0348 - 1.0).abs() < 0.3,
        "a window's mean-rate sigma {}",
        var.sqrt()
    );
    let s = l.learnt();
    assert!((s.gyro_rate_hz - 10.0).abs() < 1e-9);
    assert_eq!(s.stop_windows, 60);
    assert!(!s.clamped);
}

#[test]
fn vibration_correlated_over_the_window_shows_in_the_allan_variance() {
    // Each window's mean wanders by 0.1 deg/s (a slow vibration), its samples only 0.05:
    // the samples' variance over their number says 0.016, the Allan pairs about 0.1.
    let mut l = NoiseLearner::new(true, 0.011, 0.0017, 0.0, 3.33);
    let mut rng = Noise(3);
    for k in 0..100 {
        let bias = 0.3 + 0.1 * rng.normal();
        let (m, s) = stop_window(&mut rng, 100, bias, 0.05);
        l.on_window(f64::from(k), 100, 1.0, Some((m, s)), k > 0);
    }
    let sigma = l.stop_mean_var(1.0, 0.05).unwrap().sqrt();
    assert!((0.08..0.13).contains(&sigma), "{sigma}");
}

#[test]
fn a_creeping_car_does_not_blow_the_estimate_up_and_a_broken_gyro_is_clamped() {
    let mut l = NoiseLearner::new(true, 0.011, 0.0017, 0.0, 3.33);
    let mut rng = Noise(11);
    for k in 0..30 {
        let w = stop_window(&mut rng, 100, 0.0, 0.06);
        l.on_window(f64::from(k), 100, 1.0, Some(w), k > 0);
    }
    // Three windows of a car creeping through a turn (std 3 deg/s) barely move it.
    for _ in 0..3 {
        l.on_window(31.0, 100, 1.0, Some((2.0, 3.0)), true);
    }
    let s = l.stop_sample_sigma_dps().unwrap();
    assert!(s < 0.12, "{s}");
    // A gyro whose stops show 10 deg/s of noise: held at the bound, flagged.
    let mut broken = NoiseLearner::new(true, 0.011, 0.0017, 0.0, 3.33);
    for k in 0..30 {
        broken.on_window(f64::from(k), 100, 1.0, Some((0.0, 10.0)), k > 0);
    }
    let s = broken.learnt();
    assert!(s.clamped);
    assert_eq!(s.stop_sample_sigma_dps, bounds::SAMPLE_SIGMA_MAX_DPS);
}

#[test]
fn nothing_is_learnt_when_learning_is_off_or_from_non_finite_values() {
    let mut off = NoiseLearner::new(false, 0.011, 0.0017, 0.0, 3.33);
    off.on_window(1.0, 100, 1.0, Some((0.0, 0.5)), true);
    off.on_course(1.0, 1.0, 10.0, 0.5, 10.0);
    assert_eq!(off.gyro_density_dps_rt_hz(), None);
    assert_eq!(off.stop_mean_var(1.0, 0.5), None);
    assert_eq!(off.course_var_factor(), 1.0);
    let mut l = NoiseLearner::new(true, 0.011, 0.0017, 0.0, 3.33);
    l.on_window(1.0, 100, 1.0, Some((f64::NAN, f64::NAN)), false);
    l.on_course(1.0, f64::NAN, 10.0, 0.5, 10.0);
    let s = l.learnt();
    assert_eq!(s.course_residuals, 0);
    assert!(s.stop_sample_sigma_dps.is_finite());
}

/// Courses at 1 Hz through a drive of alternating turns: the course is the heading
/// low-passed with time constant `tau_s` (integrated at 100 Hz, as a receiver's filter
/// runs) plus first-order correlated noise of correlation `rho` between fixes.
fn learn_courses(tau_s: f64, rho: f64, seed: u64) -> NoiseLearner {
    learn_courses_with_arm(tau_s, rho, seed, 0.0, |_| 15.0)
}

/// [`learn_courses`] with the antenna `arm_m` ahead of the rear axle (its course
/// `atan(omega arm / v)` off the heading before the receiver smooths it), at the speed
/// `speed(k)` m/s in second `k`.
fn learn_courses_with_arm(
    tau_s: f64,
    rho: f64,
    seed: u64,
    arm_m: f64,
    speed: impl Fn(u32) -> f64,
) -> NoiseLearner {
    let mut l = NoiseLearner::new(true, 0.011, 0.0017, 0.0, 3.33);
    let mut rng = Noise(seed);
    let (mut heading, mut smoothed, mut e) = (10.0f64, 10.0f64, 0.0);
    let sigma = 0.5;
    for k in 0..400 {
        // Yaw rate: 10 s turns at +-8 deg/s between 10 s straights (clockwise heading).
        let rate: f64 = match k % 40 {
            0..=9 => 8.0,
            20..=29 => -8.0,
            _ => 0.0,
        };
        let v = speed(k);
        let antenna = (rate.to_radians() * arm_m / v).atan().to_degrees();
        for _ in 0..100 {
            heading += rate * 0.01;
            if tau_s > 0.0 {
                smoothed += (heading + antenna - smoothed) * 0.01 / tau_s;
            } else {
                smoothed = heading + antenna;
            }
        }
        e = rho * e + (1.0 - rho * rho).sqrt() * sigma * rng.normal();
        l.on_course(f64::from(k), heading, smoothed + e, sigma, v);
    }
    l
}

#[test]
fn the_course_smoothing_is_learnt_within_0_1_s() {
    for tau in [0.0, 0.5, 1.0, 1.5] {
        let mut l = learn_courses(tau, 0.0, 5);
        let got = l.course_lag_s();
        assert!((got - tau).abs() < 0.1, "tau {tau}: {got}");
    }
}

#[test]
fn the_lever_arm_is_learnt_beside_the_smoothing_not_folded_into_it() {
    // A phone 1.9 m ahead of the rear axle, smoothing 1 s, speeds changing between 6 and
    // 16 m/s (at one speed a lead of arm / v could pass for a shorter lag).
    let speed = |k: u32| 11.0 + 5.0 * (f64::from(k) / 37.0).sin();
    let mut l = learn_courses_with_arm(1.0, 0.0, 5, 1.9, speed);
    let (lag, arm) = (l.course_lag_s(), l.course_lever_m());
    assert!((lag - 1.0).abs() < 0.1, "lag {lag}");
    assert!((arm - 1.9).abs() < 0.3, "arm {arm}");
    // No arm: none learnt.
    let mut l = learn_courses_with_arm(1.0, 0.0, 5, 0.0, speed);
    let arm = l.course_lever_m();
    assert!(arm.abs() < 0.3, "arm {arm}");
}

#[test]
fn a_smoothed_course_counts_once_a_white_one_as_it_is() {
    let mut white = learn_courses(0.0, 0.0, 9);
    let f = white.course_var_factor();
    assert!((0.6..1.6).contains(&f), "white: {f}");
    // Correlation 0.6 between fixes: each counts (1.6 / 0.4) = 4 times over.
    let mut smooth = learn_courses(1.0, 0.6, 9);
    let f = smooth.course_var_factor();
    assert!(
        (2.5..6.0).contains(&f),
        "smoothed: {f} {:?}",
        smooth.learnt()
    );
    assert!(!smooth.learnt().clamped);
}

#[test]
fn the_bias_random_walk_is_learnt_from_stop_to_stop_means() {
    // A bias walking at 0.005 deg/s/sqrt(s) (three times the seed), seen in 10 s stops
    // every 60 s; samples 0.06 deg/s at 100 Hz.
    let mut l = NoiseLearner::new(true, 0.011, 0.0017, 0.0, 3.33);
    let mut rng = Noise(21);
    let mut bias = 0.3;
    let mut t = 0.0;
    for _ in 0..150 {
        // 50 s of driving, then a 10 s stop.
        for _ in 0..50 {
            t += 1.0;
            bias += 0.005 * rng.normal();
            l.on_window(t, 100, 1.0, None, false);
        }
        for k in 0..10 {
            t += 1.0;
            bias += 0.005 * rng.normal();
            let w = stop_window(&mut rng, 100, bias, 0.06);
            l.on_window(t, 100, 1.0, Some(w), k > 0);
        }
    }
    let rw = l.bias_random_walk_dps_rt_s().unwrap();
    assert!((rw / 0.005 - 1.0).abs() < 0.3, "{rw}");
}

#[test]
fn a_bias_steadier_than_configured_keeps_the_configured_walk() {
    // The same stops with a bias that never moves: the pairs read about 0, a lower bound
    // of the walk over the seconds a stop averages; the configured 0.0017 holds.
    let mut l = NoiseLearner::new(true, 0.011, 0.0017, 0.0, 3.33);
    let mut rng = Noise(22);
    let mut t = 0.0;
    for _ in 0..60 {
        for _ in 0..50 {
            t += 1.0;
            l.on_window(t, 100, 1.0, None, false);
        }
        for k in 0..10 {
            t += 1.0;
            let w = stop_window(&mut rng, 100, 0.3, 0.06);
            l.on_window(t, 100, 1.0, Some(w), k > 0);
        }
    }
    assert!(l.bias_rw_sq.value.sqrt() < 0.001, "{}", l.bias_rw_sq.value);
    assert_eq!(l.bias_random_walk_dps_rt_s(), Some(0.0017));
}

#[test]
fn a_warm_start_takes_stored_values_in_bounds_and_refuses_a_corrupt_set() {
    let stored = StoredNoise {
        gyro_rate_hz: 10.0,
        stop_sample_sigma_dps: 0.37,
        stop_density_dps_rt_hz: 0.117,
        bias_random_walk_dps_rt_s: 0.004,
        gps_uere_m: 9.5,
    };
    let mut l = NoiseLearner::new(true, 0.011, 0.0017, 0.01, 3.33);
    assert_eq!(l.gps_uere_m(), 3.33);
    assert!(l.warm(stored));
    assert_eq!(l.gps_uere_m(), 9.5);
    let d = l.gyro_density_dps_rt_hz().unwrap();
    assert!((d - 0.37 / 10f64.sqrt()).abs() < 1e-9, "{d}");
    assert!((l.bias_random_walk_dps_rt_s().unwrap() - 0.004).abs() < 1e-9);
    assert!(l.stop_mean_var(1.0, 0.0).is_some());
    // What it would store again is what it took.
    let again = l.stored().unwrap();
    assert!((again.stop_sample_sigma_dps - 0.37).abs() < 1e-9);
    assert_eq!(again.gps_uere_m, 9.5);
    // A 5 deg/s noise, a NaN, a 1 kHz-out-of-range rate: refused, the seeds hold.
    for bad in [
        StoredNoise {
            stop_sample_sigma_dps: 5.0,
            ..stored
        },
        StoredNoise {
            stop_density_dps_rt_hz: f64::NAN,
            ..stored
        },
        StoredNoise {
            gps_uere_m: 100.0,
            ..stored
        },
        StoredNoise {
            gyro_rate_hz: 5_000.0,
            ..stored
        },
    ] {
        let mut l = NoiseLearner::new(true, 0.011, 0.0017, 0.01, 3.33);
        assert!(!l.warm(bad), "{bad:?}");
        assert_eq!(l.gyro_density_dps_rt_hz(), None);
    }
}

#[test]
fn a_coarse_quantisation_or_a_flipped_scale_never_panics() {
    // An LSB of 10 deg/s puts the floor (2.9) above the 2 deg/s cap.
    let mut l = NoiseLearner::new(true, 0.011, 0.0017, 10.0, 3.33);
    for k in 0..10 {
        l.on_window(f64::from(k), 100, 1.0, Some((0.0, 0.5)), k > 0);
    }
    let s = l.learnt();
    assert!(s.stop_sample_sigma_dps <= bounds::SAMPLE_SIGMA_MAX_DPS);
    assert!(l.stop_mean_var(1.0, 0.5).is_some_and(f64::is_finite));
}

/// A drive east along a gentle curve at 15 m/s for `secs`, 1 Hz fixes whose error is a
/// Gauss-Markov process per axis (`sigma_m`, `tau_s`), and dead reckoning whose odometer
/// reads `1 + scale_error` of the distance: the learnt sigma per axis at HDOP 1 in use.
fn learn_gps(sigma_m: f64, tau_s: f64, scale_error: f64, secs: u32, hdop: f64) -> NoiseLearner {
    use crate::geodesy::{Geodetic, LocalFrame};
    let frame = LocalFrame::new(Geodetic::new(37.5, 127.0, 0.0));
    let at = |e: f64, n: f64| frame.enu_to_geodetic(Enu::new(e, n), 0.0);
    let mut l = NoiseLearner::new(true, 0.011, 0.0017, 0.01, 3.33);
    let mut rng = Noise(7);
    let rho = (-1.0 / tau_s).exp();
    let (mut ee, mut en) = (sigma_m * rng.normal(), sigma_m * rng.normal());
    for k in 0..secs {
        let t = f64::from(k);
        // A curve of 5 km radius: the chords stay within the path limit.
        let (a, r) = (15.0 * t / 5_000.0, 5_000.0);
        let (te, tn) = (r * a.sin(), r * (1.0 - a.cos()));
        let gps = at(te + hdop * ee, tn + hdop * en);
        let dr = at(te * (1.0 + scale_error), tn * (1.0 + scale_error));
        l.on_gps_fix(gps_position::FixSample {
            t_s: t,
            gps,
            dr,
            corrections: Enu::ZERO,
            path_m: 15.0 * t * (1.0 + scale_error),
            hdop,
        });
        let q = (1.0 - rho * rho).sqrt() * sigma_m;
        ee = rho * ee + q * rng.normal();
        en = rho * en + q * rng.normal();
    }
    l
}

#[test]
fn the_gps_position_noise_is_learnt_from_displacements_against_dead_reckoning() {
    // A phone: 10 m per axis, correlated over 60 s, an hour of driving; the odometer 1 %
    // long (a trend the regression on the chord takes out), HDOP 0.9.
    let mut l = learn_gps(10.0, 60.0, 0.01, 3_600, 0.9);
    let u = l.gps_uere_m();
    assert!((u / 10.0 - 1.0).abs() < 0.15, "{u}");
    let n = l.learnt();
    assert!((30.0..=120.0).contains(&n.gps_tau_s), "{n:?}");
    assert!(!n.clamped);
    // A receiver as good as the seed is learnt about as such (a u-blox: 3 m), and a
    // better one never lowers it (the estimate is a lower bound).
    let u = learn_gps(3.5, 60.0, 0.0, 3_600, 1.0).gps_uere_m();
    assert!((u / 3.5 - 1.0).abs() < 0.15, "{u}");
    let u = learn_gps(1.5, 60.0, 0.0, 3_600, 1.0).gps_uere_m();
    assert_eq!(u, 3.33);
    // Ten minutes move the seed most of the way, not all of it.
    let u = learn_gps(10.0, 60.0, 0.0, 600, 1.0).gps_uere_m();
    assert!(u > 6.0 && u < 11.0, "{u}");
}

#[test]
fn a_gps_position_noise_beyond_its_bounds_is_held_and_flagged() {
    let mut l = learn_gps(60.0, 30.0, 0.0, 3_600, 1.0);
    assert_eq!(l.gps_uere_m(), bounds::GPS_UERE_M.1);
    assert!(l.learnt().clamped);
    // Standing still teaches nothing (a receiver at rest holds its position).
    let mut still = NoiseLearner::new(true, 0.011, 0.0017, 0.01, 3.33);
    let p = crate::geodesy::Geodetic::new(37.5, 127.0, 0.0);
    for k in 0..600 {
        still.on_gps_fix(gps_position::FixSample {
            t_s: f64::from(k),
            gps: p,
            dr: p,
            corrections: Enu::ZERO,
            path_m: 0.0,
            hdop: 1.0,
        });
    }
    assert_eq!(still.gps_uere_m(), 3.33);
    assert_eq!(still.learnt().gps_tau_s, 0.0);
}

/// Stops of 20 s of 1 s windows (10 samples of 0.3 deg/s a window) every 60 s, the
/// filter coming to each with a bias claim whose error is `claim_error` times its
/// claimed sigma of 0.02 deg/s: the learnt factor on the claimed variance.
fn rest_factor(claim_error: f64) -> f64 {
    let mut l = NoiseLearner::new(true, 0.1, 0.0017, 0.0, 3.33);
    let mut rng = Noise(11);
    let bias = 0.5;
    let mut t = 0.0;
    for _ in 0..40 {
        let claim = bias + claim_error * 0.02 * rng.normal();
        l.on_rest(claim, 0.02f64.powi(2));
        for k in 0..20 {
            t += 1.0;
            let w = stop_window(&mut rng, 10, bias, 0.3);
            l.on_window(t, 10, 1.0, Some(w), k > 0);
        }
        for _ in 0..40 {
            t += 1.0;
            l.on_window(t, 10, 1.0, None, false);
        }
    }
    l.rest_bias_var_factor()
}

#[test]
fn a_bias_claim_that_stops_show_too_confident_is_widened_at_rest() {
    // Honest claims: no widening (the clip and the scatter leave it near 1).
    let honest = rest_factor(1.0);
    assert!(honest < 1.6, "{honest}");
    // Claims 3 times too confident (9 times in variance): widened several times over.
    let optimistic = rest_factor(3.0);
    assert!(optimistic > 3.0, "{optimistic}");
}
