//! systemd's service notification protocol (`Type=notify`, `WatchdogSec=`), by hand:
//! one datagram per message to `$NOTIFY_SOCKET` (a path, or `@name` for an abstract
//! socket). Without `$NOTIFY_SOCKET` (not started by systemd) every call does nothing.
//!
//! Each gpsdr process sends `READY=1` once its publishers exist (a subscriber can then
//! see its services) and `WATCHDOG=1` from its main loop, at least every half of
//! `$WATCHDOG_USEC`, so a stalled loop (not just a dead process) gets it restarted.
//!
//! A test hook, `GPSDR_TEST_STALL_MAIN_LOOP_AFTER_MS=N`, makes [`Notifier::main_loop_tick`]
//! stop the main loop for an hour N ms after start: the tests show that the watchdog
//! pings then stop. Nothing else reads it.
//!
//! ## Why by hand, not the `sd-notify` crate
//!
//! Tried with sd-notify 0.5.0 (a probe sending to a test-owned socket, 2026-12-21):
//! - `$NOTIFY_SOCKET=@name` (an abstract socket, which sd_notify(3) accepts) fails with
//!   `NotFound`: the crate `connect()`s the string as a filesystem path;
//! - every state goes out with a trailing newline (`"WATCHDOG=1\n"`), so the datagrams
//!   would change from what gpsdr has sent and its notify tests assert;
//! - it reads the environment on every call and connects a new socket per message, so a
//!   test cannot hand it a socket, and each ping costs socket + connect + send + close.
//!
//! What is left is about 40 lines: one `send_to` per message.

use std::io;
use std::os::unix::net::{SocketAddr, UnixDatagram};
use std::time::{Duration, Instant};

/// The connection to systemd, if there is one.
pub struct Notifier {
    socket: Option<(UnixDatagram, SocketAddr)>,
    watchdog: Option<Duration>,
    last_ping: Option<Instant>,
    stall_at: Option<Instant>,
    pub errors: u64,
}

fn address(s: &str) -> io::Result<SocketAddr> {
    match s.strip_prefix('@') {
        Some(name) => {
            use std::os::linux::net::SocketAddrExt;
            SocketAddr::from_abstract_name(name.as_bytes())
        }
        None => SocketAddr::from_pathname(s),
    }
}

impl Notifier {
    /// From `$NOTIFY_SOCKET`, `$WATCHDOG_USEC` and `$WATCHDOG_PID` (the watchdog is ours
    /// only if that pid is ours or unset). Errors only for a malformed socket address.
    pub fn from_env() -> io::Result<Notifier> {
        let socket = match std::env::var("NOTIFY_SOCKET") {
            Ok(s) if !s.is_empty() => Some((UnixDatagram::unbound()?, address(&s)?)),
            _ => None,
        };
        let ours = std::env::var("WATCHDOG_PID")
            .ok()
            .and_then(|p| p.parse::<u32>().ok())
            .is_none_or(|p| p == std::process::id());
        let watchdog = std::env::var("WATCHDOG_USEC")
            .ok()
            .and_then(|u| u.parse::<u64>().ok())
            .filter(|&u| u > 0 && ours)
            .map(Duration::from_micros);
        let stall_at = std::env::var("GPSDR_TEST_STALL_MAIN_LOOP_AFTER_MS")
            .ok()
            .and_then(|m| m.parse::<u64>().ok())
            .map(|m| Instant::now() + Duration::from_millis(m));
        Ok(Notifier {
            socket,
            watchdog,
            last_ping: None,
            stall_at,
            errors: 0,
        })
    }

    /// Whether systemd listens.
    pub fn enabled(&self) -> bool {
        self.socket.is_some()
    }

    /// How often the main loop must come round, and pings: a quarter of the watchdog
    /// period (`None`: no watchdog), so that pings are at most half the period apart
    /// even when a round takes a while. Loops that block wait at most this long.
    pub fn ping_interval(&self) -> Option<Duration> {
        self.watchdog.map(|w| w / 4)
    }

    /// Sends `state` (e.g. `READY=1\nSTATUS=...`); counts a failure, never fails.
    pub fn send(&mut self, state: &str) {
        if let Some((sock, addr)) = &self.socket
            && sock.send_to_addr(state.as_bytes(), addr).is_err()
        {
            self.errors += 1;
        }
    }

    /// `READY=1` with a status line.
    pub fn ready(&mut self, status: &str) {
        self.send(&format!("READY=1\nSTATUS={status}"));
    }

    /// `STOPPING=1`.
    pub fn stopping(&mut self) {
        self.send("STOPPING=1");
    }

    /// Call from the main loop on every round: sends `WATCHDOG=1` when
    /// half of [`Self::ping_interval`] has passed since the last one. (And the test hook's stall.)
    pub fn main_loop_tick(&mut self) {
        if let Some(at) = self.stall_at
            && Instant::now() >= at
        {
            self.stall_at = None;
            std::thread::sleep(Duration::from_secs(3600));
        }
        let Some(every) = self.ping_interval() else {
            return;
        };
        // Half the interval: a round that comes a hair early must not skip a ping.
        if self.last_ping.is_none_or(|t| t.elapsed() >= every / 2) {
            self.send("WATCHDOG=1");
            self.last_ping = Some(Instant::now());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_reach_a_path_socket_and_an_abstract_one() {
        let dir = std::env::temp_dir().join(format!("gpsdr-notify-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("notify.sock");
        let listener = UnixDatagram::bind(&path).unwrap();
        let name = format!("gpsdr-notify-test-{}", std::process::id());
        let abs = {
            use std::os::linux::net::SocketAddrExt;
            UnixDatagram::bind_addr(&SocketAddr::from_abstract_name(name.as_bytes()).unwrap())
                .unwrap()
        };
        for (target, rx) in [
            (path.to_string_lossy().into_owned(), &listener),
            (format!("@{name}"), &abs),
        ] {
            let mut n = Notifier {
                socket: Some((UnixDatagram::unbound().unwrap(), address(&target).unwrap())),
                watchdog: Some(Duration::from_millis(400)),
                last_ping: None,
                stall_at: None,
                errors: 0,
            };
            n.ready("up");
            n.main_loop_tick();
            n.main_loop_tick(); // too soon: no second ping
            let mut buf = [0u8; 256];
            let k = rx.recv(&mut buf).unwrap();
            assert_eq!(&buf[..k], b"READY=1\nSTATUS=up");
            let k = rx.recv(&mut buf).unwrap();
            assert_eq!(&buf[..k], b"WATCHDOG=1");
            rx.set_nonblocking(true).unwrap();
            assert!(rx.recv(&mut buf).is_err(), "one ping per half period");
            assert_eq!(n.errors, 0);
            assert_eq!(n.ping_interval(), Some(Duration::from_millis(100)));
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
