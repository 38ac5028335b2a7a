//! The committed mappings for each DBC in tests/data/dbc, against golden frames made
//! independently of gpsdr's bit code: the Hyundai bytes worked out by hand from the
//! DBC (Intel layouts), the Honda bytes by a big-endian bit-string method (the one
//! cantools uses for Motorola signals) in a few lines of Python, quoted below. A
//! round trip through gpsdr's own code would pass with a wrong bit order; these would not.

use std::path::PathBuf;

use gpsdr_decode::can_mapping::{CanSample, CarMapping, FrameFit, MappingError, Travel};
use gpsdr_units::time::MonoTime;

/// A file of `tests/data/dbc`.
fn data(rel: &str) -> PathBuf {
    gpsdr_test_support::data("dbc").join(rel)
}

fn load(mapping: &str, dbc: &str) -> CarMapping {
    CarMapping::load(
        &std::fs::read_to_string(data(mapping)).unwrap(),
        &std::fs::read_to_string(data(dbc)).unwrap(),
    )
    .unwrap()
}

fn decode(m: &CarMapping, id: u32, frame: &[u8]) -> Vec<CanSample> {
    let mut out = Vec::new();
    assert_eq!(
        m.decode(MonoTime::ZERO, id, frame, &mut out),
        FrameFit::Full
    );
    out
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

#[test]
fn hyundai_wheel_speeds_from_hand_made_whl_spd11() {
    let m = load("hyundai_can.speeds.mapping.toml", "hyundai_can.dbc");
    // FL 0|14@1+ = 1600 (50 km/h): byte0 0x40, byte1 low bits 0x06, alive counter
    // bits 14-15 set (0xC0). FR 16|14@1+ = 3200 (100 km/h): 0x80 0x0C. RL = 0.
    // RR 48|14@1+ = 16383 (511.96875 km/h): 0xFF 0x3F, checksum MSB bit 63 set (0x80).
    let s = decode(&m, 902, &[0x40, 0xC6, 0x80, 0x0C, 0x00, 0x00, 0xFF, 0xBF]);
    let CanSample::WheelSpeeds { speed_mps, .. } = s[0] else {
        panic!("{s:?}")
    };
    let v = speed_mps.map(Option::unwrap);
    assert!(close(v[0], 50.0 / 3.6) && close(v[1], 100.0 / 3.6), "{v:?}");
    assert!(close(v[2], 0.0) && close(v[3], 511.968_75 / 3.6), "{v:?}");
}

#[test]
fn hyundai_yaw_rate_pulses_and_wheel_direction() {
    let m = load("hyundai_can.mapping.toml", "hyundai_can.dbc");
    assert!(m.has_yaw_rate());
    assert_eq!(m.ids(), vec![544, 903]);
    // ESP12 YAW_RATE 40|13@1+ (0.01,-40.95): raw 5095 = 0x13E7 -> 10.00 deg/s;
    // byte5 0xE7, byte6 0x13 plus YAW_RATE_STAT (bit 53) = 0x33.
    let s = decode(&m, 544, &[0, 0, 0, 0, 0, 0xE7, 0x33, 0]);
    let CanSample::YawRate {
        yaw_rate_ccw_dps, ..
    } = s[0]
    else {
        panic!("{s:?}")
    };
    assert!((yaw_rate_ccw_dps - 10.0).abs() < 1e-9, "{yaw_rate_ccw_dps}");
    // WHL_PUL11: counters 254, 1, 128, 0 in bytes 0-3; WHL_DIR_* 2|2 bits at 32..39
    // all 2 (0xAA) = reverse, all 1 (0x55) = forward. Counters wrap at 2^8.
    let s = decode(&m, 903, &[0xFE, 0x01, 0x80, 0x00, 0xAA, 0x00]);
    assert_eq!(
        s[0],
        CanSample::WheelPulses {
            t: MonoTime::ZERO,
            count: [Some(254), Some(1), Some(128), Some(0)]
        }
    );
    assert_eq!(
        s[1],
        CanSample::Direction {
            t: MonoTime::ZERO,
            travel: Travel::Reverse
        }
    );
    assert_eq!(m.pulse_modulus, Some(256));
    let s = decode(&m, 903, &[0, 0, 0, 0, 0x55, 0]);
    assert_eq!(
        s[1],
        CanSample::Direction {
            t: MonoTime::ZERO,
            travel: Travel::Forward
        }
    );
}

#[test]
fn honda_wheel_speeds_from_independent_motorola_frame_and_no_yaw_source() {
    let m = load("honda_common.mapping.toml", "honda_common.dbc");
    assert!(!m.has_yaw_rate());
    assert!(
        m.notes.iter().any(|n| n.contains("no yaw-rate source")),
        "{:?}",
        m.notes
    );
    // Python, big-endian bit string (index 0 = byte0 bit7), msb = 8*(start//8) + 7 - start%8:
    // FL 7|15 = 3600, FR 8|15 = 7200, RL 25|15 = 1, RR 42|15 = 25000, CHECKSUM 59|4 = 0b1010
    // -> 1C207080000E1A8A
    let s = decode(&m, 464, &[0x1C, 0x20, 0x70, 0x80, 0x00, 0x0E, 0x1A, 0x8A]);
    let CanSample::WheelSpeeds { speed_mps, .. } = s[0] else {
        panic!("{s:?}")
    };
    let v = speed_mps.map(Option::unwrap);
    let want = [36.0, 72.0, 0.01, 250.0].map(|kph: f64| kph / 3.6);
    for (a, b) in v.iter().zip(want) {
        assert!((a - b).abs() < 1e-9, "{v:?} vs {want:?}");
    }
}

#[test]
fn toyota_encode_then_decode_and_errors_name_what_is_wrong() {
    let m = load("toyota_2017_base.mapping.toml", "toyota_2017_base.dbc");
    let mut frame = [0u8; 8];
    assert_eq!(
        m.encode_wheel_speeds([10.0, 11.0, 12.0, 13.0], &mut frame),
        Some(Ok(0x0AA))
    );
    let s = decode(&m, 0x0AA, &frame);
    let CanSample::WheelSpeeds { speed_mps, .. } = s[0] else {
        panic!()
    };
    for (a, b) in speed_mps.iter().zip([10.0, 11.0, 12.0, 13.0]) {
        assert!((a.unwrap() - b).abs() <= 0.005 / 3.6 + 1e-9);
    }
    let dbc = std::fs::read_to_string(data("toyota_2017_base.dbc")).unwrap();
    let bad = "dbc = \"x\"\n[wheel_speed]\nmessage = \"WHEEL_SPEEDS\"\nfl = \"WHEEL_SPEED_XX\"\n";
    assert!(matches!(
        CarMapping::load(bad, &dbc),
        Err(MappingError::NoSignal { .. })
    ));
    let none = "dbc = \"x\"\n";
    assert!(matches!(
        CarMapping::load(none, &dbc),
        Err(MappingError::NoWheelSource)
    ));
    let gear = "dbc = \"x\"\n[wheel_speed]\nmessage = \"WHEEL_SPEEDS\"\nfl = \"WHEEL_SPEED_FL\"\n[direction.gear]\nmessage = \"GEAR_PACKET\"\nsignal = \"GEAR\"\nreverse = [\"Backwards\"]\n";
    assert!(matches!(
        CarMapping::load(gear, &dbc),
        Err(MappingError::NoGearValue { .. })
    ));
}

/// Found on vcan (sensors/can/tests/vcan_frame_faults.rs): a wheel-speed frame cut to
/// 0 bytes was read zero-padded as -67.67 km/h (the DBC's offset) on every wheel, a
/// yaw-rate frame cut to 0 bytes as -125 deg/s. A signal with no bit in the frame is now
/// not decoded; one partly in the frame is still read zero-padded (the RAV4 log's
/// 7-byte 0x0AA frames, which the dataset decodes that way).
#[test]
fn toyota_signals_cut_off_by_a_short_frame_are_not_invented() {
    let m = load("toyota_2017_base.mapping.toml", "toyota_2017_base.dbc");
    let mut out = Vec::new();
    let fit = m.decode(MonoTime::ZERO, 0x0AA, &[], &mut out);
    assert_eq!(fit, FrameFit::ZeroPadded { len: 0, dbc_len: 8 });
    assert_eq!(
        out,
        [CanSample::WheelSpeeds {
            t: MonoTime::ZERO,
            speed_mps: [None; 4]
        }]
    );
    m.decode(MonoTime::ZERO, 0x024, &[], &mut out);
    assert!(out.is_empty(), "no yaw rate from no bytes: {out:?}");
    // 3 bytes of 25B525B525A0258D: FR (bytes 0-1) whole, FL (bytes 2-3) cut to its
    // high byte, RR and RL (bytes 4-7) absent.
    m.decode(MonoTime::ZERO, 0x0AA, &[0x25, 0xB5, 0x25], &mut out);
    let CanSample::WheelSpeeds { speed_mps, .. } = out[0] else {
        panic!("{out:?}")
    };
    assert!(close(
        speed_mps[1].unwrap(),
        (0x25B5 as f64 * 0.01 - 67.67) / 3.6
    ));
    assert!(close(
        speed_mps[0].unwrap(),
        (0x2500 as f64 * 0.01 - 67.67) / 3.6
    ));
    assert_eq!(speed_mps[2..], [None, None]);
    // The 7-byte frames of the RAV4 log keep all four wheels.
    m.decode(
        MonoTime::ZERO,
        0x0AA,
        &[0x26, 0x1A, 0x26, 0x19, 0x25, 0xFE, 0x26],
        &mut out,
    );
    let CanSample::WheelSpeeds { speed_mps, .. } = out[0] else {
        panic!("{out:?}")
    };
    assert!(speed_mps.iter().all(Option::is_some), "{speed_mps:?}");
}
