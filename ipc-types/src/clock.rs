//! Reading the monotonic clock, for the publish time stamp. (The core never reads a clock.)

use gpsdr_units::MonoTime;

/// `CLOCK_MONOTONIC` now, the time base of every header field.
pub fn monotonic_now() -> MonoTime {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; CLOCK_MONOTONIC always exists on Linux.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    debug_assert_eq!(rc, 0);
    MonoTime::from_ns(ts.tv_sec * 1_000_000_000 + ts.tv_nsec)
}
