//! `gpsdr-can` on real SocketCAN (vcan0) while its world changes under it, frames
//! flowing at 100 Hz the whole time (the RAV4's own yaw-rate frames, replayed in a loop):
//!
//! - the interface goes down for a second and comes up again: gpsdr-can notices, reopens
//!   it, and the samples resume;
//! - only inside the qemu VM of tests/run (its kernel command line says `vcanvm_run=`):
//!   the guest's realtime clock is stepped by +10 years, then by -1 hour. The kernel's
//!   receive stamps are realtime; the published receive times are monotonic and must
//!   neither jump nor stop. Never on a host: the tests run as root there.
//!
//! Prints what was lost and how long recovery took.

mod common;

use std::io::BufReader;
use std::process::{Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use common::spawn;
use gpsdr_decode::candump::CandumpReader;
use gpsdr_ipc_types::clock::monotonic_now;
use gpsdr_ipc_types::services::CAN_GYRO;
use gpsdr_ipc_types::{Bus, GyroSampleV1, TopicSubscriber};
use gpsdr_test_support::{TestBus, data};
use gpsdr_vcan_tests::vcan_or_skip;
use socketcan::{CanFrame, EmbeddedFrame, Socket, StandardId};

fn in_the_vm() -> bool {
    std::fs::read_to_string("/proc/cmdline").is_ok_and(|c| c.contains("vcanvm_run="))
}

fn ip(args: &[&str]) {
    let st = Command::new("ip").args(args).status().unwrap();
    assert!(st.success(), "ip {args:?}");
}

fn date_step(secs: i64) {
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_secs() as i64;
    let st = Command::new("date")
        .arg("-s")
        .arg(format!("@{}", now + secs))
        .stdout(Stdio::null())
        .status()
        .unwrap();
    assert!(st.success(), "date -s");
}

/// Gyro samples received until `dur` passes: (test's monotonic time, sample).
fn collect(sub: &TopicSubscriber<GyroSampleV1>, dur: Duration) -> Vec<(i64, GyroSampleV1)> {
    let end = Instant::now() + dur;
    let mut got = Vec::new();
    while Instant::now() < end {
        match sub.receive().unwrap() {
            Some(g) => got.push((monotonic_now().as_ns(), g)),
            None => std::thread::sleep(Duration::from_millis(2)),
        }
    }
    got
}

/// How far the published receive times are from when the test saw them, s (max).
fn worst_stamp_error_s(s: &[(i64, GyroSampleV1)]) -> f64 {
    s.iter()
        .map(|(seen, g)| ((seen - g.header.t_receive_ns) as f64 * 1e-9).abs())
        .fold(0.0, f64::max)
}

#[test]
fn vcan_interface_down_and_up_and_realtime_clock_steps_leave_the_samples_going() {
    let Some(tx) = vcan_or_skip(
        "vcan_interface_down_and_up_and_realtime_clock_steps_leave_the_samples_going",
        "vcan0",
    ) else {
        return;
    };
    let env = TestBus::new("canfault");
    let tmp = &env.dir;
    let bus_cfg = env.bus_config();
    let mapping = data("dbc/toyota_2017_base.mapping.toml");
    let cfg = tmp.join("gpsdr-can.toml");
    std::fs::write(
        &cfg,
        format!(
            "[can]\ninterface = \"vcan0\"\nmapping = {mapping:?}\nread_timeout_ms = 50\n\
             reopen_backoff_min_ms = 50\nreopen_backoff_max_ms = 200\n"
        ),
    )
    .unwrap();
    // The RAV4's yaw-rate frames (0x024), replayed in a loop at 100 Hz.
    let frames: Vec<Vec<u8>> = {
        let f = std::fs::File::open(data("rav4/raw_can.candump.log")).unwrap();
        let mut rd = CandumpReader::new(BufReader::new(f));
        let mut v = Vec::new();
        while let Some(r) = rd.read_record().unwrap() {
            if r.iface.as_str() == "can0" && r.id == 0x024 && v.len() < 500 {
                v.push(r.data().to_vec());
            }
        }
        v
    };
    assert!(frames.len() >= 100, "yaw frames in the log");

    let bus = Bus::open("can-fault-test", &bus_cfg).unwrap();
    let sub = bus.subscriber(CAN_GYRO).unwrap();
    let p = spawn(&env, &["--config", cfg.to_str().unwrap()]);
    let stop = Arc::new(AtomicBool::new(false));
    let sent_err = Arc::new(AtomicU64::new(0));
    let sender = {
        let (stop, sent_err) = (stop.clone(), sent_err.clone());
        std::thread::spawn(move || {
            let mut k = 0usize;
            while !stop.load(Ordering::Relaxed) {
                let f = CanFrame::new(StandardId::new(0x024).unwrap(), &frames[k % frames.len()])
                    .unwrap();
                if tx.write_frame(&f).is_err() {
                    sent_err.fetch_add(1, Ordering::Relaxed);
                }
                k += 1;
                std::thread::sleep(Duration::from_millis(10));
            }
        })
    };
    p.wait_log("gpsdr-can started");
    std::thread::sleep(Duration::from_millis(500));

    // 1. Flowing.
    let before = collect(&sub, Duration::from_secs(2));
    assert!(before.len() > 50, "{} samples before", before.len());

    // 2. Down for a second, then up.
    ip(&["link", "set", "vcan0", "down"]);
    let t_down = Instant::now();
    let during = collect(&sub, Duration::from_secs(1));
    ip(&["link", "set", "vcan0", "up"]);
    let t_up = Instant::now();
    let mut first_after = None;
    let mut after = Vec::new();
    while t_up.elapsed() < Duration::from_secs(20) && after.len() < 100 {
        let got = collect(&sub, Duration::from_millis(20));
        if first_after.is_none() && !got.is_empty() {
            first_after = Some(t_up.elapsed());
        }
        after.extend(got);
    }
    let recovery = first_after.expect("samples resumed after the interface came up");
    println!(
        "interface down {:.1} s: {} samples while down, the first after `up` {:.0} ms later, \
         {} sends failed while down",
        t_up.duration_since(t_down).as_secs_f64(),
        during.len(),
        recovery.as_secs_f64() * 1e3,
        sent_err.load(Ordering::Relaxed)
    );
    assert!(
        recovery < Duration::from_secs(5),
        "recovery took {recovery:?}"
    );
    assert!(worst_stamp_error_s(&after) < 0.5);

    // 3. The guest's realtime clock stepped while frames flow (the VM only).
    if in_the_vm() {
        date_step(10 * 365 * 86_400);
        let plus = collect(&sub, Duration::from_secs(2));
        date_step(-10 * 365 * 86_400 - 3600);
        let minus = collect(&sub, Duration::from_secs(2));
        date_step(3600);
        println!(
            "realtime clock +10 years: {} samples in 2 s, published receive time at most {:.3} s \
             from the test's monotonic clock; then -1 h: {} samples, at most {:.3} s",
            plus.len(),
            worst_stamp_error_s(&plus),
            minus.len(),
            worst_stamp_error_s(&minus)
        );
        for (what, s) in [("+10 years", &plus), ("-1 h", &minus)] {
            assert!(s.len() > 100, "{what}: only {} samples in 2 s", s.len());
            assert!(
                worst_stamp_error_s(s) < 0.5,
                "{what}: a receive time {:.3} s off",
                worst_stamp_error_s(s)
            );
            assert!(
                s.windows(2)
                    .all(|w| w[1].1.header.t_receive_ns >= w[0].1.header.t_receive_ns),
                "{what}: receive times never go backwards"
            );
        }
    } else {
        println!("not in the qemu VM: the realtime clock is not stepped (never on a host)");
    }

    stop.store(true, Ordering::Relaxed);
    sender.join().unwrap();
    let _ = Command::new("kill")
        .arg("-TERM")
        .arg(p.child.id().to_string())
        .status();
    let exit = p.wait_log("exit");
    println!("gpsdr-can: {exit}");
    let mut child = p.child;
    let _ = child.wait();
}
