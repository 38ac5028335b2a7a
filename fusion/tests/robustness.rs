//! The core on real-drive faults (issue 7): outliers without lock-out, re-acquisition,
//! frozen GPS, late fixes, and random streams that must never panic or give NaN.
#![allow(clippy::disallowed_macros)] // tests print their figures

mod synthetic;

use gpsdr_fusion::geodesy::{LocalFrame, enu_offset};
use gpsdr_fusion::kalman::Outcome;
use gpsdr_fusion::pose::UpdateKind;
use gpsdr_fusion::{GpsFix, MonoTime, NavConfig, Navigator, OdometerKind, Pose, Span};
use synthetic::{Drive, Event, Sensors, leg, ramp, run, simulate};

const PULSES: OdometerKind = OdometerKind::Pulses {
    metres_per_pulse: 0.4203,
};

fn nav() -> Navigator {
    Navigator::new(NavConfig::can_yaw_rate(0.01, PULSES))
}

/// 20 m/s straight east after a short stop.
fn motorway(secs: f64, s: &Sensors, seed: u64) -> Drive {
    simulate(
        &[
            leg(5.0, 0.0, 0.0),
            ramp(10.0, 0.0, 20.0),
            leg(secs, 20.0, 0.0),
        ],
        90.0,
        s,
        seed,
    )
}

/// Move every GPS fix valid in [from, to) seconds after the start by (east, north) m.
fn shift_fixes(drive: &mut Drive, from_s: f64, to_s: f64, east_m: f64, north_m: f64) {
    let t0 = drive.truth[0].t.as_secs_f64() - 0.01;
    for (_, e) in drive.events.iter_mut() {
        if let Event::Gps(f) = e {
            let t = f.t_valid.as_secs_f64() - t0;
            if t >= from_s && t < to_s {
                let p = f.position.unwrap();
                let frame = LocalFrame::new(p);
                f.position =
                    Some(frame.enu_to_geodetic(gpsdr_fusion::Enu::new(east_m, north_m), 0.0));
            }
        }
    }
}

/// The drive with every fix reaching the core `lead_ms` before its time of validity, so
/// before the gyro samples of its time (a CAN reader behind the GPS reader).
fn fixes_ahead(drive: &Drive, lead_ms: i64) -> Drive {
    let mut ahead = Drive {
        events: drive.events.clone(),
        truth: drive.truth.clone(),
    };
    for (t_rx, e) in ahead.events.iter_mut() {
        if let Event::Gps(f) = e {
            *t_rx = f.t_valid - Span::from_ms(lead_ms);
        }
    }
    ahead.events.sort_by_key(|(t, _)| *t);
    ahead
}

fn error_m(pose: &Pose, drive: &Drive, i: usize) -> f64 {
    enu_offset(drive.truth[i].position, pose.position.unwrap()).norm_m()
}

/// Mean horizontal error of a fresh navigator's poses over a drive, from its 30th
/// second (past start-up), every 10th pose.
fn mean_error_m(d: &Drive) -> f64 {
    let poses = run(&mut nav(), d);
    let errs: Vec<f64> = (3_000..poses.len())
        .step_by(10)
        .map(|i| error_m(&poses[i], d, i))
        .collect();
    errs.iter().sum::<f64>() / errs.len() as f64
}

fn position_outcomes(poses: &[Pose]) -> Vec<(f64, Outcome)> {
    poses
        .iter()
        .flat_map(|p| p.updates.iter())
        .filter(|u| u.kind == UpdateKind::PositionEast)
        .map(|u| (u.t.as_secs_f64() - 100.0, u.innovation.outcome))
        .collect()
}

#[test]
fn a_300m_jump_of_1_to_3_fixes_is_rejected_and_counted() {
    for n in 1..=3 {
        let mut drive = motorway(60.0, &Sensors::default(), 20 + n as u64);
        shift_fixes(&mut drive, 40.0, 40.0 + n as f64, 300.0, 0.0);
        let poses = run(&mut nav(), &drive);
        let rejected: Vec<_> = position_outcomes(&poses)
            .into_iter()
            .filter(|(_, o)| *o == Outcome::RejectedGate)
            .collect();
        let last = poses.last().unwrap();
        let worst = (0..poses.len())
            .filter(|&i| poses[i].position.is_some() && i > 1600)
            .map(|i| error_m(&poses[i], &drive, i))
            .fold(0.0, f64::max);
        println!(
            "{n} fix(es) 300 m off: rejected at {rejected:?}, counted {}, worst error after start-up {worst:.2} m",
            last.gates.position_rejected
        );
        assert_eq!(rejected.len(), n, "{rejected:?}");
        assert_eq!(last.gates.position_rejected, n as u32);
        assert_eq!(last.gates.reacquisitions, 0);
        assert!(worst < 5.0, "the jump pulled the position: {worst} m");
    }
}

#[test]
fn a_persistent_shift_is_accepted_within_10s() {
    // From 40 s on, every fix is 50 m north of the truth (a datum change, or the truth
    // was wrong: DR had drifted). Self-consistent, so it must be taken within 10 s.
    let mut drive = motorway(60.0, &Sensors::default(), 31);
    shift_fixes(&mut drive, 40.0, 1e9, 0.0, 50.0);
    let poses = run(&mut nav(), &drive);
    let t_reacq = poses
        .iter()
        .find(|p| p.flags.reacquired)
        .map(|p| p.t.as_secs_f64() - 100.0);
    let last = poses.last().unwrap();
    let i = poses.len() - 1;
    let off = enu_offset(drive.truth[i].position, last.position.unwrap());
    println!(
        "shift from 40 s: re-acquired at {t_reacq:?} s; final offset from truth {:.1} m north (the fixes are 50 m north)",
        off.north_m
    );
    let t = t_reacq.expect("never re-acquired");
    assert!(t - 40.0 <= 10.0, "took {} s", t - 40.0);
    assert!((off.north_m - 50.0).abs() < 5.0, "{off:?}");
    assert_eq!(last.gates.reacquisitions, 1);
}

#[test]
fn the_first_good_fix_after_400s_of_dead_reckoning_is_accepted() {
    // A garage: into the dark at 30 s, 400 s of slow square loops, out again.
    let s = Sensors {
        gyro_bias_dps: 0.2,
        outages: vec![(30.0, 430.0)],
        ..Sensors::default()
    };
    let mut legs = vec![leg(5.0, 0.0, 0.0), ramp(5.0, 0.0, 8.0), leg(20.0, 8.0, 0.0)];
    for _ in 0..20 {
        // a 4 x 45 m square at 5 m/s: 9 s sides, 90 deg left turns in 4 s
        for _ in 0..4 {
            legs.push(leg(9.0, 5.0, 0.0));
            legs.push(leg(4.0, 5.0, 22.5));
        }
    }
    let done: f64 = legs.iter().map(|l| l.secs).sum();
    legs.push(leg(460.0 - done, 8.0, 0.0));
    let drive = simulate(&legs, 0.0, &s, 41);
    let poses = run(&mut nav(), &drive);
    let outcomes = position_outcomes(&poses);
    let first_after = outcomes.iter().find(|(t, _)| *t >= 430.0).copied();
    let i_before = (429.9 * 100.0) as usize;
    let err_before = error_m(&poses[i_before], &drive, i_before);
    println!(
        "after 400 s of DR: error {err_before:.1} m, reported DRMS {:.1} m; first fix back: {first_after:?}",
        poses[i_before].h_err_1sigma_m.unwrap()
    );
    assert_eq!(first_after.map(|f| f.1), Some(Outcome::Applied));
    let last = poses.last().unwrap();
    assert!(error_m(last, &drive, poses.len() - 1) < 5.0);
}

#[test]
fn frozen_gps_is_detected_as_such_not_by_the_gate() {
    // From 40 s to 50 s the receiver repeats its 40 s fix (UTC stuck).
    let mut drive = motorway(60.0, &Sensors::default(), 51);
    let mut frozen: Option<GpsFix> = None;
    for (_, e) in drive.events.iter_mut() {
        if let Event::Gps(f) = e {
            let t = f.t_valid.as_secs_f64() - 100.0;
            if (40.0..41.0).contains(&t) {
                frozen = Some(*f);
            } else if (41.0..50.0).contains(&t) {
                let t_valid = f.t_valid;
                *f = GpsFix {
                    t_valid,
                    t_receive: f.t_receive,
                    ..frozen.unwrap()
                };
            }
        }
    }
    let poses = run(&mut nav(), &drive);
    let last = poses.last().unwrap();
    let flagged = poses.iter().filter(|p| p.flags.gps_frozen).count();
    let worst = (4_100..5_000)
        .map(|i| error_m(&poses[i], &drive, i))
        .fold(0.0, f64::max);
    println!(
        "frozen: {} fixes counted, {flagged} poses flagged, gate rejections {}, worst error {worst:.2} m",
        last.faults.gps_frozen, last.gates.position_rejected
    );
    assert_eq!(last.faults.gps_frozen, 9);
    assert_eq!(
        last.gates.position_rejected, 0,
        "frozen fixes must not reach the gate"
    );
    assert!(flagged > 800);
    assert!(worst < 3.0);
}

#[test]
fn late_fixes_are_applied_at_their_time_of_validity() {
    // 0.2 s latency at 20 m/s is 4 m. Stamping fixes with their arrival time instead
    // of their time of validity puts that error into every update.
    let drive = motorway(
        120.0,
        &Sensors {
            gps_latency_s: 0.2,
            ..Sensors::default()
        },
        61,
    );
    let mut naive = Drive {
        events: drive.events.clone(),
        truth: drive.truth.clone(),
    };
    for (t_rx, e) in naive.events.iter_mut() {
        if let Event::Gps(f) = e {
            f.t_valid = *t_rx;
        }
    }
    let (good, bad) = (mean_error_m(&drive), mean_error_m(&naive));
    println!(
        "mean position error: fixes at their time of validity {good:.2} m; stamped on arrival {bad:.2} m"
    );
    assert!(good < 1.5, "{good}");
    assert!(bad > 2.5, "{bad}");
}

#[test]
fn a_fix_that_arrives_ahead_of_the_gyro_is_compared_with_dr_carried_to_its_time() {
    // The CAN reader 0.6 s behind the GPS reader (a busy head unit): every fix reaches
    // the core 0.6 s before the gyro samples of its time of validity. Compared with
    // the newest dead-reckoned position as it stands, each fix would pull the pose
    // 12 m (0.6 s at 20 m/s) ahead of the car.
    let drive = motorway(120.0, &Sensors::default(), 62);
    let ahead = fixes_ahead(&drive, 600);
    let (in_order, early) = (mean_error_m(&drive), mean_error_m(&ahead));
    println!(
        "mean position error at 20 m/s: fixes after their gyro samples {in_order:.2} m; 0.6 s ahead of them {early:.2} m"
    );
    assert!(in_order < 1.5, "{in_order}");
    assert!(early < 1.5, "{early}");
}

#[test]
fn a_fix_ahead_of_the_gyro_waits_for_it_and_the_odometer_scale_is_learnt_as_in_order() {
    // Wheels 2 % longer than assumed; the CAN reader 0.6 s behind the GPS reader. Used
    // on arrival, each fix's speed update saw the odometer's count up to the newest
    // gyro sample, 0.4 s of its 1 s interval, and the scale was learnt wrong (or its
    // updates all gated). Held until the gyro reaches them, the fixes meet the history
    // a replay gives them.
    // A latency off the gyro's 10 ms grid: this test's drive puts a fix received at the
    // same time as a gyro sample before it, gpsdr replay's merge after it (CAN first).
    let sensors = Sensors {
        metres_per_pulse: 0.4203 * 1.02,
        gps_latency_s: 0.205,
        ..Sensors::default()
    };
    let drive = motorway(180.0, &sensors, 63);
    let ahead = fixes_ahead(&drive, 600);
    let (mut a, mut b) = (nav(), nav());
    let in_order = run(&mut a, &drive);
    let early = run(&mut b, &ahead);
    let (pa, pb) = (in_order.last().unwrap(), early.last().unwrap());
    println!(
        "odometer scale: in order {:.5}, fixes 0.6 s ahead {:.5} (true {:.5}); fixes held {}",
        pa.odo_scale,
        pb.odo_scale,
        0.4203 * 1.02,
        pb.faults.fixes_held
    );
    assert!(
        (pa.odo_scale / (0.4203 * 1.02) - 1.0).abs() < 0.003,
        "{}",
        pa.odo_scale
    );
    assert!(
        (pb.odo_scale / pa.odo_scale - 1.0).abs() < 0.001,
        "{}",
        pb.odo_scale
    );
    assert_eq!(pa.faults.fixes_held, 0);
    assert!(pb.faults.fixes_held > 150, "{}", pb.faults.fixes_held);
    // Against truth, pose by pose from the 30th second to the last fix (the drive's last
    // fix is still held at its end: no gyro sample reaches it). A held fix is used before
    // the first CAN sample after its receive time, where the in-order run uses it: the
    // two runs give the same poses.
    let n = in_order.len().min(early.len()) - 200;
    let mut diff: Vec<f64> = (3_000..n)
        .map(|i| error_m(&early[i], &drive, i) - error_m(&in_order[i], &drive, i))
        .collect();
    diff.sort_by(f64::total_cmp);
    let p99 = diff[diff.len() * 99 / 100];
    let (e_in, e_early) = (mean_error_m(&drive), mean_error_m(&ahead));
    println!(
        "error against truth, fixes 0.6 s ahead minus in order: p99 {p99:.4} m, from {:.4} to {:.4} m; mean {e_early:.4} m against {e_in:.4} m",
        diff[0],
        diff[diff.len() - 1]
    );
    assert!(
        diff[0].abs() < 1e-9 && diff[diff.len() - 1].abs() < 1e-9,
        "{p99}"
    );
    assert!((e_early - e_in).abs() < 1e-9, "{e_early} {e_in}");
}

/// Property: random streams (gaps, duplicates, time going backwards, NaN, absurd
/// values, fixes in any order) never panic and never put a NaN or infinity in a pose.
#[test]
fn random_streams_never_panic_or_give_nan() {
    use gpsdr_fusion::{GpsQuality, GyroSample, OdometerReading, OdometerSample};
    let mut rng = synthetic::Noise::new(7);
    for case in 0..60 {
        let mut n = nav();
        let mut t = 1_000_000_000i64;
        for _ in 0..3_000 {
            let r = rng.uniform();
            t += match (rng.uniform() * 10.0) as u32 {
                0 => -(rng.uniform() * 2e9) as i64, // backwards
                1 => 0,                             // duplicate
                2 => (rng.uniform() * 30e9) as i64, // gap
                _ => (rng.uniform() * 2e7) as i64,  // normal
            };
            let tv = MonoTime::from_ns(t);
            let wild = |rng: &mut synthetic::Noise, x: f64| match (rng.uniform() * 20.0) as u32 {
                0 => f64::NAN,
                1 => f64::INFINITY,
                2 => x * 1e9,
                _ => x,
            };
            if r < 0.6 {
                let raw = {
                    let x = rng.gauss(5.0);
                    wild(&mut rng, x)
                };
                let p = n.on_gyro(GyroSample { t_valid: tv, raw });
                let vals = [
                    p.speed_mps,
                    p.yaw_rate_dps,
                    p.distance_m,
                    p.gyro_bias_dps,
                    p.gyro_sf,
                    p.odo_scale,
                    p.velocity.east_mps,
                    p.velocity.north_mps,
                    p.ellipse.semi_major_m,
                    p.ellipse.orientation_deg,
                ];
                assert!(vals.iter().all(|v| v.is_finite()), "case {case}: {p:?}");
                assert!(
                    p.heading_deg.is_none_or(f64::is_finite)
                        && p.h_err_1sigma_m.is_none_or(f64::is_finite),
                    "case {case}: {p:?}"
                );
                if let Some(pos) = p.position {
                    assert!(
                        pos.lat_deg.is_finite() && pos.lon_deg.is_finite(),
                        "case {case}: {p:?}"
                    );
                }
            } else if r < 0.9 {
                let reading = if rng.uniform() < 0.5 {
                    OdometerReading::Pulses {
                        delta: {
                            let x = (rng.uniform() * 10.0).round();
                            wild(&mut rng, x)
                        },
                    }
                } else {
                    OdometerReading::Speed {
                        speed_mps: {
                            let x = rng.gauss(10.0);
                            wild(&mut rng, x)
                        },
                    }
                };
                n.on_odometer(OdometerSample {
                    t_valid: tv,
                    reading,
                });
            } else {
                let lat = {
                    let x = 37.0 + rng.gauss(0.01);
                    wild(&mut rng, x)
                };
                n.on_gps(GpsFix {
                    t_valid: tv - Span::from_ms((rng.uniform() * 500.0) as i64),
                    t_receive: tv,
                    utc_ns: Some(t + (rng.uniform() * 3.0) as i64 * 1_000_000_000),
                    position: Some(gpsdr_fusion::Geodetic {
                        lat_deg: lat,
                        lon_deg: 127.0 + rng.gauss(0.01),
                        h_m: 30.0,
                    }),
                    speed_mps: Some({
                        let x = rng.uniform() * 30.0;
                        wild(&mut rng, x)
                    }),
                    course_deg: Some(rng.uniform() * 400.0 - 20.0),
                    quality: GpsQuality {
                        gga_quality: 1,
                        rmc_active: Some(true),
                        satellites: Some(8),
                        hdop: Some(0.5 + rng.uniform() * 5.0),
                        speed_mps: Some(rng.uniform() * 30.0),
                    },
                });
            }
        }
    }
}

#[test]
fn a_dead_gyro_degrades_the_pose_and_never_stops_it() {
    // The gyro falls silent from 40 s to 60 s on a motorway with GPS; the caller asks
    // for a pose at every odometer sample meanwhile.
    let drive = motorway(60.0, &Sensors::default(), 71);
    let mut n = nav();
    let mut poses = Vec::new();
    for (_, e) in &drive.events {
        match *e {
            Event::Gyro(g) => {
                let t = g.t_valid.as_secs_f64() - 100.0;
                if !(40.0..60.0).contains(&t) {
                    poses.push(n.on_gyro(g));
                }
            }
            Event::Odo(o) => {
                n.on_odometer(o);
                let t = o.t_valid.as_secs_f64() - 100.0;
                if (40.0..60.0).contains(&t) {
                    poses.push(n.pose_without_gyro(o.t_valid));
                }
            }
            Event::Gps(f) => n.on_gps(f),
        }
    }
    let gap: Vec<&Pose> = poses
        .iter()
        .filter(|p| (40.0..60.0).contains(&(p.t.as_secs_f64() - 100.0)))
        .collect();
    assert!(gap.len() >= 900, "{} poses in the 20 s gap", gap.len());
    assert!(gap.iter().all(|p| p.flags.gyro_gap && p.position.is_some()));
    let sig = |p: &Pose| p.heading_sigma_deg.unwrap();
    let (s0, s1) = (sig(gap[0]), sig(gap[gap.len() - 1]));
    let last = poses.last().unwrap();
    let i = drive.truth.len() - 1;
    let err = enu_offset(drive.truth[i].position, last.position.unwrap()).norm_m();
    println!(
        "dead gyro 20 s: {} poses, heading sigma {s0:.2} -> {s1:.2} deg; after it error {err:.2} m",
        gap.len()
    );
    assert!(
        s1 > s0,
        "the heading's uncertainty must grow without the gyro"
    );
    assert!(err < 5.0);
    assert!(!last.flags.gyro_gap, "the gyro is back");
}

#[test]
fn a_gyro_spike_is_dropped_and_counted_and_leaves_the_heading_alone() {
    // Three yaw samples at a CAN signal's top (124.6 deg/s) at 40 s of a motorway
    // drive, GPS cut from 30 s so nothing but the gyro holds the heading.
    let mut drive = motorway(60.0, &Sensors::default(), 73);
    drive.events.retain(|(_, e)| match e {
        Event::Gps(f) => f.t_valid.as_secs_f64() - 100.0 < 30.0,
        _ => true,
    });
    let run_with = |spikes: bool| {
        let mut n = nav();
        let mut poses = Vec::new();
        let mut hit = 0;
        for (_, e) in &drive.events {
            match *e {
                Event::Gyro(mut g) => {
                    if spikes && g.t_valid.as_secs_f64() - 100.0 >= 40.0 && hit < 3 {
                        g.raw = 124.6;
                        hit += 1;
                    }
                    poses.push(n.on_gyro(g));
                }
                Event::Odo(o) => n.on_odometer(o),
                Event::Gps(f) => n.on_gps(f),
            }
        }
        poses
    };
    let clean = run_with(false);
    let spiked = run_with(true);
    let (a, b) = (clean.last().unwrap(), spiked.last().unwrap());
    let d_heading = (a.heading_deg.unwrap() - b.heading_deg.unwrap()).abs();
    let d_pos = enu_offset(a.position.unwrap(), b.position.unwrap()).norm_m();
    println!(
        "3 spikes of 124.6 deg/s: {} counted, heading {d_heading:.4} deg and position \
         {d_pos:.3} m from the clean run after 20 s, {} poses of {}",
        b.faults.gyro_spikes,
        spiked.len(),
        clean.len()
    );
    assert_eq!(b.faults.gyro_spikes, 3);
    assert_eq!(a.faults.gyro_spikes, 0);
    assert_eq!(spiked.len(), clean.len(), "a pose for every sample");
    // Without the gate: 3 x 124.6 deg/s x 10 ms = 3.7 deg.
    assert!(d_heading < 0.01, "{d_heading} deg");
    assert!(spiked.iter().all(|p| p.yaw_rate_dps.abs() < 50.0));
}

/// A gyro that fails to 8 deg/s off (beyond the 5 deg/s any working one has) on a
/// straight drive with GPS: the pose says so (`SENSOR_OUT_OF_BOUNDS`: the learnt course
/// noise or the bias held at a bound), the bias estimate never passes 5 deg/s, and the
/// pose stays finite.
#[test]
fn a_gyro_failing_to_8_dps_is_flagged_and_its_bias_stays_within_bounds() {
    // Learnt at 0.5 deg/s at a first stop, then the sensor fails to 8 deg/s while driving.
    let legs = [
        leg(20.0, 0.0, 0.0),
        ramp(5.0, 0.0, 15.0),
        leg(200.0, 15.0, 0.0),
    ];
    let s = Sensors {
        gyro_bias_dps: 0.5,
        gyro_bias_step: Some((60.0, 8.0)),
        ..Sensors::default()
    };
    let drive = simulate(&legs, 30.0, &s, 3);
    let mut nav = Navigator::new(NavConfig::can_yaw_rate(0.01, PULSES));
    let poses = run(&mut nav, &drive);
    let out_of_bounds = |p: &Pose| p.flags.bias_clamped || p.flags.noise_clamped;
    let last = poses.last().unwrap();
    assert!(out_of_bounds(last), "{:?}", last.flags);
    assert!(
        poses.iter().all(|p| p.gyro_bias_dps.abs() <= 5.0 + 1e-9),
        "the bias estimate never beyond its bound"
    );
    assert!(poses.iter().all(|p| {
        p.yaw_rate_dps.is_finite() && p.position.is_none_or(|q| q.lat_deg.is_finite())
    }));
    // Not before the failure.
    let t0 = poses[0].t.as_secs_f64();
    assert!(
        poses
            .iter()
            .filter(|p| p.t.as_secs_f64() - t0 < 60.0)
            .all(|p| !out_of_bounds(p))
    );
}
