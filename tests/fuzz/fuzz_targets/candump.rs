//! The candump `-l` reader (`candump::CandumpReader`, `candump::parse_line`). Every
//! record read is written back (`CandumpWriter`) and must read back the same, its stamp
//! cut to the microseconds the writer keeps (as candump does).
#![no_main]

use gpsdr_decode::candump::{self, CandumpReader, CandumpWriter};
use gpsdr_units::time::MonoTime;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let mut reader = CandumpReader::new(data);
    let mut n = 0u64;
    while let Ok(Some(r)) = reader.read_record() {
        n += 1;
        let mut w = CandumpWriter::new(Vec::new());
        w.write_record(&r).expect("writing to a Vec");
        let line = w.into_inner();
        let back = candump::parse_line(&line);
        let mut want = r;
        want.t = MonoTime::from_ns(r.t.as_ns().div_euclid(1000) * 1000);
        assert_eq!(back, Ok(Some(want)), "{:?}", String::from_utf8_lossy(&line));
    }
    let c = reader.counts();
    assert_eq!(c.records, n);
    let _ = reader.clock();
});
