//! `gpsdr-can --record` on real SocketCAN (vcan0, in the qemu VM of tests/run): frames
//! of the RAV4 minute written to vcan0 are recorded in candump `-l` format, mapped ids
//! only (the kernel filters), in order, each with its kernel stamp on CLOCK_REALTIME;
//! the recording then replays (`--replay`) to the samples the live reader published.

mod common;

use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use common::{WAIT, spawn};
use gpsdr_decode::candump::{CandumpReader, parse_line};
use gpsdr_ipc_types::services::{CAN_GYRO, CAN_WHEEL};
use gpsdr_ipc_types::{Bus, GyroSampleV1};
use gpsdr_test_support::{TestBus, data};
use gpsdr_vcan_tests::vcan_or_skip;
use socketcan::{CanFrame, EmbeddedFrame, Socket, StandardId};

const SLICE_LINES: usize = 2500;

fn realtime_ns() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap()
        .as_nanos() as i64
}

/// Receives until `got` holds `n` samples.
fn receive_gyro(
    sub: &gpsdr_ipc_types::TopicSubscriber<GyroSampleV1>,
    n: usize,
    mut got: Vec<GyroSampleV1>,
) -> Vec<GyroSampleV1> {
    let end = Instant::now() + WAIT;
    while got.len() < n {
        assert!(Instant::now() < end, "{} of {n} gyro samples", got.len());
        match sub.receive().unwrap() {
            Some(g) => got.push(g),
            None => std::thread::sleep(Duration::from_millis(1)),
        }
    }
    got
}

#[test]
fn vcan_gpsdr_can_records_the_frames_it_reads_as_candump_and_they_replay() {
    let Some(tx) = vcan_or_skip(
        "vcan_gpsdr_can_records_the_frames_it_reads_as_candump_and_they_replay",
        "vcan0",
    ) else {
        return;
    };
    let env = TestBus::new("canrec");
    let tmp = &env.dir;
    let bus_cfg = env.bus_config();
    let mapping = data("dbc/toyota_2017_base.mapping.toml");
    let ids = gpsdr_can::load_mapping(&mapping).unwrap().ids();
    // The can0 frames of the slice; the unmapped ones must not reach the recording.
    let log = std::fs::read_to_string(data("rav4/raw_can.candump.log")).unwrap();
    let frames: Vec<(u32, Vec<u8>)> = log
        .lines()
        .take(SLICE_LINES)
        .filter(|l| l.split_whitespace().nth(1) == Some("can0"))
        .map(|l| {
            let r = parse_line(l.as_bytes()).unwrap().unwrap();
            (r.id, r.data().to_vec())
        })
        .collect();
    let mapped: Vec<&(u32, Vec<u8>)> = frames.iter().filter(|f| ids.contains(&f.0)).collect();
    let yaw_frames = mapped.iter().filter(|f| f.0 == 0x024).count();
    assert!(yaw_frames > 50 && mapped.len() < frames.len() / 2);

    let cfg = tmp.join("can.toml");
    std::fs::write(
        &cfg,
        format!(
            "[can]\ninterface = \"vcan0\"\nmapping = {:?}\n[status]\ninterval_s = 0\n",
            mapping.display().to_string()
        ),
    )
    .unwrap();
    let rec = tmp.join("rec.log");
    let bus = Bus::open("can-rec-sub", &bus_cfg).unwrap();
    let gyro_sub = bus.subscriber(CAN_GYRO).unwrap();
    let _wheel_sub = bus.subscriber(CAN_WHEEL).unwrap();
    let d = spawn(
        &env,
        &[
            "--config",
            cfg.to_str().unwrap(),
            "--record",
            rec.to_str().unwrap(),
        ],
    );
    d.wait_log("listening on vcan0");

    let rt0 = realtime_ns();
    // Received while sending: the subscriber's queue holds 64.
    let mut live = Vec::new();
    for (k, (fid, bytes)) in frames.iter().enumerate() {
        let f = CanFrame::new(StandardId::new(*fid as u16).unwrap(), bytes).unwrap();
        loop {
            match tx.write_frame(&f) {
                Ok(()) => break,
                // ENOBUFS: vcan's tx queue is full; try again.
                Err(e) if e.raw_os_error() == Some(105) => std::thread::yield_now(),
                Err(e) => panic!("write_frame: {e}"),
            }
        }
        // Never more than a socket buffer ahead of the reader (docs/TESTING.md).
        if k % 32 == 31 {
            std::thread::sleep(Duration::from_millis(2));
            while let Some(g) = gyro_sub.receive().unwrap() {
                live.push(g);
            }
        }
    }
    let rt1 = realtime_ns();
    let live = receive_gyro(&gyro_sub, yaw_frames, live);
    let exit = d.terminate("exit: ");
    assert!(exit.contains("record_errors=0"), "{exit}");

    // The recording: a clock header, then exactly the mapped frames, in order, stamped
    // within the sending on CLOCK_REALTIME.
    let text = std::fs::read_to_string(&rec).unwrap();
    assert!(
        text.starts_with("# clock=realtime\n"),
        "{}",
        &text[..text.len().min(200)]
    );
    let mut r = CandumpReader::new(text.as_bytes());
    let mut got = Vec::new();
    let mut last_t = i64::MIN;
    while let Some(c) = r.read_record().unwrap() {
        assert_eq!(c.iface.as_str(), "vcan0");
        let t = c.t.as_ns();
        assert!(
            (rt0 - 1_000..=rt1).contains(&t) && t >= last_t,
            "frame {}: stamp {t} outside the sending [{rt0}, {rt1}] or backwards",
            got.len()
        );
        last_t = t;
        got.push((c.id, c.data().to_vec()));
    }
    assert_eq!(r.clock(), Some("realtime"));
    assert_eq!(r.counts().rejected, 0);
    let want: Vec<(u32, Vec<u8>)> = mapped.iter().map(|f| (*f).clone()).collect();
    assert_eq!(got.len(), want.len(), "mapped frames recorded");
    assert!(got == want, "the recorded frames are those sent, in order");

    // Replayed, the recording gives the samples the live reader published.
    let p = spawn(
        &env,
        &[
            "--config",
            cfg.to_str().unwrap(),
            "--replay",
            rec.to_str().unwrap(),
            // The sending took a few tens of ms: a quarter of its pace.
            "--speed",
            "0.25",
        ],
    );
    let replayed = receive_gyro(&gyro_sub, yaw_frames, Vec::new());
    p.wait_log("replay exit");
    let mut child = p.child;
    assert!(child.wait().unwrap().success());
    for (k, (a, b)) in live.iter().zip(&replayed).enumerate() {
        assert_eq!(
            a.yaw_rate_ccw_dps.to_bits(),
            b.yaw_rate_ccw_dps.to_bits(),
            "gyro {k}"
        );
        assert!(
            (rt0 - 1_000..=rt1).contains(&b.header.t_receive_ns),
            "gyro {k} on realtime"
        );
    }
}
