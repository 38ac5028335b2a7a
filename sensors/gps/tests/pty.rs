//! `gpsdr-gps` as a process, reading a real pseudo-terminal, with this test as its
//! subscriber in another process over iceoryx2 (a private prefix and root per test).
//! The NMEA is written here and each fix is checked field by field against the values
//! the sentences carry, computed here by hand.

mod common;

use std::io::Write;
use std::path::Path;
use std::time::{Duration, Instant};

use common::{Env, epoch, link, pty_pair, receive};
use gpsdr_decode::nmea_line::with_checksum;
use gpsdr_ipc_types::clock::monotonic_now;
use gpsdr_ipc_types::gps_fix::gps_fix_valid as v;
use gpsdr_ipc_types::services::GPS_FIX;
use gpsdr_ipc_types::{Bus, GpsFixV1};
use gpsdr_test_support::{field, num};
use serialport::{SerialPort, TTYPort};

/// How late the reader may stamp a write it was not scheduled for (a loaded machine).
const READER_SCHED_SLACK_NS: i64 = 500_000_000;

fn check_fix(f: &GpsFixV1, k: u32, seq: u64, window: (i64, i64)) {
    let kf = f64::from(k);
    assert_eq!(f.header.seq, seq, "seq of epoch {k}");
    assert_eq!(f.header.source, 1, "GPS_READER");
    assert_eq!(f.header.source_instance, 0);
    let t_rx = f.header.t_receive_ns;
    // Never before its first byte was written; after the write window only by how long
    // the reader waited for the CPU (the full suite on 2 cores: CI once saw it miss the
    // 60 ms window).
    assert!(
        (window.0..=window.1 + READER_SCHED_SLACK_NS).contains(&t_rx),
        "epoch {k}: receive time {t_rx} outside the write window {window:?} (+{} ms)",
        READER_SCHED_SLACK_NS / 1_000_000
    );
    assert_eq!(
        f.header.t_valid_ns,
        t_rx - 200_000_000,
        "the default latency, 0.2 s"
    );
    assert!(f.header.t_publish_ns >= t_rx);
    let all = v::UTC | v::LAT_LON | v::ALT_MSL | v::SPEED | v::COURSE | v::HDOP | v::NUM_SATS;
    assert_eq!(f.valid_mask, all, "epoch {k}");
    // 1994-03-23 12:35:(10+k) UTC
    assert_eq!(f.utc_ns, (764_426_110 + i64::from(k)) * 1_000_000_000);
    assert!((f.lat_deg - (48.0 + (7.038 + kf / 1000.0) / 60.0)).abs() < 1e-9);
    assert!((f.lon_deg - (11.0 + 31.5 / 60.0)).abs() < 1e-9);
    assert!((f.alt_msl_m - 545.4).abs() < 1e-4);
    assert!((f.speed_mps - 22.4 * 1852.0 / 3600.0).abs() < 1e-4);
    assert!((f.course_deg - 84.4).abs() < 1e-4);
    assert_eq!(f.hdop, 0.9);
    assert_eq!(u32::from(f.num_sats_used), 5 + k);
    assert_eq!(f.fix_quality, 1);
}

/// Writes the epochs, 60 ms apart; returns the monotonic window of each write.
fn write_epochs(master: &mut TTYPort, ks: std::ops::Range<u32>) -> Vec<(i64, i64)> {
    let mut w = Vec::new();
    for k in ks {
        let t0 = monotonic_now().as_ns();
        master.write_all(epoch(k).as_bytes()).unwrap();
        master.flush().unwrap();
        std::thread::sleep(Duration::from_millis(60));
        w.push((t0, monotonic_now().as_ns()));
    }
    w
}

#[test]
fn fixes_arrive_field_by_field_and_garbage_is_counted_not_fatal() {
    let env = Env::new("garbage");
    let (mut master, slave) = pty_pair();
    let dev = env.dir.join("gps0");
    link(Path::new(slave.name().as_deref().unwrap()), &dev);
    // The subscriber starts first: start order does not matter.
    let bus = Bus::open("gps-test-sub", &env.bus_config()).unwrap();
    let sub = bus.subscriber(GPS_FIX).unwrap();
    let d = env.start(&dev);
    d.wait_log("device opened");

    let mut windows = write_epochs(&mut master, 0..2);
    // Garbage between epochs: binary noise, a bad checksum, a cut-off sentence, an
    // over-long line, an unused sentence.
    let mut bad = with_checksum("GPGGA,123511.00,4807.039,N,01131.500,E,1,06,0.9,545.4,M,46.9,M,,");
    bad.replace_range(bad.len() - 2.., "00");
    master.write_all(&[0xFF, 0x00, 0x81, 0xC3, b'\n']).unwrap();
    master.write_all(format!("{bad}\r\n").as_bytes()).unwrap();
    master.write_all(b"$GPRMC,1235\r\n").unwrap();
    master
        .write_all(format!("${}\r\n", "A".repeat(150)).as_bytes())
        .unwrap();
    master
        .write_all(format!("{}\r\n", with_checksum("GPGSV,1,1,01,07,79,048,42")).as_bytes())
        .unwrap();
    windows.extend(write_epochs(&mut master, 2..6));

    let fixes = receive(&sub, 6);
    for (k, f) in fixes.iter().enumerate() {
        check_fix(f, k as u32, k as u64, windows[k]);
    }
    std::thread::sleep(Duration::from_millis(400));
    assert!(sub.receive().unwrap().is_none(), "no fix from the garbage");

    let exit = d.terminate("exit: ");
    assert_eq!(num(&exit, "fixes"), 6, "{exit}");
    assert_eq!(num(&exit, "used"), 12, "{exit}");
    assert_eq!(num(&exit, "bad_checksum"), 1, "{exit}");
    assert_eq!(num(&exit, "non_ascii"), 1, "{exit}");
    assert_eq!(num(&exit, "too_long"), 1, "{exit}");
    assert_eq!(num(&exit, "skipped"), 1, "{exit}");
    assert_eq!(num(&exit, "rejected"), 4, "{exit}");
    assert_eq!(field(&exit, "last_outage_s"), "none");
    // SIGTERM ended it cleanly: its node is gone, none is left dead.
    let (alive, dead) = env.nodes();
    assert_eq!((alive, dead), (vec!["gps-test-sub".to_owned()], 0));
    drop(slave);
}

#[test]
fn unplugged_receiver_is_reopened_and_the_stream_resumes() {
    let env = Env::new("unplug");
    let (mut master, slave) = pty_pair();
    let dev = env.dir.join("gps0");
    link(Path::new(slave.name().as_deref().unwrap()), &dev);
    let d = env.start(&dev);
    d.wait_log("device opened");
    let bus = Bus::open("gps-test-sub", &env.bus_config()).unwrap();
    let sub = bus.subscriber(GPS_FIX).unwrap();
    // Half an epoch, then the device vanishes: the partial line is dropped, not merged.
    let w = write_epochs(&mut master, 0..3);
    for (k, f) in receive(&sub, 3).iter().enumerate() {
        check_fix(f, k as u32, k as u64, w[k]);
    }
    master.write_all(b"$GPGGA,123513.00,48").unwrap();
    std::thread::sleep(Duration::from_millis(100));
    let t_unplug = Instant::now();
    drop(master);
    drop(slave);
    d.wait_log("device gone");
    std::thread::sleep(Duration::from_millis(500));

    // Replugged: a new pty behind the same stable name.
    let (mut master, slave) = pty_pair();
    link(Path::new(slave.name().as_deref().unwrap()), &dev);
    let back = d.wait_log("device back after");
    let gone_s: f64 = field(&back, "gone_s").trim_matches('"').parse().unwrap();
    assert!(
        // gone_s is logged rounded to the ms: it may read up to 0.5 ms over the truth.
        gone_s >= 0.5 && gone_s <= t_unplug.elapsed().as_secs_f64() + 0.0005,
        "gone_s {gone_s}, {:.3} s since the unplug: {back}",
        t_unplug.elapsed().as_secs_f64()
    );
    let w = write_epochs(&mut master, 3..6);
    let fixes = receive(&sub, 3);
    for (i, f) in fixes.iter().enumerate() {
        check_fix(f, 3 + i as u32, 3 + i as u64, w[i]);
    }
    let exit = d.terminate("exit: ");
    assert_eq!(num(&exit, "fixes"), 6, "{exit}");
    assert_eq!(num(&exit, "opens"), 2, "{exit}");
    assert_eq!(num(&exit, "partial_lines_dropped"), 1, "{exit}");
    assert_eq!(num(&exit, "rejected"), 0, "{exit}");
    let outage: f64 = field(&exit, "last_outage_s").parse().unwrap();
    assert!((outage - gone_s).abs() < 0.002, "{exit}");
    drop(slave);
}

#[test]
fn auto_baud_finds_the_receivers_rate_and_counts_the_wrong_rates_garbage() {
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, Ordering};
    let env = Env::new("baud");
    let (master, slave) = pty_pair();
    let dev = env.dir.join("gps0");
    link(Path::new(slave.name().as_deref().unwrap()), &dev);
    let bus = Bus::open("gps-test-sub", &env.bus_config()).unwrap();
    let sub = bus.subscriber(GPS_FIX).unwrap();
    let d = env.start_with(&dev, "baud = \"auto\"\nbaud_probe_ms = 600\n", &[]);
    d.wait_log("probing the baud rate");
    // The receiver talks at 38400 baud. A pty has no line rate, but the master sees
    // the rate the reader set on the slave: at any other, what the reader would get is
    // garbage (noise bytes, and no line survives with its checksum).
    let done = Arc::new(AtomicBool::new(false));
    let writer = {
        let done = done.clone();
        let mut master = master;
        std::thread::spawn(move || {
            let mut k = 0;
            let mut noise: u32 = 0x1234_5678;
            while !done.load(Ordering::Relaxed) {
                if master.baud_rate().unwrap() == 38400 {
                    master.write_all(epoch(k % 40).as_bytes()).unwrap();
                    k += 1;
                } else {
                    let garbage: Vec<u8> = (0..40)
                        .map(|_| {
                            noise = noise.wrapping_mul(1_103_515_245).wrapping_add(12_345);
                            (noise >> 24) as u8 | 0x80
                        })
                        .chain(*b"\n")
                        .collect();
                    master.write_all(&garbage).unwrap();
                }
                master.flush().unwrap();
                std::thread::sleep(Duration::from_millis(50));
            }
            master
        })
    };
    let found = d.wait_log("baud rate found");
    assert!(found.contains("38400"), "{found}");
    let fixes = receive(&sub, 4);
    // The first may be the tail of an epoch the probe read; the others are whole.
    for f in &fixes[1..] {
        assert_eq!(f.valid_mask & v::LAT_LON, v::LAT_LON);
        assert_eq!(f.hdop, 0.9);
    }
    assert!(fixes.windows(2).all(|w| w[0].utc_ns < w[1].utc_ns));
    done.store(true, Ordering::Relaxed);
    let master = writer.join().unwrap();
    let exit = d.terminate("exit: ");
    assert_eq!(field(&exit, "baud"), "38400", "{exit}");
    // 4800 and 9600 were tried first, and gave nothing but garbage.
    assert!(num(&exit, "baud_switches") >= 2, "{exit}");
    assert!(num(&exit, "probe_rejected_lines") >= 2, "{exit}");
    assert!(num(&exit, "probe_valid_lines") >= 2, "{exit}");
    assert!(num(&exit, "probe_bytes") > 0, "{exit}");
    drop((master, slave));
}
