//! `gpsdr-gps --replay` and `--record` as processes, with this test as the subscriber in
//! another process over iceoryx2 (a private prefix and root per test).
//!
//! - the RAV4 minute's `gps.tnmea` replays with the times a drive folder gives its
//!   fixes (`gpsdr_decode::gps_log`, the code `gpsdr replay` uses), one sequence from 0,
//!   held to the speed asked;
//! - plain NMEA replays on UTC: `t_valid = UTC`, `t_receive = UTC + latency`;
//! - a recording of a pty session is timestamped NMEA on CLOCK_REALTIME, line for line
//!   what the receiver sent, and replays to the same fixes.

mod common;

use std::fs::File;
use std::io::{BufReader, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use common::{Env, epoch, link, pty_pair, receive};
use gpsdr_decode::gps_epoch::EpochConfig;
use gpsdr_decode::gps_log::GpsLogFixes;
use gpsdr_decode::tnmea::TnmeaReader;
use gpsdr_ipc_types::services::GPS_FIX;
use gpsdr_ipc_types::{Bus, GpsFixV1};
use gpsdr_test_support::num;
use gpsdr_units::time::Span;
use serialport::SerialPort;

fn rav4_gps() -> PathBuf {
    gpsdr_test_support::data("rav4/drive/gps.tnmea")
}

fn realtime_ns() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap()
        .as_nanos() as i64
}

/// The fields a fix carries besides its header.
fn body(f: &GpsFixV1) -> (i64, u64, u64, u32, u8, u8) {
    (
        f.utc_ns,
        f.lat_deg.to_bits(),
        f.lon_deg.to_bits(),
        f.valid_mask,
        f.num_sats_used,
        f.fix_quality,
    )
}

#[test]
fn the_rav4_log_replays_with_the_drive_folders_times_at_the_speed_asked() {
    let env = Env::new("rav4");
    let bus = Bus::open("gps-test-sub", &env.bus_config()).unwrap();
    let sub = bus.subscriber(GPS_FIX).unwrap();
    let log = rav4_gps();
    let d = env.spawn(&["--replay", log.to_str().unwrap(), "--speed", "20"]);
    let got = receive(&sub, 60);
    let exit = d.finish("replay exit");
    assert_eq!(num(&exit, "fixes"), 60, "{exit}");
    assert_eq!(num(&exit, "next_seq"), 60, "{exit}");

    // What a drive folder gives, with gpsdr-gps's default config.
    let cfg = gpsdr_gps::Config::from_toml("").unwrap();
    let mut fixes = GpsLogFixes::new(
        BufReader::new(File::open(&log).unwrap()),
        EpochConfig::default(),
        gpsdr_gps::replay::validity_config(&cfg),
    );
    let mut expected = Vec::new();
    while let Some(t) = fixes.next_fix().unwrap() {
        let mut m = gpsdr_gps::fix_message(&t.fix, Span::ZERO, 0);
        m.header.t_valid_ns = t.t_valid.unwrap().as_ns();
        m.header.t_receive_ns = t.t_available.as_ns();
        expected.push(m);
    }
    assert_eq!(expected.len(), 60);
    for (i, (g, e)) in got.iter().zip(&expected).enumerate() {
        assert_eq!(g.header.seq, i as u64, "one sequence from 0");
        assert_eq!(g.header.t_receive_ns, e.header.t_receive_ns, "fix {i}");
        assert_eq!(g.header.t_valid_ns, e.header.t_valid_ns, "fix {i}");
        assert_eq!(body(g), body(e), "fix {i}");
    }
    // The first fix: 2018-08-02 16:14:48.299 UTC, its GGA received at 46408.654976 on
    // the log's boot clock; the cycle's last sentence is not learnt yet, so the epoch
    // closes 0.3 s (the silence timeout) after its RMC at 46408.664976.
    assert_eq!(got[0].utc_ns, 1_533_226_488_299_000_000);
    assert_eq!(got[0].header.t_receive_ns, 46_408_964_976_000);
    // Its time of validity: its UTC on the log clock (the offset estimate has this one
    // sample: its first byte's time) less the 0.2 s latency.
    assert_eq!(got[0].header.t_valid_ns, 46_408_454_976_000);
    // Twenty times real time, not faster.
    let data_ns = got[59].header.t_receive_ns - got[0].header.t_receive_ns;
    let wall_ns = got[59].header.t_publish_ns - got[0].header.t_publish_ns;
    assert!(
        wall_ns as f64 >= data_ns as f64 / 20.0 * 0.95,
        "{data_ns} ns of data in {wall_ns} ns"
    );
    let (alive, dead) = env.nodes();
    assert_eq!((alive, dead), (vec!["gps-test-sub".to_owned()], 0));
}

#[test]
fn plain_nmea_replays_on_utc_plus_the_latency() {
    let env = Env::new("plain");
    let log = env.dir.join("gps.nmea");
    let text: String = (0..5).map(epoch).collect();
    std::fs::write(&log, text).unwrap();
    let bus = Bus::open("gps-test-sub", &env.bus_config()).unwrap();
    let sub = bus.subscriber(GPS_FIX).unwrap();
    let d = env.spawn(&["--replay", log.to_str().unwrap(), "--speed", "5"]);
    let got = receive(&sub, 5);
    let exit = d.finish("replay exit");
    assert_eq!(num(&exit, "fixes"), 5, "{exit}");
    for (k, f) in got.iter().enumerate() {
        // 1994-03-23 12:35:(10+k) UTC
        let utc = (764_426_110 + k as i64) * 1_000_000_000;
        assert_eq!(f.utc_ns, utc);
        assert_eq!(f.header.t_valid_ns, utc);
        assert_eq!(f.header.t_receive_ns, utc + 200_000_000);
        assert_eq!(f.header.seq, k as u64);
    }
}

#[test]
fn a_recording_is_what_the_receiver_sent_on_realtime_and_replays_to_the_same_fixes() {
    let env = Env::new("record");
    let (mut master, slave) = pty_pair();
    let dev = env.dir.join("gps0");
    link(Path::new(slave.name().as_deref().unwrap()), &dev);
    let rec = env.dir.join("rec.tnmea");
    let bus = Bus::open("gps-test-sub", &env.bus_config()).unwrap();
    let sub = bus.subscriber(GPS_FIX).unwrap();
    let d = env.start_with(&dev, "baud = 4800\n", &["--record", rec.to_str().unwrap()]);
    d.wait_log("device opened");
    let mut windows = Vec::new();
    for k in 0..4 {
        let t0 = realtime_ns();
        master.write_all(epoch(k).as_bytes()).unwrap();
        master.flush().unwrap();
        std::thread::sleep(Duration::from_millis(60));
        windows.push((t0, realtime_ns()));
    }
    let live = receive(&sub, 4);
    let exit = d.terminate("exit: ");
    assert_eq!(num(&exit, "fixes"), 4, "{exit}");
    assert_eq!(num(&exit, "record_errors"), 0, "{exit}");

    // Line for line what was written, each stamped within its write, on CLOCK_REALTIME.
    let text = std::fs::read_to_string(&rec).unwrap();
    assert!(text.starts_with("# clock=realtime\n"), "{text}");
    let mut r = TnmeaReader::new(text.as_bytes());
    let mut n = 0;
    for k in 0..4u32 {
        for sentence in epoch(k).lines() {
            let l = r.read_line().unwrap().expect("a recorded line");
            assert_eq!(r.clock(), Some("realtime"));
            assert_eq!(l.sentence, sentence);
            let t = l.t.expect("a stamp").as_ns();
            let (a, b) = windows[k as usize];
            // Stamps are whole microseconds (floored).
            assert!(
                (a - 1_000..=b).contains(&t),
                "line {n}: {t} not in its write window {a}..{b}"
            );
            n += 1;
        }
    }
    assert!(r.read_line().unwrap().is_none(), "nothing else recorded");

    // The recording replays to the same fixes, at their times on the realtime clock.
    let d = env.spawn(&["--replay", rec.to_str().unwrap(), "--speed", "1"]);
    let replayed = receive(&sub, 4);
    d.finish("replay exit");
    for (k, (l, r)) in live.iter().zip(&replayed).enumerate() {
        assert_eq!(body(l), body(r), "fix {k}");
        assert_eq!(r.header.seq, k as u64);
        let t = r.header.t_receive_ns;
        assert!(
            t >= windows[k].0 && t <= windows[3].1 + 400_000_000,
            "fix {k} received at {t}, outside the session"
        );
    }
    drop(slave);
}

#[test]
fn sigterm_ends_a_replay_cleanly() {
    let env = Env::new("term");
    let bus = Bus::open("gps-test-sub", &env.bus_config()).unwrap();
    let sub = bus.subscriber(GPS_FIX).unwrap();
    let log = rav4_gps();
    let d = env.spawn(&["--replay", log.to_str().unwrap(), "--speed", "1"]);
    receive(&sub, 2);
    let exit = d.terminate("replay exit");
    assert!(exit.contains("(stopped)"), "{exit}");
    assert!(num(&exit, "fixes") < 60, "{exit}");
    let (alive, dead) = env.nodes();
    assert_eq!((alive, dead), (vec!["gps-test-sub".to_owned()], 0));
}
