//! What wakes gpsdr-can's main loop: a frame, a stop request, or the loop's own next
//! deadline (status line, watchdog ping, reopen attempt). Nothing else: with no traffic
//! the process sleeps in `poll` (it used to wake every `read_timeout_ms` to look at a
//! stop flag).
//!
//! A stop request is a flag plus an eventfd that [`wait`] polls together with the CAN
//! socket. The eventfd is written once and never read back, so it stays readable: a
//! request made just before the `poll`, or between two, is never missed. `ctrlc` runs
//! its handler on its own thread (not in the signal handler), which calls
//! [`StopRequest::request`]; `request` itself only stores and writes, so it would also be
//! async-signal-safe.

use std::io;
use std::os::fd::{AsRawFd, FromRawFd, OwnedFd, RawFd};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// A stop request that wakes a blocked [`wait`].
#[derive(Debug)]
pub struct StopRequest {
    flag: Arc<AtomicBool>,
    event: OwnedFd,
}

impl StopRequest {
    pub fn new() -> io::Result<StopRequest> {
        // SAFETY: no pointers; the result is checked.
        let fd = unsafe { libc::eventfd(0, libc::EFD_CLOEXEC | libc::EFD_NONBLOCK) };
        if fd < 0 {
            return Err(io::Error::last_os_error());
        }
        Ok(StopRequest {
            flag: Arc::new(AtomicBool::new(false)),
            // SAFETY: `fd` is a new descriptor that nothing else owns.
            event: unsafe { OwnedFd::from_raw_fd(fd) },
        })
    }

    /// Asks the loop to stop and wakes it.
    pub fn request(&self) {
        self.flag.store(true, Ordering::Relaxed);
        let one: u64 = 1;
        // SAFETY: writes 8 bytes from a live u64. A failure (the counter full, which
        // 2^64 - 2 requests would take) leaves the eventfd readable anyway.
        unsafe {
            libc::write(
                self.event.as_raw_fd(),
                (&one as *const u64).cast(),
                size_of::<u64>(),
            )
        };
    }

    pub fn is_requested(&self) -> bool {
        self.flag.load(Ordering::Relaxed)
    }

    /// The flag alone, for loops that look at it between short sleeps (the replay's
    /// pacing).
    pub fn flag(&self) -> Arc<AtomicBool> {
        self.flag.clone()
    }
}

/// Why [`wait`] returned.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wake {
    /// The socket has a datagram, or an error to report (interface down: the kernel
    /// wakes a raw CAN socket with `ENETDOWN` / `ENODEV`).
    Readable,
    Stop,
    /// The timeout passed (or a signal interrupted the wait).
    Timeout,
}

/// Blocks until `socket` (if any) is readable, `stop` is requested, or `timeout` passes
/// (`None`: no timeout). A stop request wins over a readable socket.
pub fn wait(
    socket: Option<RawFd>,
    stop: &StopRequest,
    timeout: Option<Duration>,
) -> io::Result<Wake> {
    let mut fds = [
        libc::pollfd {
            fd: stop.event.as_raw_fd(),
            events: libc::POLLIN,
            revents: 0,
        },
        libc::pollfd {
            // A negative fd is ignored by poll.
            fd: socket.unwrap_or(-1),
            events: libc::POLLIN,
            revents: 0,
        },
    ];
    let ms = match timeout {
        // Rounded up, so a deadline is never woken for a millisecond early.
        Some(t) => {
            libc::c_int::try_from(t.as_nanos().div_ceil(1_000_000)).unwrap_or(libc::c_int::MAX)
        }
        None => -1,
    };
    // SAFETY: two valid pollfds.
    let rc = unsafe { libc::poll(fds.as_mut_ptr(), fds.len() as libc::nfds_t, ms) };
    if rc < 0 {
        let e = io::Error::last_os_error();
        return if e.kind() == io::ErrorKind::Interrupted {
            Ok(Wake::Timeout)
        } else {
            Err(e)
        };
    }
    if fds[0].revents != 0 || stop.is_requested() {
        return Ok(Wake::Stop);
    }
    if fds[1].revents != 0 {
        // POLLIN, or POLLERR / POLLHUP / POLLNVAL: the read reports what it is.
        return Ok(Wake::Readable);
    }
    Ok(Wake::Timeout)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::net::UnixDatagram;
    use std::time::Instant;

    #[test]
    fn a_frame_a_timeout_and_a_stop_from_another_thread_each_wake_it() {
        let (tx, rx) = UnixDatagram::pair().unwrap();
        let stop = Arc::new(StopRequest::new().unwrap());
        let fd = Some(rx.as_raw_fd());
        let t0 = Instant::now();
        assert_eq!(
            wait(fd, &stop, Some(Duration::from_millis(30))).unwrap(),
            Wake::Timeout
        );
        assert!(t0.elapsed() >= Duration::from_millis(30));
        tx.send(&[0u8; 16]).unwrap();
        assert_eq!(wait(fd, &stop, None).unwrap(), Wake::Readable);
        rx.recv(&mut [0u8; 16]).unwrap();
        // No timeout: only the request (from another thread, as ctrlc's) ends the wait.
        let s = stop.clone();
        let asker = std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(50));
            s.request();
        });
        let t0 = Instant::now();
        assert_eq!(wait(fd, &stop, None).unwrap(), Wake::Stop);
        assert!(t0.elapsed() >= Duration::from_millis(40));
        asker.join().unwrap();
        assert!(stop.is_requested() && stop.flag().load(Ordering::Relaxed));
        // It stays requested, and wins over a queued frame, with or without a socket.
        tx.send(&[0u8; 16]).unwrap();
        assert_eq!(wait(fd, &stop, None).unwrap(), Wake::Stop);
        assert_eq!(wait(None, &stop, None).unwrap(), Wake::Stop);
    }

    #[test]
    fn without_a_socket_it_sleeps_for_the_timeout() {
        let stop = StopRequest::new().unwrap();
        let t0 = Instant::now();
        assert_eq!(
            wait(None, &stop, Some(Duration::from_micros(20_500))).unwrap(),
            Wake::Timeout
        );
        assert!(t0.elapsed() >= Duration::from_micros(20_500));
    }
}
