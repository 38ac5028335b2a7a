//! CAN frames through each committed mapping (`can_mapping::CarMapping::decode`), the
//! integrity monitor (`can_monitor::CanMonitor`: alive counters, checksums, gaps) and
//! the wheel-pulse tracker (`can_monitor::PulseTracker`).
//!
//! Input: byte 0 picks the mapping (`gpsdr_fuzz::MAPPINGS`), then frames:
//! `sel dt_lo dt_hi len data[len]`. `sel` < 0x80 picks the mapping's `sel`-th id
//! (`ids()`), else a raw 29-bit id follows in 4 bytes (LE); `dt` is the time since the
//! previous frame in 0.1 ms; `len` bit 7 marks an extended id, its low 7 bits (mod 65)
//! the data length (over 8: CAN FD, decoded but not monitored).
#![no_main]

use gpsdr_decode::can_mapping::{CanSample, FrameFit, Travel};
use gpsdr_decode::can_monitor::{CanMonitor, PulseTracker};
use gpsdr_decode::candump::{CanRecord, Iface};
use gpsdr_decode::drive_folder::DEFAULT_MAX_PULSES_PER_S;
use gpsdr_units::time::{MonoTime, Span};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&pick, mut rest)) = data.split_first() else {
        return;
    };
    let maps = gpsdr_fuzz::mappings();
    let mapping = &maps[usize::from(pick) % maps.len()];
    let ids = mapping.ids();
    let mut monitor = CanMonitor::new(mapping);
    let mut pulses = PulseTracker::new(
        mapping.pulse_modulus.unwrap_or(256),
        DEFAULT_MAX_PULSES_PER_S,
    );
    let mut travel = Travel::Unknown;
    let iface = Iface::new("can0").expect("can0 is a valid name");
    let mut t = MonoTime::from_ns(0);
    let mut out = Vec::new();
    while let [sel, dt_lo, dt_hi, len, tail @ ..] = rest {
        let (id, tail) = if *sel < 0x80 && !ids.is_empty() {
            (ids[usize::from(*sel) % ids.len()], tail)
        } else if let [a, b, c, d, tail @ ..] = tail {
            (u32::from_le_bytes([*a, *b, *c, *d]) & 0x1FFF_FFFF, tail)
        } else {
            break;
        };
        t += Span::from_ns(i64::from(u16::from_le_bytes([*dt_lo, *dt_hi])) * 100_000);
        let extended = len & 0x80 != 0 || id > 0x7FF;
        let n = usize::from(len & 0x7F) % 65;
        let n = n.min(tail.len());
        let (frame, tail) = tail.split_at(n);
        rest = tail;
        out.clear();
        let fit = mapping.decode(t, id, frame, &mut out);
        for s in &out {
            match *s {
                CanSample::WheelSpeeds { speed_mps, .. } => {
                    assert!(speed_mps.iter().flatten().all(|v| !v.is_nan()), "{s:?}")
                }
                CanSample::YawRate { .. } | CanSample::WheelPulses { .. } => {}
                CanSample::Direction { travel: tr, .. } => travel = tr,
            }
        }
        if fit == FrameFit::NotMapped {
            assert!(out.is_empty());
            continue;
        }
        let Some(r) = CanRecord::new(t, iface, id, extended, frame) else {
            continue;
        };
        let _ = monitor.check(&r, fit);
        if monitor.lost_before_last() > 0 {
            pulses.note_gap();
        }
        for s in &out {
            if let CanSample::WheelPulses { t, count } = *s {
                let _ = pulses.update(t, count, travel);
            }
        }
    }
    let _ = (monitor.counts(), pulses.counts());
});
