//! `CLOCK_MONOTONIC` in nanoseconds, and sleeping until an absolute instant on it.
//! Every process of a run stamps and compares on this one clock.

/// `CLOCK_MONOTONIC` now, ns.
pub fn mono_ns() -> i64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; CLOCK_MONOTONIC always exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec * 1_000_000_000 + ts.tv_nsec
}

/// Sleeps until `CLOCK_MONOTONIC` reaches `t_ns` (absolute, so a late wake-up does not
/// shift the following ones). Returns at once when `t_ns` has passed.
pub fn sleep_until(t_ns: i64) {
    let ts = libc::timespec {
        tv_sec: t_ns.div_euclid(1_000_000_000),
        tv_nsec: t_ns.rem_euclid(1_000_000_000),
    };
    loop {
        // SAFETY: `ts` is a valid timespec; the remainder pointer may be null with TIMER_ABSTIME.
        let rc = unsafe {
            libc::clock_nanosleep(
                libc::CLOCK_MONOTONIC,
                libc::TIMER_ABSTIME,
                &ts,
                std::ptr::null_mut(),
            )
        };
        if rc != libc::EINTR {
            return;
        }
    }
}

pub const NS_PER_S: i64 = 1_000_000_000;

/// Seconds (f64) to ns.
pub fn s_to_ns(s: f64) -> i64 {
    (s * NS_PER_S as f64).round() as i64
}
