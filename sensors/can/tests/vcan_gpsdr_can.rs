//! `gpsdr-can` as a process on real SocketCAN (vcan0, in the qemu VM of tests/run):
//! canplayer replays the first 2500 lines of the RAV4 minute (its can0 frames, at the
//! log's own pace) and this test, subscribed over iceoryx2 in another process, checks
//! every gyro and wheel sample against the dataset's own decoded CSVs; then a burst of
//! 1500 mapped frames, written as fast as the socket takes them, must arrive with no
//! kernel drop (the default receive buffer holds about 277).

mod common;

use std::io::{BufReader, Write};
use std::process::Command;
use std::time::{Duration, Instant};

use common::{
    WAIT, assert_one_sequence, assert_samples_match_rows, csv_rows, ns, receive_samples, spawn,
};
use gpsdr_decode::candump::CandumpReader;
use gpsdr_ipc_types::clock::monotonic_now;
use gpsdr_ipc_types::services::{CAN_GYRO, CAN_WHEEL};
use gpsdr_ipc_types::{Bus, Message};
use gpsdr_test_support::{TestBus, data, num};
use gpsdr_vcan_tests::vcan_or_skip;
use socketcan::{CanFrame, EmbeddedFrame, Socket, StandardId};

const SLICE_LINES: usize = 2500;

#[test]
fn vcan_gpsdr_can_publishes_the_rav4_samples_and_survives_a_burst() {
    let Some(tx) = vcan_or_skip(
        "vcan_gpsdr_can_publishes_the_rav4_samples_and_survives_a_burst",
        "vcan0",
    ) else {
        return;
    };
    let env = TestBus::new("cantest");
    let tmp = &env.dir;
    let bus_cfg = env.bus_config();

    // The slice: can0 lines of the first SLICE_LINES of the log.
    let log = std::fs::read_to_string(data("rav4/raw_can.candump.log")).unwrap();
    let slice: Vec<&str> = log
        .lines()
        .take(SLICE_LINES)
        .filter(|l| l.split_whitespace().nth(1) == Some("can0"))
        .collect();
    let slice_path = tmp.join("slice.log");
    std::fs::write(&slice_path, slice.join("\n") + "\n").unwrap();
    let ids = gpsdr_can::load_mapping(&data("dbc/toyota_2017_base.mapping.toml"))
        .unwrap()
        .ids();
    let mut rd = CandumpReader::new(slice_path_reader(&slice_path));
    let mut t_first = None;
    let mut t_last = 0;
    let mut mapped = 0u64;
    while let Some(r) = rd.read_record().unwrap() {
        let t = r.t.as_ns() / 1000;
        t_first.get_or_insert(t);
        t_last = t;
        if ids.contains(&r.id) {
            mapped += 1;
        }
    }
    let (t_first, n_frames) = (t_first.unwrap(), slice.len() as u64);
    let (t0_ns, t1_ns) = (t_first * 1000, t_last * 1000);
    let yaw_rows = csv_rows("rav4/can_0x024_kinematics_decoded.csv", t0_ns, t1_ns);
    let wheel_rows = csv_rows("rav4/can_wheel_speeds.csv", t0_ns, t1_ns);
    assert!(
        yaw_rows.len() > 50 && wheel_rows.len() > 50,
        "slice too short"
    );
    assert!(
        mapped < n_frames / 4,
        "most frames are unmapped ids, for the filters"
    );

    // Subscribers first (start order does not matter), then the daemon.
    let bus = Bus::open("can-test-sub", &bus_cfg).unwrap();
    let gyro_sub = bus.subscriber(CAN_GYRO).unwrap();
    let wheel_sub = bus.subscriber(CAN_WHEEL).unwrap();
    let cfg = tmp.join("can.toml");
    std::fs::write(
        &cfg,
        format!(
            "[can]\ninterface = \"vcan0\"\nmapping = {:?}\n[status]\ninterval_s = 0\n",
            data("dbc/toyota_2017_base.mapping.toml")
                .display()
                .to_string()
        ),
    )
    .unwrap();
    let d = spawn(&env, &["--config", cfg.to_str().unwrap()]);
    let listening = d.wait_log("listening on vcan0");
    eprintln!("{listening}");

    let t0 = monotonic_now().as_ns();
    let mut player = Command::new("canplayer")
        .args(["-I", slice_path.to_str().unwrap(), "vcan0=can0"])
        .spawn()
        .expect("canplayer (can-utils)");
    let (gyro, wheel) = receive_samples(
        &gyro_sub,
        &wheel_sub,
        (yaw_rows.len(), wheel_rows.len()),
        WAIT,
    );
    assert!(player.wait().unwrap().success(), "canplayer failed");
    std::thread::sleep(Duration::from_millis(300));
    assert!(
        gyro_sub.receive().unwrap().is_none(),
        "more gyro samples than 0x024 frames"
    );
    assert!(
        wheel_sub.receive().unwrap().is_none(),
        "more wheel samples than 0x0AA frames"
    );
    let t1 = monotonic_now().as_ns();

    fn check_header<M: Message>(what: &str, msgs: &[M], t0: i64, t1: i64) {
        let mut last = t0;
        let mut last_seq = None;
        for (k, m) in msgs.iter().enumerate() {
            let h = m.header();
            assert!(
                last_seq < Some(h.seq),
                "{what} {k}: seq {} not increasing",
                h.seq
            );
            last_seq = Some(h.seq);
            assert_eq!(h.source, 2, "{what} {k}: CAN_READER");
            assert_eq!(h.t_valid_ns, h.t_receive_ns, "{what} {k}: latency 0");
            assert!(
                h.t_receive_ns >= last && h.t_receive_ns <= t1,
                "{what} {k}: receive time {} not in [{last}, {t1}]",
                h.t_receive_ns
            );
            assert!(
                h.t_publish_ns >= h.t_receive_ns,
                "{what} {k}: published before received"
            );
            last = h.t_receive_ns;
        }
    }
    check_header("gyro", &gyro, t0, t1);
    check_header("wheel", &wheel, t0, t1);
    assert_one_sequence(&gyro, &wheel);
    assert_samples_match_rows(&gyro, &yaw_rows, &wheel, &wheel_rows);
    // A gap between two frames' receive times is the log's gap, give or take the VM's
    // scheduling: the stamps are the kernel's, so replay pacing shows through.
    let span_ns = gyro.last().unwrap().header.t_receive_ns - gyro[0].header.t_receive_ns;
    let log_span_ns = ns(&yaw_rows.last().unwrap()[0]) - ns(&yaw_rows[0][0]);
    assert!(
        span_ns > log_span_ns / 2,
        "receive times span {span_ns} ns, the log {log_span_ns} ns"
    );

    // The burst: 1500 yaw frames as fast as vcan takes them.
    let burst = 1500u64;
    let frame = CanFrame::new(
        StandardId::new(0x024).unwrap(),
        &[0x01, 0xFE, 0x01, 0xD5, 0x41, 0xF9, 0x80, 0xBB],
    )
    .unwrap();
    let mut sent = 0;
    while sent < burst {
        match tx.write_frame(&frame) {
            Ok(()) => sent += 1,
            // ENOBUFS: vcan's tx queue is full; the frame was not sent, so try again.
            Err(e) if e.raw_os_error() == Some(libc_enobufs()) => std::thread::yield_now(),
            Err(e) => panic!("write_frame: {e}"),
        }
    }
    // SIGTERM once the daemon has read them all (or after the wait): its exit summary.
    // Drain what reaches us (the subscriber's buffer of 64 may overflow; the daemon's
    // counters below decide) until 1 s of quiet.
    let mut quiet_since = Instant::now();
    while quiet_since.elapsed() < Duration::from_secs(1) {
        match gyro_sub.receive().unwrap() {
            Some(g) => {
                assert_eq!(format!("{:.3}", g.yaw_rate_ccw_dps), "-0.560");
                quiet_since = Instant::now();
            }
            None => std::thread::sleep(Duration::from_millis(1)),
        }
    }
    std::thread::sleep(Duration::from_millis(500));
    let exit = d.terminate("exit: ");
    assert_eq!(num(&exit, "kernel_drops"), 0, "{exit}");
    assert_eq!(
        num(&exit, "frames"),
        mapped + burst,
        "kernel filters pass only mapped ids, and no frame is lost: {exit}"
    );
    assert_eq!(num(&exit, "not_mapped"), 0, "{exit}");
    assert_eq!(num(&exit, "gyro"), yaw_rows.len() as u64 + burst, "{exit}");
    assert_eq!(num(&exit, "wheel"), wheel_rows.len() as u64, "{exit}");
    assert_eq!(
        num(&exit, "stamps_across_step") + num(&exit, "stamps_missing"),
        0,
        "{exit}"
    );
    assert_eq!(
        num(&exit, "publish_errors") + num(&exit, "read_errors"),
        0,
        "{exit}"
    );
    let _ = std::io::stderr().flush();
}

fn slice_path_reader(p: &std::path::Path) -> BufReader<std::fs::File> {
    BufReader::new(std::fs::File::open(p).unwrap())
}

const fn libc_enobufs() -> i32 {
    105
}
