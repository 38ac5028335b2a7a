//! The core alone, no IO: a synthetic city drive (stops, turns, a GPS outage; gyro
#![allow(clippy::disallowed_macros)]
//! 100 Hz, odometer 50 Hz, GPS 1 Hz; `tests/synthetic`) fed input by input to a fresh
//! `Navigator`. Throughput is inputs per second (all three kinds; 2/3 are gyro samples,
//! each giving a pose). `cargo bench -p gpsdr-fusion --bench core`.

#[path = "../tests/synthetic/mod.rs"]
mod synthetic;

use std::hint::black_box;
use std::time::Duration;

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use gpsdr_fusion::{AidingMode, Estimator, NavConfig, Navigator, OdometerKind};
use synthetic::{Drive, Event, Leg, Sensors, leg, ramp, simulate};

/// Ten minutes of town: a block is a stop, a start, a straight, a corner, a straight.
fn city_legs() -> Vec<Leg> {
    let mut legs = vec![leg(20.0, 0.0, 0.0)];
    for i in 0..12 {
        let turn = if i % 2 == 0 { 9.0 } else { -9.0 };
        legs.extend([
            ramp(6.0, 0.0, 12.0),
            leg(15.0, 12.0, 0.0),
            ramp(3.0, 12.0, 7.0),
            leg(10.0, 7.0, turn),
            ramp(3.0, 7.0, 12.0),
            leg(8.0, 12.0, 0.0),
            ramp(5.0, 12.0, 0.0),
            leg(5.0, 0.0, 0.0),
        ]);
    }
    legs
}

fn drive() -> Drive {
    let s = Sensors {
        gyro_bias_dps: 0.3,
        gyro_sf_err: 0.02,
        gyro_lsb_dps: 0.01,
        // A tunnel: 60 s without GPS.
        outages: vec![(300.0, 360.0)],
        ..Sensors::default()
    };
    simulate(&city_legs(), 45.0, &s, 7)
}

fn navigator(mode: AidingMode, estimator: Estimator) -> Navigator {
    let mut cfg = NavConfig::can_yaw_rate(
        0.01,
        OdometerKind::Pulses {
            metres_per_pulse: 0.4203,
        },
    );
    cfg.mode = mode;
    cfg.estimator = estimator;
    Navigator::new(cfg)
}

/// Every input into the core; the poses are looked at so none is optimised away.
fn feed(mut nav: Navigator, drive: &Drive) -> f64 {
    feed_ref(&mut nav, drive)
}

fn core(c: &mut Criterion) {
    let d = drive();
    let inputs = d.events.len() as u64;
    let mut g = c.benchmark_group("core");
    g.throughput(Throughput::Elements(inputs));
    g.sample_size(20);
    g.measurement_time(Duration::from_secs(10));
    for (name, mode, estimator) in [
        (
            "city_10min/motion-aided",
            AidingMode::MotionAided,
            Estimator::Cascade,
        ),
        (
            "city_10min/conventional",
            AidingMode::Conventional,
            Estimator::Cascade,
        ),
        // The joint estimator (issue 25): the same drive, the one filter behind the
        // classifier.
        (
            "city_10min/joint-motion-aided",
            AidingMode::MotionAided,
            Estimator::Joint,
        ),
    ] {
        g.bench_function(name, |b| {
            b.iter_batched(
                || navigator(mode, estimator),
                |nav| black_box(feed(nav, black_box(&d))),
                BatchSize::LargeInput,
            )
        });
    }
    // The fixed-interval smoother (issue 25 item 2) as `gpsdr replay --smooth` runs it:
    // forwards with the log, the backward pass, forwards again correcting every pose.
    let (bytes, poses) = smoothed(&d);
    let span_s = match (d.events.first(), d.events.last()) {
        (Some((a, _)), Some((b, _))) => b.secs_since(*a),
        _ => 0.0,
    };
    eprintln!(
        "smoother: {bytes} bytes of log and corrections for {poses} poses over {span_s:.0} s ({:.1} MB per drive hour)",
        bytes as f64 / span_s.max(1.0) * 3600.0 / 1e6
    );
    g.bench_function("city_10min/joint-smoothed", |b| {
        b.iter(|| black_box(smoothed(black_box(&d))))
    });
    g.finish();
}

/// The drive smoothed: the bytes the smoother held and the poses it corrected.
fn smoothed(drive: &Drive) -> (usize, usize) {
    let mut nav = navigator(AidingMode::MotionAided, Estimator::Joint);
    nav.record_for_smoothing();
    black_box(feed_ref(&mut nav, drive));
    let log = nav.take_smoother_log().expect("joint records");
    let track = log.smooth();
    let bytes = log.bytes() + track.bytes();
    drop(log);
    let mut nav = navigator(AidingMode::MotionAided, Estimator::Joint);
    let mut i = 0;
    let mut acc = 0.0;
    for (_, e) in &drive.events {
        match *e {
            Event::Gyro(g) => {
                let mut p = nav.on_gyro(g);
                if let Some(c) = track.get(i) {
                    c.apply(&mut p);
                }
                i += 1;
                acc += p.heading_deg.unwrap_or(0.0);
            }
            Event::Odo(o) => nav.on_odometer(o),
            Event::Gps(f) => nav.on_gps(f),
        }
    }
    black_box(acc);
    (bytes, i)
}

/// [`feed`] on a navigator the caller keeps.
fn feed_ref(nav: &mut Navigator, drive: &Drive) -> f64 {
    let mut acc = 0.0;
    for (_, e) in &drive.events {
        match *e {
            Event::Gyro(g) => acc += nav.on_gyro(g).heading_deg.unwrap_or(0.0),
            Event::Odo(o) => nav.on_odometer(o),
            Event::Gps(f) => nav.on_gps(f),
        }
    }
    acc
}

criterion_group!(benches, core);
criterion_main!(benches);
