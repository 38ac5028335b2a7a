//! gpsdr-can's reader ([`gpsdr_can::Reader`]) driven in-process: a Unix datagram socket
//! as the interface (`interface = "unix:PATH"`), a private bus, the rounds called here.
//! The same as a process is in `unix_socket.rs`.

mod common;

use std::os::unix::net::UnixDatagram;
use std::path::Path;
use std::time::{Duration, Instant};

use common::{can_frame, yaw_frames};
use gpsdr_can::wake::StopRequest;
use gpsdr_can::{Config, Publishers, Reader};
use gpsdr_ipc_types::Bus;
use gpsdr_ipc_types::services::CAN_GYRO;
use gpsdr_test_support::{TestBus, data};

/// Rounds (each waiting at most 20 ms) until `done` or 10 s.
fn rounds_until(r: &mut Reader, out: &mut Publishers, done: impl Fn(&Reader) -> bool) {
    let stop = StopRequest::new().unwrap();
    let end = Instant::now() + Duration::from_secs(10);
    while !done(r) {
        assert!(Instant::now() < end, "not within 10 s: {:?}", r.counts());
        let now = Instant::now();
        r.on_tick(now);
        r.on_wake(now, &stop, Some(now + Duration::from_millis(20)), out)
            .unwrap();
    }
}

#[test]
fn frames_on_the_socket_are_decoded_published_and_counted() {
    let test_bus = TestBus::new("canreader");
    let dir = &test_bus.dir;
    let bus = Bus::open("can-reader-test", &test_bus.bus_config()).unwrap();
    let gyro_sub = bus.subscriber(CAN_GYRO).unwrap();
    let sock = dir.join("can.sock");
    let cfg = Config::from_toml(
        &format!(
            "[can]\ninterface = \"unix:{}\"\nmapping = {:?}\n",
            sock.display(),
            data("rav4/drive/mapping.toml").display().to_string()
        ),
        Path::new("/"),
    )
    .unwrap();
    let mut out = Publishers::open(&bus).unwrap();
    let mut r = Reader::new(&cfg, None, Instant::now()).unwrap();
    rounds_until(&mut r, &mut out, |r| r.counts().opens == 1);

    let tx = UnixDatagram::unbound().unwrap();
    tx.send_to(b"not a can_frame", &sock).unwrap();
    // One at a time: a Unix datagram socket queues only a few (net.unix.max_dgram_qlen)
    // and this thread is also the reader.
    for (k, f) in yaw_frames(20).iter().enumerate() {
        tx.send_to(&can_frame(0x024, f), &sock).unwrap();
        rounds_until(&mut r, &mut out, |r| {
            r.counts().gyro_published == k as u64 + 1
        });
    }
    let got = std::iter::from_fn(|| gyro_sub.receive().unwrap()).count();
    assert_eq!(got, 20, "each sample on the bus");
    let c = r.shutdown();
    assert_eq!(
        (c.frames, c.other_datagrams, c.stamps_kernel, c.read_errors),
        (20, 1, 20, 0)
    );
}
