//! NMEA lines assembled into fixes (`gps_epoch`), and the fixes stamped on the
//! receive clock (`gps_time::ValidityClock`).
//!
//! Input: byte 0 picks the silence timeout, byte 1 the cycles to learn; then lines.
//! Each line advances the receive clock 50 ms; an empty line advances it 1 s and polls
//! (a quiet receiver), so epochs close both by their learnt end and by silence.
#![no_main]

use gpsdr_decode::gps_epoch::{EpochAssembler, EpochConfig};
use gpsdr_decode::gps_time::{ValidityClock, ValidityConfig};
use gpsdr_units::time::{MonoTime, Span};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let (cfg, lines) = match data {
        [a, b, rest @ ..] => (
            EpochConfig {
                silence_timeout: Span::from_ms(50 + i64::from(*a) * 20),
                cycles_to_learn: 1 + u32::from(*b % 10),
            },
            rest,
        ),
        _ => (EpochConfig::default(), data),
    };
    let mut asm = EpochAssembler::new(cfg);
    let mut clock = ValidityClock::new(ValidityConfig::default());
    let mut t = MonoTime::from_ns(1_000_000_000);
    let mut take = |asm: &mut EpochAssembler| {
        while let Some(fix) = asm.next_fix() {
            let _ = (
                fix.utc(),
                fix.utc_unix_ns(),
                fix.time_of_day_ms(),
                fix.is_gps_fix(),
            );
            let _ = clock.stamp(&fix);
        }
    };
    for line in lines.split(|b| *b == b'\n') {
        if line.is_empty() {
            t += Span::from_ms(1000);
            asm.poll(t);
        } else {
            t += Span::from_ms(50);
            asm.push_line(line, t);
        }
        take(&mut asm);
    }
    asm.finish();
    take(&mut asm);
    let c = asm.counts();
    let pushed = lines
        .split(|b| *b == b'\n')
        .filter(|l| !l.is_empty())
        .count();
    assert_eq!(c.lines, pushed as u64);
});
