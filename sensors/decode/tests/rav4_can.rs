//! The real RAV4 minute (comma2k19, tests/data/rav4): decoding 0x0AA and 0x024 from
//! `raw_can.candump.log` with the committed Toyota mapping reproduces the dataset's
//! own decoded CSVs, row for row, to the CSVs' printed precision.

use gpsdr_decode::can_mapping::{CanSample, CarMapping, FrameFit, Travel};
use gpsdr_decode::can_signal::{ByteOrder, SignalLayout};
use gpsdr_decode::candump::CandumpReader;
use gpsdr_test_support::data;

fn toyota() -> CarMapping {
    let m = CarMapping::load(
        &std::fs::read_to_string(data("dbc/toyota_2017_base.mapping.toml")).unwrap(),
        &std::fs::read_to_string(data("dbc/toyota_2017_base.dbc")).unwrap(),
    )
    .unwrap();
    assert!(m.has_yaw_rate());
    m
}

fn csv_rows(rel: &str) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(data(rel)).unwrap();
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_owned).collect())
        .collect()
}

/// The CSV's `t_boot_s` in integer microseconds.
fn us(s: &str) -> i64 {
    let (a, b) = s.split_once('.').unwrap();
    a.parse::<i64>().unwrap() * 1_000_000 + format!("{b:0<6}").parse::<i64>().unwrap()
}

struct Decoded {
    wheels: Vec<(i64, [f64; 4])>,
    yaw: Vec<(i64, f64, u64)>,
    gears: Vec<Travel>,
    records: u64,
    padded: usize,
}

fn decode_log() -> Decoded {
    let m = toyota();
    let f = std::fs::File::open(data("rav4/raw_can.candump.log")).unwrap();
    let mut rd = CandumpReader::new(std::io::BufReader::with_capacity(1 << 16, f));
    // The raw YAW_RATE field, to check the CSV's yaw_rate_raw column as well.
    let yaw_raw = SignalLayout {
        start_bit: 1,
        size: 10,
        byte_order: ByteOrder::Motorola,
        signed: false,
        factor: 1.0,
        offset: 0.0,
    };
    let mut out = Vec::new();
    let mut d = Decoded {
        wheels: Vec::new(),
        yaw: Vec::new(),
        gears: Vec::new(),
        records: 0,
        padded: 0,
    };
    while let Some(r) = rd.read_record().unwrap() {
        if r.iface.as_str() != "can0" {
            continue;
        }
        if let FrameFit::ZeroPadded { len, dbc_len } = m.decode(r.t, r.id, r.data(), &mut out) {
            assert!(len < dbc_len);
            if r.id == 0x0AA {
                d.padded += 1;
            }
        }
        let t_us = r.t.as_ns() / 1000;
        for s in &out {
            match *s {
                CanSample::WheelSpeeds { speed_mps, .. } => {
                    d.wheels.push((t_us, speed_mps.map(|v| v.unwrap())));
                }
                CanSample::YawRate {
                    yaw_rate_ccw_dps, ..
                } => {
                    d.yaw
                        .push((t_us, yaw_rate_ccw_dps, yaw_raw.raw(r.data()).unwrap()));
                }
                CanSample::Direction { travel, .. } => d.gears.push(travel),
                CanSample::WheelPulses { .. } => panic!("Toyota maps no pulses"),
            }
        }
    }
    d.records = rd.counts().records;
    assert_eq!(rd.counts().rejected, 0);
    d
}

#[test]
fn toyota_mapping_reproduces_the_datasets_wheel_speeds_and_yaw_rate() {
    let d = decode_log();
    assert_eq!(d.records, 135_468, "every frame of the minute");
    // 28 WHEEL_SPEEDS frames in the log have 7 bytes (a trailing 0x00 lost in the
    // conversion); the dataset's CSV decoded them as zero-padded, and so does gpsdr.
    assert_eq!(d.padded, 28);

    // can_wheel_speeds.csv: t_boot_s, fl_mps, fr_mps, rl_mps, rr_mps, 5 decimals.
    let rows = csv_rows("rav4/can_wheel_speeds.csv");
    assert_eq!(rows.len(), 4974);
    assert_eq!(d.wheels.len(), rows.len());
    let mut max_err = 0f64;
    for ((t, v), row) in d.wheels.iter().zip(&rows) {
        assert_eq!(*t, us(&row[0]));
        // Ours are fl, fr, rl, rr, as are the CSV's columns.
        for (ours, theirs) in v.iter().zip(&row[1..5]) {
            let theirs: f64 = theirs.parse().unwrap();
            max_err = max_err.max((ours - theirs).abs());
        }
    }
    assert!(
        max_err <= 5e-6 + 1e-12,
        "wheel speeds differ by up to {max_err} m/s"
    );
    // A known frame by hand: 0AA#25B525B525A0258D, FR = 0x25B5 & 0x7FFF = 9653
    // -> 96.53 - 67.67 = 28.86 km/h = 8.016667 m/s (CSV: 8.01667).
    assert!((d.wheels[0].1[1] - 28.86 / 3.6).abs() < 1e-9);

    // can_0x024_kinematics_decoded.csv: t_boot_s, yaw_rate_raw, yaw_rate_deg_s, ...
    let rows = csv_rows("rav4/can_0x024_kinematics_decoded.csv");
    assert_eq!(rows.len(), 4974);
    assert_eq!(d.yaw.len(), rows.len());
    for ((t, dps, raw), row) in d.yaw.iter().zip(&rows) {
        assert_eq!(*t, us(&row[0]));
        assert_eq!(*raw, row[1].parse::<u64>().unwrap());
        // The mapping says "ccw": the DBC's sign is gpsdr's.
        assert_eq!(format!("{dps:.3}"), row[2], "yaw at {}", row[0]);
    }
    let mean = d.yaw.iter().map(|y| y.1).sum::<f64>() / d.yaw.len() as f64;
    assert!(
        (mean - -0.42).abs() < 0.02,
        "mean yaw rate {mean} deg/s (data README: about -0.42)"
    );

    // GEAR_PACKET (0x3BC): the car drives forward all minute.
    assert_eq!(d.gears.len(), 66);
    assert!(d.gears.iter().all(|g| *g == Travel::Forward));
}
