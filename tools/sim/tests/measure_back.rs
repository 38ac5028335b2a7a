//! Every sensor parameter measured back from the generated samples and checked
//! against sensors.toml. Bounds are statistical: each says what it allows for.

use gpsdr_sim::geo::{Ellipsoid, wrap_180};
use gpsdr_sim::sensors::{GpsModel, ZoneKind};
use gpsdr_sim::{Car, Drive, SensorTable, SimOptions, scenario, simulate, truth};

fn table() -> SensorTable {
    SensorTable::committed().unwrap()
}

fn drive(name: &str, seed: u64, car: Car) -> Drive {
    let mut opt = SimOptions::new(seed);
    opt.car = car;
    simulate(&scenario::by_name(name).unwrap(), &table(), opt).unwrap()
}

fn mean(xs: &[f64]) -> f64 {
    xs.iter().sum::<f64>() / xs.len() as f64
}

fn std(xs: &[f64]) -> f64 {
    let m = mean(xs);
    (xs.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (xs.len() - 1) as f64).sqrt()
}

/// Yaw samples while the truth stands still for the first `secs`.
fn standstill_yaw(d: &Drive, secs: f64) -> Vec<f64> {
    d.yaw_rate
        .iter()
        .filter(|s| s.t.as_secs_f64() < secs)
        .map(|s| s.yaw_rate_dps)
        .collect()
}

#[test]
fn standstill_yaw_bias_and_noise_match_the_table() {
    let t = table();
    let p = &t.can_yaw_hyundai;
    let mut biases = Vec::new();
    for seed in 1..=12 {
        let d = drive("demo", seed, Car::Hyundai);
        let ys = standstill_yaw(&d, 20.0);
        let b = mean(&ys);
        // The drawn bias plus the Gauss-Markov part (sigma 0.02) and 2000 samples of
        // 0.06 deg/s noise (0.0013 deg/s).
        let true_b = mean(
            &d.yaw_rate
                .iter()
                .filter(|s| s.t.as_secs_f64() < 20.0)
                .map(|s| s.true_bias_dps)
                .collect::<Vec<_>>(),
        );
        assert!(
            (b - true_b).abs() < 0.005,
            "seed {seed}: measured {b}, true {true_b}"
        );
        assert!(
            b.abs() < 0.5 + 3.0 * p.errors.bias_instability_dps,
            "seed {seed}: {b}"
        );
        let noise = std(&ys);
        eprintln!("seed {seed}: bias {b:.4} (true {true_b:.4}), noise {noise:.4}");
        assert!(
            (noise - p.errors.white_noise_dps).abs() < 0.006,
            "seed {seed}: noise {noise}"
        );
        biases.push(b);
    }
    // Uniform in +-0.5 has sigma 0.29; 12 draws: within 0.15 to 0.40.
    let s = std(&biases);
    eprintln!("standstill biases {biases:.3?}, spread {s:.3}");
    assert!((0.15..0.40).contains(&s), "spread of initial biases {s}");
}

#[test]
fn toyota_yaw_has_the_rav4_offset_and_the_dbc_quantum() {
    let t = table();
    let d = drive("demo", 3, Car::Toyota);
    let ys = standstill_yaw(&d, 20.0);
    // -0.40 deg/s, but 0.06 deg/s of noise does not dither a 0.244 step fully: the
    // mean sticks toward the nearer grid value (-0.316): allow 0.1.
    eprintln!("toyota standstill mean {:.4}", mean(&ys));
    assert!(
        (mean(&ys) + 0.40).abs() < 0.1,
        "standstill mean {}",
        mean(&ys)
    );
    let step = smallest_yaw_step(&d);
    assert!(
        (step - t.can_yaw_toyota.quantum_dps).abs() < 1e-9,
        "step {step}"
    );
    let step = smallest_yaw_step(&drive("demo", 3, Car::Hyundai));
    assert!(
        (step - t.can_yaw_hyundai.quantum_dps).abs() < 1e-9,
        "step {step}"
    );
}

/// The smallest step between two distinct yaw-rate values of the drive (the quantum).
fn smallest_yaw_step(d: &Drive) -> f64 {
    let mut values: Vec<f64> = d.yaw_rate.iter().map(|s| s.yaw_rate_dps).collect();
    values.sort_by(f64::total_cmp);
    values.dedup();
    values
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(f64::INFINITY, f64::min)
}

/// Least-squares slope of (measured - true bias) on the true rate, for rates of one sign.
fn scale_slope(d: &Drive, left: bool) -> f64 {
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for s in &d.yaw_rate {
        let w = d.truth.at(s.t.as_secs_f64()).yaw_rate_dps;
        if (left && w > 5.0) || (!left && w < -5.0) {
            sxy += w * (s.yaw_rate_dps - s.true_bias_dps);
            sxx += w * w;
        }
    }
    sxy / sxx
}

#[test]
fn scale_factor_error_and_asymmetry_are_measured_back_from_turns() {
    let t = table();
    let e = &t.can_yaw_hyundai.errors;
    for seed in [1, 2] {
        let mut opt = SimOptions::new(seed);
        opt.duration_s = Some(700.0);
        let d = simulate(&scenario::turn(), &t, opt).unwrap();
        let left = scale_slope(&d, true) - 1.0;
        let right = scale_slope(&d, false) - 1.0;
        let sf = 0.5 * (left + right);
        let asym = 0.5 * (left - right);
        eprintln!(
            "seed {seed}: sf {sf:.5} (drawn {:.5}), asymmetry {asym:.5}",
            d.draws.yaw_rate.scale_error
        );
        assert!(
            sf.abs() >= e.scale_error_min - 5e-4 && sf.abs() <= e.scale_error_max + 5e-4,
            "sf {sf}"
        );
        assert!(
            (sf - d.draws.yaw_rate.scale_error).abs() < 5e-4,
            "sf {sf} vs {}",
            d.draws.yaw_rate.scale_error
        );
        assert!(
            (asym.abs() - e.scale_asymmetry).abs() < 5e-4,
            "asymmetry {asym}"
        );
    }
    // The tilted variant: yaw rate x cos(20 deg).
    let mut opt = SimOptions::new(1);
    opt.duration_s = Some(700.0);
    opt.tilted = true;
    let d = simulate(&scenario::turn(), &t, opt).unwrap();
    let slope = 0.5 * (scale_slope(&d, true) + scale_slope(&d, false));
    let expect = (1.0 + d.draws.yaw_rate.scale_error)
        * t.gyro_voltage.mount_tilt_variant_deg.to_radians().cos();
    assert!(
        (slope - expect).abs() < 1e-3,
        "tilted slope {slope} vs {expect}"
    );
}

#[test]
fn the_analog_gyro_reads_1650_mv_plus_16_5_mv_per_dps() {
    let t = table();
    let g = &t.gyro_voltage;
    let d = drive("demo", 5, Car::Hyundai);
    let lsb = g.adc_ref_mv / f64::from(1u32 << g.adc_bits);
    let rest: Vec<f64> = d
        .gyro_voltage
        .iter()
        .filter(|s| s.t.as_secs_f64() < 20.0)
        .map(|s| s.mv)
        .collect();
    let bias_mv = g.bias_mv + g.scale_mv_per_dps * d.draws.gyro_voltage.initial_bias_dps;
    // Bias instability (0.02 deg/s = 0.33 mV at 3 sigma 1 mV) and the mean of noise.
    assert!(
        (mean(&rest) - bias_mv).abs() < 1.2,
        "rest {} vs {bias_mv}",
        mean(&rest)
    );
    // Every value is on the ADC grid.
    assert!(
        d.gyro_voltage
            .iter()
            .all(|s| ((s.mv / lsb) - s.adc_code as f64).abs() < 1e-9)
    );
    // Scale: regress voltage on the true rate over the turns.
    let (mut sxy, mut sxx, mut n) = (0.0, 0.0, 0.0);
    let (mut sx, mut sy) = (0.0, 0.0);
    for s in &d.gyro_voltage {
        let w = d.truth.at(s.t.as_secs_f64()).yaw_rate_dps;
        sx += w;
        sy += s.mv;
        sxy += w * s.mv;
        sxx += w * w;
        n += 1.0;
    }
    let slope = (sxy - sx * sy / n) / (sxx - sx * sx / n);
    let sf = slope / g.scale_mv_per_dps - 1.0;
    // Asymmetry and the bias drift during the drive blur it by under 0.4 %.
    assert!(
        (sf - d.draws.gyro_voltage.scale_error).abs() < 0.004,
        "sf {sf}"
    );
}

#[test]
fn odometer_scale_and_low_speed_cut_off_match_the_table() {
    let t = table();
    let mpp = t.odometer.metres_per_pulse();
    for seed in [1, 2, 3] {
        let d = drive("demo", seed, Car::Hyundai);
        let first = d.wheel_pulses.first().unwrap();
        let last = d.wheel_pulses.last().unwrap();
        let rear =
            ((last.pulses[2] - first.pulses[2]) + (last.pulses[3] - first.pulses[3])) as f64 / 2.0;
        let truth_m = d.truth.samples.last().unwrap().odometer_m;
        let k = rear * mpp / truth_m - 1.0;
        eprintln!(
            "seed {seed}: odometer k {k:.5} (drawn {:.5})",
            d.draws.odometer_scale_error
        );
        // One pulse of 3.3 km is 0.013 %, tyre growth at <= 16 m/s under 0.07 %.
        assert!(
            (k - d.draws.odometer_scale_error).abs() < 0.001,
            "seed {seed}: k {k}"
        );
        assert!(k.abs() <= t.odometer.scale_error_max + 0.001);
    }
    // Toyota: wheel speeds 0.8 % low (the RAV4), zero below 2 km/h.
    let d = drive("demo", 4, Car::Toyota);
    let (mut meas, mut tru) = (0.0, 0.0);
    for s in &d.wheel_speeds {
        let v = d.truth.at(s.t.as_secs_f64()).speed_mps * 3.6;
        if v > 30.0 && v < 60.0 {
            meas += 0.5 * (s.speeds_kmh[2] + s.speeds_kmh[3]);
            tru += v;
        }
        if v.abs() < 1.5 {
            assert_eq!(s.speeds_kmh, [0.0; 4], "at {v} km/h");
        }
    }
    let k = meas / tru - 1.0;
    eprintln!("toyota wheel-speed scale {k:.5}");
    assert!(
        (k - t.odometer.toyota_scale_error).abs() < 0.001,
        "toyota k {k}"
    );
}

#[test]
fn gps_error_sigma_and_correlation_time_match_the_table() {
    // The Gauss-Markov process alone: open-sky multipath (tested with the urban canyon)
    // would add its own variance and correlation (13 jumps here lower tau by ~40 %).
    let mut t = table();
    t.gps.multipath_rate_open_per_s = 0.0;
    let sc = scenario::straight();
    let tr = truth::generate(sc.start, &sc.legs, &t.truth).unwrap();
    let geo = Ellipsoid::default();
    let (mut sq, mut lag, mut n, mut nl) = (0.0, 0.0, 0.0, 0.0);
    for seed in 1..=6 {
        let fixes = GpsModel::new(&t.gps, &[], seed).fixes(&tr, &geo);
        let errs: Vec<(f64, f64)> = fixes
            .iter()
            .filter(|f| tr.at(f.t_valid.as_secs_f64()).speed_mps > 5.0)
            .map(|f| {
                let s = tr.at(f.t_valid.as_secs_f64());
                geo.east_north(s.lat_deg, s.lon_deg, f.lat_deg, f.lon_deg)
            })
            .collect();
        for w in errs.windows(2) {
            lag += w[0].0 * w[1].0 + w[0].1 * w[1].1;
            nl += 2.0;
        }
        for e in &errs {
            sq += e.0 * e.0 + e.1 * e.1;
            n += 2.0;
        }
    }
    let sigma = (sq / n).sqrt();
    let tau = -1.0 / (lag / nl / (sq / n)).ln();
    // 6 x ~2200 s of a 60 s process, two axes: ~440 independent values, sigma to ~7 %
    // at 2 standard errors; allow 10 %.
    eprintln!("measured sigma {sigma:.3} m, tau {tau:.1} s");
    assert!(
        (sigma - t.gps.position_sigma_m).abs() < 0.1 * t.gps.position_sigma_m,
        "sigma {sigma}"
    );
    assert!(
        (tau - t.gps.position_tau_s).abs() < 0.25 * t.gps.position_tau_s,
        "tau {tau}"
    );
}

#[test]
fn gps_course_noise_is_sigma_v_over_v_and_latency_matches() {
    let t = table();
    let d = drive("straight", 1, Car::Hyundai);
    let mut bins: [(f64, f64, f64); 2] = [(0.0, 0.0, 0.0); 2]; // (sum sq err, sum 1/v^2, n)
    for f in d.gps.iter().filter(|f| f.valid) {
        let s = d.truth.at(f.t_valid.as_secs_f64());
        let v = s.horizontal_speed_mps();
        let bin = if (11.0..15.0).contains(&v) {
            0
        } else if (23.0..27.0).contains(&v) {
            1
        } else {
            continue;
        };
        let e = wrap_180(f.course_deg - s.heading_deg).to_radians();
        bins[bin].0 += e * e;
        bins[bin].1 += 1.0 / (v * v);
        bins[bin].2 += 1.0;
    }
    for (sum_e2, sum_inv_v2, n) in bins {
        assert!(n > 100.0, "{n} fixes in a bin");
        // E[e^2] = sigma_v^2 E[1/v^2]; 100+ samples: ratio within 20 %.
        let ratio = (sum_e2 / (t.gps.velocity_sigma_mps.powi(2) * sum_inv_v2)).sqrt();
        eprintln!("course noise / (sigma_v / v) = {ratio:.3} over {n} fixes");
        assert!(
            (ratio - 1.0).abs() < 0.2,
            "course noise / (sigma_v/v) = {ratio} over {n}"
        );
    }
    let lat: Vec<f64> = d
        .gps
        .iter()
        .map(|f| (f.t_receive - f.t_valid).as_secs_f64())
        .collect();
    let (lo, hi) = (
        t.gps.latency_mean_s - t.gps.latency_spread_s,
        t.gps.latency_mean_s + t.gps.latency_spread_s,
    );
    eprintln!("latency mean {:.4} s", mean(&lat));
    assert!(lat.iter().all(|l| (lo..=hi).contains(l)));
    assert!(
        (mean(&lat) - t.gps.latency_mean_s).abs() < 0.003,
        "latency {}",
        mean(&lat)
    );
}

#[test]
fn outages_static_navigation_hdop_and_urban_multipath() {
    let t = table();
    let d = drive("city", 2, Car::Hyundai);
    let geo = Ellipsoid::default();
    let in_kind = |ts: f64, k: ZoneKind| {
        d.zones
            .iter()
            .any(|z| z.kind == k && ts >= z.from_s && ts < z.to_s)
    };
    let mut big = (0.0, 0.0);
    for f in &d.gps {
        let ts = f.t_valid.as_secs_f64();
        let s = d.truth.at(ts);
        if in_kind(ts, ZoneKind::Tunnel) {
            assert!(!f.valid, "fix in a tunnel at {ts}");
            continue;
        }
        if !f.valid {
            continue;
        }
        if s.speed_mps == 0.0 {
            assert_eq!(f.speed_mps, 0.0, "static navigation at {ts}");
        } else if s.speed_mps > 5.0 {
            let (e, n) = geo.east_north(s.lat_deg, s.lon_deg, f.lat_deg, f.lon_deg);
            big.0 += f64::from(u8::from(e.hypot(n) > 12.0));
            big.1 += 1.0;
        }
        assert!(f.hdop < 2.0, "urban canyon keeps good HDOP: {}", f.hdop);
    }
    // Without multipath |e| > 12 m (2.8 sigma of a 2-D 3 m process) is 2 %; an urban
    // canyon with a jump every ~30 s lasting ~6 s (sigma 12 m) makes it far more.
    eprintln!("urban fraction of errors > 12 m: {:.3}", big.0 / big.1);
    assert!(big.0 / big.1 > 0.06, "urban large errors {}", big.0 / big.1);
    let valid = d.gps.iter().filter(|f| f.valid).count() as f64 / d.gps.len() as f64;
    assert!(valid > 0.85, "valid fraction {valid}");

    // The garage: degraded HDOP above 3 before the entrance, nothing underground.
    let g = drive("garage", 2, Car::Hyundai);
    for f in &g.gps {
        let ts = f.t_valid.as_secs_f64();
        let k = |k: ZoneKind| {
            g.zones
                .iter()
                .any(|z| z.kind == k && ts >= z.from_s && ts < z.to_s)
        };
        if k(ZoneKind::Underground) {
            assert!(!f.valid);
        }
        if k(ZoneKind::Degraded) {
            assert!(f.valid && f.hdop >= 3.0, "degraded hdop {}", f.hdop);
        }
    }
    let _ = t;
}

#[test]
fn same_seed_same_samples_other_seed_other_samples() {
    let a = drive("demo", 11, Car::Hyundai);
    let b = drive("demo", 11, Car::Hyundai);
    let c = drive("demo", 12, Car::Hyundai);
    assert_eq!(format!("{:?}", a.gps), format!("{:?}", b.gps));
    assert_eq!(format!("{:?}", a.yaw_rate), format!("{:?}", b.yaw_rate));
    assert_eq!(
        format!("{:?}", a.wheel_pulses),
        format!("{:?}", b.wheel_pulses)
    );
    assert_ne!(format!("{:?}", a.gps), format!("{:?}", c.gps));
}

#[test]
fn cutting_keeps_the_window_on_the_scenario_clock() {
    let mut opt = SimOptions::new(1);
    opt.from_s = Some(100.0);
    opt.duration_s = Some(60.0);
    let d = simulate(&scenario::demo(), &table(), opt).unwrap();
    let first = d.gps.first().unwrap().t_valid.as_secs_f64();
    let last = d.gps.last().unwrap().t_valid.as_secs_f64();
    assert_eq!((first, last), (100.0, 159.0));
    assert!(
        d.truth
            .samples
            .iter()
            .all(|s| (100.0..160.0).contains(&s.t.as_secs_f64()))
    );
    let full = drive("demo", 1, Car::Hyundai);
    let same = full
        .gps
        .iter()
        .find(|f| f.t_valid.as_secs_f64() == 120.0)
        .unwrap();
    assert_eq!(
        same,
        d.gps
            .iter()
            .find(|f| f.t_valid.as_secs_f64() == 120.0)
            .unwrap()
    );
}
