//! gpsdr-gps's reader ([`gpsdr_gps::Reader`]) driven in-process: a real pseudo-terminal
//! as the device, a private bus, the rounds called here. The same as a process is in
//! `pty.rs` and `pty_faults.rs`.

mod common;

use std::io::Write;
use std::path::Path;
use std::time::{Duration, Instant};

use common::{Env, epoch, link, pty_pair, receive};
use gpsdr_gps::{Config, Reader};
use gpsdr_ipc_types::Bus;
use gpsdr_ipc_types::services::GPS_FIX;
use serialport::SerialPort;

/// Rounds (with the status line due every round) until `done` or 10 s.
fn rounds_until(
    r: &mut Reader,
    out: &mut gpsdr_ipc_types::TopicPublisher<gpsdr_ipc_types::GpsFixV1>,
    done: impl Fn(&Reader) -> bool,
) {
    let end = Instant::now() + Duration::from_secs(10);
    while !done(r) {
        assert!(Instant::now() < end, "not within 10 s: {:?}", r.stats());
        r.on_tick(Instant::now());
        r.on_wake(Instant::now(), out);
    }
}

#[test]
fn epochs_from_a_pty_are_published_and_a_vanished_device_is_retried() {
    let env = Env::new("reader");
    let (mut master, slave) = pty_pair();
    let dev = env.dir.join("gps0");
    link(Path::new(slave.name().as_deref().unwrap()), &dev);
    let bus = Bus::open("gps-reader-test", &env.bus_config()).unwrap();
    let sub = bus.subscriber(GPS_FIX).unwrap();
    let mut out = bus.publisher(GPS_FIX).unwrap();
    let cfg = Config::from_toml(&format!(
        "[serial]\ndevice = {:?}\nbaud = 4800\nread_timeout_ms = 20\nreopen_backoff_min_ms = 50\n\
         reopen_backoff_max_ms = 200\n",
        dev.display().to_string()
    ))
    .unwrap();
    let mut r = Reader::new(&cfg, None, Instant::now()).unwrap();
    rounds_until(&mut r, &mut out, |r| r.stats().opens == 1);

    for k in 0..3 {
        master.write_all(epoch(k).as_bytes()).unwrap();
    }
    master.flush().unwrap();
    // Each epoch ends with the next one's first sentence; the last one with silence.
    rounds_until(&mut r, &mut out, |r| r.stats().fixes_published == 3);
    let fixes = receive(&sub, 3);
    let utc: Vec<i64> = fixes.iter().map(|f| f.utc_ns / 1_000_000_000).collect();
    assert_eq!(utc, [764_426_110, 764_426_111, 764_426_112]);
    assert_eq!(r.stats().bytes, (0..3).map(|k| epoch(k).len() as u64).sum());

    // Half a sentence, then the device goes: the partial line is dropped, the device
    // retried with back-off.
    let before = r.stats().bytes;
    master.write_all(b"$GPGGA,1235").unwrap();
    master.flush().unwrap();
    rounds_until(&mut r, &mut out, |r| r.stats().bytes == before + 11);
    drop(master);
    drop(slave);
    rounds_until(&mut r, &mut out, |r| r.stats().open_failures >= 2);
    let stats = r.shutdown(&mut out);
    assert_eq!(stats.partial_lines_dropped, 1);
    assert_eq!((stats.opens, stats.fixes_published), (1, 3));
}
