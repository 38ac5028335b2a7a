//! The mapping loader (`can_mapping::CarMapping::load`: mapping TOML and DBC text),
//! then one frame of each mapped id through what it built.
//!
//! Input: byte 0 picks the DBC: 0..=2 a committed one (`gpsdr_fuzz::DBCS`) with the
//! rest as the mapping TOML; otherwise the rest is `mapping TOML \0 DBC text`.
#![no_main]

use gpsdr_decode::can_mapping::CarMapping;
use gpsdr_units::time::MonoTime;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&pick, rest)) = data.split_first() else {
        return;
    };
    let (toml, dbc) = match gpsdr_fuzz::DBCS.get(usize::from(pick)) {
        Some(dbc) => (rest, dbc.as_bytes()),
        None => gpsdr_fuzz::split_at_byte(rest, 0),
    };
    let (Ok(toml), Ok(dbc)) = (core::str::from_utf8(toml), core::str::from_utf8(dbc)) else {
        return;
    };
    let Ok(m) = CarMapping::load(toml, dbc) else {
        return;
    };
    let _ = (m.has_yaw_rate(), m.integrity().len());
    let mut out = Vec::new();
    for id in m.ids() {
        for frame in [&[0u8; 8][..], &[0xFF; 8], &[0x55; 3], &[]] {
            let _ = m.decode(MonoTime::from_ns(0), id, frame, &mut out);
            out.clear();
        }
    }
    let mut buf = [0u8; 8];
    let _ = m.encode_wheel_speeds([1.0, 2.0, -3.0, 1e9], &mut buf);
    let _ = m.encode_yaw_rate(-12.5, &mut buf);
});
