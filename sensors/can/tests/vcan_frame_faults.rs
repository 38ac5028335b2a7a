//! Faults on a real CAN bus (vcan0, in the qemu VM of tests/run), through the real
//! `gpsdr-can` process and, where the pose matters, the real `gpsdrd` and a pose
//! subscriber in this process (iceoryx2 across processes, a private bus per test).
//!
//! The base traffic is a slice of the real RAV4 log (tests/data/rav4, its can0 frames
//! with the mapped ids 0x024 yaw rate, 0x0AA wheel speeds, 0x3BC gear), written to vcan0
//! by this test at the log's pace; the Hyundai tests (wheel pulse counters, alive
//! counters) write frames made here from the committed DBC, a car at constant speed.
//! Each fault is spliced in at a known time. Every test prints its figures (`FIGURES`)
//! and asserts counts and flags, never timing: the VM is emulated and stalls tens of ms.
//!
//! gpsdrd runs without GPS (the faults are the CAN bus's): its poses are the
//! dead-reckoning part (yaw rate, speed, distance, flags), position and heading unknown.

mod common;

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::channel;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use common::{WAIT, bin, spawn};
use gpsdr_decode::candump::CandumpReader;
use gpsdr_decode::drive_folder::DEFAULT_MAX_PULSES_PER_S;
use gpsdr_ipc_types::gyro::gyro_valid;
use gpsdr_ipc_types::pose::pose_flags;
use gpsdr_ipc_types::services::{CAN_GYRO, CAN_WHEEL, FUSION_POSE, FUSION_STATUS};
use gpsdr_ipc_types::wheel::wheel_valid;
use gpsdr_ipc_types::{Bus, GyroSampleV1, PoseV1, StatusV1, WheelSampleV1};
use gpsdr_test_support::{Proc, TestBus, built_exe, data, num};
use gpsdr_vcan_tests::vcan_or_skip;
use socketcan::{CanFrame, CanSocket, EmbeddedFrame, Socket, StandardId};

const YAW: u32 = 0x024;
const WHEELS: u32 = 0x0AA;
const GEAR: u32 = 0x3BC;
/// Hyundai (opendbc hyundai_can.dbc): ESP12 (yaw rate, 4-bit alive counter) and
/// WHL_PUL11 (8-bit wheel pulse counters, direction bits; 6 bytes in the DBC).
const ESP12: u32 = 544;
const WHL_PUL11: u32 = 903;
/// Pulses per 20 ms WHL_PUL11 frame in the Hyundai traffic (150 pulses/s: the 8-bit
/// counters wrap every 1.7 s).
const PULSES_PER_FRAME: u64 = 3;
const METRES_PER_PULSE: f64 = 0.02;

/// One frame to write, at `t_s` after the start of the traffic.
#[derive(Clone, Debug)]
struct Frame {
    t_s: f64,
    id: u32,
    data: Vec<u8>,
}

/// The RAV4 log's can0 frames with mapped ids in [from_s, to_s) of the log, times from
/// `from_s`.
fn rav4_frames(from_s: f64, to_s: f64) -> Vec<Frame> {
    let f = std::fs::File::open(data("rav4/raw_can.candump.log")).unwrap();
    let mut rd = CandumpReader::new(std::io::BufReader::new(f));
    let mut t0 = None;
    let mut out = Vec::new();
    while let Some(r) = rd.read_record().unwrap() {
        let t = r.t.as_secs_f64();
        let t = t - *t0.get_or_insert(t);
        if r.iface.as_str() != "can0" || ![YAW, WHEELS, GEAR].contains(&r.id) {
            continue;
        }
        if t >= to_s {
            break;
        }
        if t >= from_s {
            out.push(Frame {
                t_s: t - from_s,
                id: r.id,
                data: r.data().to_vec(),
            });
        }
    }
    out
}

fn hyundai_mapping() -> gpsdr_decode::can_mapping::CarMapping {
    gpsdr_can::load_mapping(&data("dbc/hyundai_can.mapping.toml")).unwrap()
}

/// ESP12 with a yaw rate and alive counter (mod 16).
fn esp12(m: &gpsdr_decode::can_mapping::CarMapping, yaw_dps: f64, counter: u64) -> Vec<u8> {
    let mut d = vec![0u8; 8];
    m.encode_yaw_rate(yaw_dps, &mut d).unwrap().unwrap();
    let mi = m.integrity().iter().find(|i| i.id == ESP12).unwrap();
    mi.counter[0].insert_raw(counter % 16, &mut d).unwrap();
    d
}

/// WHL_PUL11: four counters (mod 256), every wheel's direction code 1 (forward).
fn whl_pul11(count: u64) -> Vec<u8> {
    let c = (count % 256) as u8;
    vec![c, c, c, c, 0x55, 0]
}

/// `secs` of a Hyundai at constant speed, yaw 0: ESP12 every 10 ms, WHL_PUL11 every
/// 20 ms with [`PULSES_PER_FRAME`]; `pulses(k)` gives the counter of wheel frame k.
fn hyundai_frames(secs: f64, mut pulses: impl FnMut(u64) -> u64) -> Vec<Frame> {
    let m = hyundai_mapping();
    let mut out = Vec::new();
    let n = (secs * 100.0) as u64;
    for k in 0..n {
        let t_s = k as f64 * 0.010;
        out.push(Frame {
            t_s,
            id: ESP12,
            data: esp12(&m, 0.0, k),
        });
        if k % 2 == 0 {
            out.push(Frame {
                t_s: t_s + 0.001,
                id: WHL_PUL11,
                data: whl_pul11(pulses(k / 2)),
            });
        }
    }
    out
}

/// Writes `frames` to `tx` at their times divided by `speed`; returns how many.
fn play(tx: &CanSocket, frames: &[Frame], speed: f64) -> u64 {
    let start = Instant::now();
    let mut n = 0;
    for f in frames {
        let at = start + Duration::from_secs_f64(f.t_s / speed);
        if let Some(d) = at.checked_duration_since(Instant::now()) {
            std::thread::sleep(d);
        }
        let frame = CanFrame::new(StandardId::new(f.id as u16).unwrap(), &f.data).unwrap();
        loop {
            match tx.write_frame(&frame) {
                Ok(()) => break,
                // ENOBUFS: vcan's tx queue is full; the frame was not sent.
                Err(e) if e.raw_os_error() == Some(105) => std::thread::yield_now(),
                Err(e) => panic!("write_frame: {e}"),
            }
        }
        n += 1;
    }
    n
}

/// What this test's subscriber saw.
#[derive(Default)]
struct Seen {
    gyro: Vec<GyroSampleV1>,
    wheel: Vec<WheelSampleV1>,
    poses: Vec<PoseV1>,
    status: Option<StatusV1>,
}

/// One fault run: gpsdr-can on vcan0, optionally gpsdrd, and a subscriber thread.
struct Rig {
    name: &'static str,
    bus: TestBus,
    can: Proc,
    daemon: Option<Proc>,
    stop: Arc<AtomicBool>,
    seen: JoinHandle<Seen>,
}

/// What a finished run gave.
struct Run {
    seen: Seen,
    can_exit: String,
    daemon_exit: Option<String>,
}

impl Rig {
    fn start(name: &'static str, mapping: &Path, daemon_core: Option<&str>) -> Rig {
        let test_bus = TestBus::new(name);
        let bus = test_bus.bus_config();
        // The subscriber first (start order does not matter; nothing is missed).
        let stop = Arc::new(AtomicBool::new(false));
        let (ready_tx, ready_rx) = channel();
        let with_daemon = daemon_core.is_some();
        let seen = {
            let (bus, stop) = (bus.clone(), stop.clone());
            std::thread::spawn(move || {
                let b = Bus::open("faults-sub", &bus).unwrap();
                let gyro = b.subscriber(CAN_GYRO).unwrap();
                let wheel = b.subscriber(CAN_WHEEL).unwrap();
                let pose = with_daemon.then(|| b.subscriber(FUSION_POSE).unwrap());
                let status = with_daemon.then(|| b.subscriber(FUSION_STATUS).unwrap());
                ready_tx.send(()).unwrap();
                let mut s = Seen::default();
                loop {
                    let last = stop.load(Ordering::Relaxed);
                    let mut any = false;
                    while let Some(g) = gyro.receive().unwrap() {
                        s.gyro.push(g);
                        any = true;
                    }
                    while let Some(w) = wheel.receive().unwrap() {
                        s.wheel.push(w);
                        any = true;
                    }
                    if let Some(p) = &pose {
                        while let Some(m) = p.receive().unwrap() {
                            s.poses.push(m);
                            any = true;
                        }
                    }
                    if let Some(st) = &status {
                        while let Some(m) = st.receive().unwrap() {
                            s.status = Some(m);
                        }
                    }
                    if last {
                        return s;
                    }
                    if !any {
                        std::thread::sleep(Duration::from_millis(1));
                    }
                }
            })
        };
        ready_rx.recv_timeout(WAIT).expect("subscriber ready");
        let daemon = daemon_core.map(|core| {
            let cfg = test_bus.write(
                "gpsdrd.toml",
                &format!(
                    "[vehicle]\nid = \"{name}\"\nmapping = {:?}\n[core]\n{core}\n\
                     [calibration]\npath = \"\"\n[status]\ninterval_ms = 200\n",
                    mapping.display().to_string()
                ),
            );
            let d = Proc::spawn(
                "gpsdrd",
                test_bus
                    .cmd(built_exe(&bin(), "gpsdrd"))
                    .arg("--config")
                    .arg(&cfg),
            );
            d.wait_log("gpsdrd started");
            d
        });
        let cfg = test_bus.write(
            "can.toml",
            &format!(
                "[can]\ninterface = \"vcan0\"\nmapping = {:?}\n[status]\ninterval_s = 0\n",
                mapping.display().to_string()
            ),
        );
        let can = spawn(&test_bus, &["--config", cfg.to_str().unwrap()]);
        can.wait_log("listening on vcan0");
        Rig {
            name,
            bus: test_bus,
            can,
            daemon,
            stop,
            seen,
        }
    }

    /// Lets the last samples through, stops gpsdr-can, then gpsdrd, then the subscriber.
    fn finish(self) -> Run {
        std::thread::sleep(Duration::from_millis(1500));
        let can_exit = self.can.terminate("exit: ");
        std::thread::sleep(Duration::from_millis(700));
        let daemon_exit = self.daemon.map(|d| d.terminate("exit on"));
        self.stop.store(true, Ordering::Relaxed);
        let seen = self.seen.join().unwrap();
        eprintln!("FIGURES {}: gpsdr-can {can_exit}", self.name);
        if let Some(d) = &daemon_exit {
            eprintln!("FIGURES {}: gpsdrd {d}", self.name);
        }
        drop(self.bus);
        Run {
            seen,
            can_exit,
            daemon_exit,
        }
    }
}

fn f(line: &str, key: &str) -> u64 {
    num(line, key)
}

impl Run {
    /// gpsdr-can's exit line, gpsdrd's, and the poses.
    fn parts(&self) -> (&String, &String, &Vec<PoseV1>) {
        (
            &self.can_exit,
            self.daemon_exit.as_ref().unwrap(),
            &self.seen.poses,
        )
    }
}

/// `frames` played at their pace through gpsdr-can and gpsdrd (`core`), the poses
/// checked ([`check_poses`]): the run and the frames written.
fn run_with_daemon(
    tx: &CanSocket,
    name: &str,
    tag: &'static str,
    mapping: &Path,
    core: &str,
    frames: &[Frame],
) -> (Run, u64) {
    let rig = Rig::start(tag, mapping, Some(core));
    let written = play(tx, frames, 1.0);
    let run = rig.finish();
    check_poses(name, &run);
    (run, written)
}

/// Asserts the daemon's counts against the poses this test received, and that no pose
/// field is NaN or infinite.
fn check_poses(name: &str, run: &Run) {
    let d = run.daemon_exit.as_ref().unwrap();
    let poses = &run.seen.poses;
    assert_eq!(
        poses.len() as u64,
        f(d, "poses"),
        "{name}: the subscriber got every pose gpsdrd made"
    );
    for (k, p) in poses.iter().enumerate() {
        for (what, v) in [
            ("speed", p.speed_mps),
            ("yaw rate", p.yaw_rate_ccw_dps),
            ("distance", p.distance_m),
            ("gyro bias", p.gyro_bias_dps),
            ("gyro scale", p.gyro_scale),
            ("odo scale", p.odo_scale),
            ("heading sigma", p.heading_1sigma_deg),
        ] {
            assert!(v.is_finite(), "{name}: pose {k}: {what} {v}");
        }
    }
    assert!(
        poses
            .windows(2)
            .all(|w| w[0].header.t_valid_ns <= w[1].header.t_valid_ns),
        "{name}: pose times never go back"
    );
}

/// Poses made from a gyro sample: the others are made from a wheel sample while the
/// gyro is past its deadline, and say GYRO_SILENT (a VM stall of the writer over
/// 100 ms makes one too).
fn gyro_poses(poses: &[PoseV1]) -> u64 {
    poses
        .iter()
        .filter(|p| p.flags & pose_flags::GYRO_SILENT == 0)
        .count() as u64
}

/// Longest interval between consecutive poses, s.
fn longest_pose_gap_s(poses: &[PoseV1]) -> f64 {
    poses
        .windows(2)
        .map(|w| (w[1].header.t_valid_ns - w[0].header.t_valid_ns) as f64 * 1e-9)
        .fold(0.0, f64::max)
}

fn toyota() -> PathBuf {
    std::fs::canonicalize(data("dbc/toyota_2017_base.mapping.toml")).unwrap()
}

fn hyundai() -> PathBuf {
    std::fs::canonicalize(data("dbc/hyundai_can.mapping.toml")).unwrap()
}

const TOYOTA_CORE: &str = "yaw_lsb_dps = 0.244";

/// Fault 1: frames of a mapped id shorter than the DBC says (8 bytes for all three).
/// A frame longer than the DBC cannot happen here (classical CAN stops at 8); the
/// Hyundai pulse test sends 8-byte WHL_PUL11 frames (6 in the DBC).
#[test]
fn vcan_fault_short_frames_are_counted_and_invent_no_value() {
    let name = "vcan_fault_short_frames_are_counted_and_invent_no_value";
    let Some(tx) = vcan_or_skip(name, "vcan0") else {
        return;
    };
    let mut frames = rav4_frames(5.0, 8.0);
    let base_yaw = frames.iter().filter(|f| f.id == YAW).count() as u64;
    let base_wheel = frames.iter().filter(|f| f.id == WHEELS).count() as u64;
    let base_gear = frames.iter().filter(|f| f.id == GEAR).count() as u64;
    let base_short = frames.iter().filter(|f| f.data.len() < 8).count() as u64;
    let full_yaw = frames.iter().find(|f| f.id == YAW && f.data.len() == 8);
    let full_yaw = full_yaw.unwrap().data.clone();
    let full_wheel = frames.iter().find(|f| f.id == WHEELS).unwrap().data.clone();
    // The faults, 10 ms apart from 1.5 s on: yaw cut to 0, 1 and 2 bytes, wheel speeds
    // cut to 0 and 3 bytes, gear cut to 0.
    let cuts: [(u32, &[u8]); 6] = [
        (YAW, &[]),
        (YAW, &full_yaw[..1]),
        (YAW, &full_yaw[..2]),
        (WHEELS, &[]),
        (WHEELS, &full_wheel[..3]),
        (GEAR, &[]),
    ];
    for (k, (id, d)) in cuts.iter().enumerate() {
        frames.push(Frame {
            t_s: 1.5 + 0.010 * k as f64 + 0.0005,
            id: *id,
            data: d.to_vec(),
        });
    }
    frames.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
    let rig = Rig::start("shortframes", &toyota(), None);
    let written = play(&tx, &frames, 1.0);
    let run = rig.finish();
    let e = &run.can_exit;
    let yaw_of = |d: &[u8]| {
        // YAW_RATE 1|10@0+ (0.244,-125): byte 0 bits 1-0, then byte 1.
        (((u32::from(d[0]) & 3) << 8) | u32::from(d[1])) as f64 * 0.244 - 125.0
    };
    let g = &run.seen.gyro;
    let cut1 = (((u32::from(full_yaw[0]) & 3) << 8) as f64) * 0.244 - 125.0;
    let n_cut1 = g
        .iter()
        .filter(|s| (s.yaw_rate_ccw_dps - cut1).abs() < 1e-9)
        .count();
    let n_cut2 = g
        .iter()
        .filter(|s| (s.yaw_rate_ccw_dps - yaw_of(&full_yaw)).abs() < 1e-9)
        .count();
    let wheels_without_speed = run
        .seen
        .wheel
        .iter()
        .filter(|w| w.valid_mask & wheel_valid::WHEEL_SPEED == 0)
        .count() as u64;
    let min_speed = run
        .seen
        .wheel
        .iter()
        .filter(|w| w.valid_mask & wheel_valid::WHEEL_SPEED != 0)
        .flat_map(|w| w.wheel_speed_mps)
        .fold(f64::INFINITY, f64::min);
    eprintln!(
        "FIGURES {name}: wrote {written} frames ({base_yaw} yaw, {base_wheel} wheel, {base_gear} gear, \
         {base_short} of them shorter than the DBC in the log itself, + 6 cut); gpsdr-can: frames {} \
         zero_padded {} gyro {} wheel {} directions {}; the 1-byte yaw frame published as {cut1:.3} deg/s \
         ({n_cut1} samples), the 2-byte one as {:.3} deg/s (whole signal, {n_cut2} samples with \
         that value); wheel samples without speeds {wheels_without_speed}; lowest wheel speed \
         published {min_speed:.3} m/s",
        f(e, "frames"),
        f(e, "zero_padded"),
        f(e, "gyro"),
        f(e, "wheel"),
        f(e, "directions"),
        yaw_of(&full_yaw),
    );
    assert_eq!(f(e, "frames"), written, "{e}");
    assert_eq!(f(e, "kernel_drops"), 0, "{e}");
    assert_eq!(
        f(e, "zero_padded"),
        base_short + 6,
        "every short frame counted: {e}"
    );
    // The 0-byte yaw frame gives no sample (it gave -125 deg/s before the fix); the
    // 1-byte one still gives a zero-padded value (its high bits are there).
    assert_eq!(f(e, "gyro"), base_yaw + 2, "{e}");
    assert_eq!(g.len() as u64, base_yaw + 2);
    assert!(n_cut1 >= 1 && n_cut2 >= 1);
    assert!(
        g.iter().all(|s| s.yaw_rate_ccw_dps != -125.0),
        "no yaw rate invented from no bits"
    );
    // Both cut wheel frames are published without wheel speeds (the daemon skips them):
    // never the DBC's offset, -67.67 km/h, as a speed.
    assert_eq!(f(e, "wheel"), base_wheel + 2, "{e}");
    assert_eq!(wheels_without_speed, 2);
    assert!(min_speed >= 0.0, "no negative wheel speed: {min_speed}");
    assert_eq!(
        f(e, "directions"),
        base_gear,
        "the 0-byte gear frame gives none: {e}"
    );
    assert_eq!(f(e, "dropped_frames") + f(e, "read_errors"), 0, "{e}");
}

/// Fault 6 (frame order): two yaw frames swapped on the bus. The kernel stamps frames
/// as they arrive, so time cannot go back within one socket's stream: gpsdr-can
/// publishes them in bus order, receive times never decreasing, one sequence.
#[test]
fn vcan_fault_swapped_frames_keep_bus_order_and_monotonic_stamps() {
    let name = "vcan_fault_swapped_frames_keep_bus_order_and_monotonic_stamps";
    let Some(tx) = vcan_or_skip(name, "vcan0") else {
        return;
    };
    let mut frames: Vec<Frame> = rav4_frames(20.0, 22.0)
        .into_iter()
        .filter(|f| f.id == YAW && f.data.len() == 8)
        .collect();
    // Swap the data of the first two neighbouring yaw frames from 50 on whose yaw
    // rates differ; the times stay.
    let k = (50..frames.len() - 1)
        .find(|&k| frames[k].data[..2] != frames[k + 1].data[..2])
        .expect("two different yaw rates");
    let (a, b) = (frames[k].data.clone(), frames[k + 1].data.clone());
    frames[k].data = b;
    frames[k + 1].data = a;
    let rig = Rig::start("swapped", &toyota(), None);
    let written = play(&tx, &frames, 1.0);
    let run = rig.finish();
    let g = &run.seen.gyro;
    let yaw = |d: &[u8]| (((u32::from(d[0]) & 3) << 8) | u32::from(d[1])) as f64 * 0.244 - 125.0;
    let in_order = g
        .iter()
        .zip(&frames)
        .filter(|(s, fr)| (s.yaw_rate_ccw_dps - yaw(&fr.data)).abs() < 1e-9)
        .count();
    let back = g
        .windows(2)
        .filter(|w| w[1].header.t_receive_ns < w[0].header.t_receive_ns)
        .count();
    let seq_ok = g.windows(2).all(|w| w[1].header.seq > w[0].header.seq);
    eprintln!(
        "FIGURES {name}: wrote {written} yaw frames (2 swapped); published {}, {in_order} in the \
         order written, receive time going back {back} times, sequence increasing {seq_ok}",
        g.len()
    );
    assert_eq!(g.len() as u64, written);
    assert_eq!(in_order as u64, written, "published in bus order");
    assert_eq!(back, 0);
    assert!(seq_ok);
    assert!(g.iter().all(|s| s.valid_mask == gyro_valid::YAW_RATE));
    assert_eq!(f(&run.can_exit, "kernel_drops"), 0);
}

/// Fault 5: 0.5 s of every mapped frame lost (a bus-off, a cable), then the traffic
/// again. gpsdr-can counts the loss by time; gpsdrd makes no pose in the gap (no
/// input), bridges it, and says so in the flags; the stream resumes with the first frame.
#[test]
fn vcan_fault_half_second_burst_loss_is_counted_bridged_and_flagged() {
    let name = "vcan_fault_half_second_burst_loss_is_counted_bridged_and_flagged";
    let Some(tx) = vcan_or_skip(name, "vcan0") else {
        return;
    };
    let all = rav4_frames(10.0, 18.0);
    let (gap0, gap1) = (4.0, 4.5);
    let lost: Vec<&Frame> = all
        .iter()
        .filter(|f| (gap0..gap1).contains(&f.t_s))
        .collect();
    let lost_yaw = lost.iter().filter(|f| f.id == YAW).count() as u64;
    let lost_wheel = lost.iter().filter(|f| f.id == WHEELS).count() as u64;
    let frames: Vec<Frame> = all
        .iter()
        .filter(|f| !(gap0..gap1).contains(&f.t_s))
        .cloned()
        .collect();
    let sent_yaw = frames.iter().filter(|f| f.id == YAW).count() as u64;
    let (run, written) = run_with_daemon(&tx, name, "burstloss", &toyota(), TOYOTA_CORE, &frames);
    let (e, d, poses) = run.parts();
    // The pose gap: the longest interval between poses.
    let (k_gap, gap_s) = poses
        .windows(2)
        .enumerate()
        .map(|(k, w)| {
            (
                k + 1,
                (w[1].header.t_valid_ns - w[0].header.t_valid_ns) as f64 * 1e-9,
            )
        })
        .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
    let after = &poses[k_gap];
    let t_after = after.header.t_valid_ns;
    // Recovery: the first pose after the gap with neither silent flag.
    let silent = pose_flags::WHEEL_SILENT | pose_flags::GYRO_SILENT;
    let recovered = poses[k_gap..].iter().find(|p| p.flags & silent == 0);
    let recovery_s = recovered.map(|p| (p.header.t_valid_ns - t_after) as f64 * 1e-9);
    let gyro_gap_flagged = poses[k_gap..]
        .iter()
        .take_while(|p| p.header.t_valid_ns - t_after < 900_000_000)
        .all(|p| p.flags & pose_flags::GYRO_GAP != 0);
    let st = run.seen.status.expect("a status");
    eprintln!(
        "FIGURES {name}: dropped {} frames in [{gap0}, {gap1}) s ({lost_yaw} yaw, {lost_wheel} wheel); \
         gpsdr-can: frames {} lost_by_time {} gaps {} gyro {}; gpsdrd: poses {} ({} from yaw frames, \
         {sent_yaw} sent, so {lost_yaw} poses lost), longest pose gap {gap_s:.3} s; pose after the gap: \
         flags {:#x} (GYRO_GAP {}, WHEEL_SILENT {}, GYRO_SILENT {}); no silent flag again {:?} s later; GYRO_GAP \
         on every pose of the next 0.9 s {gyro_gap_flagged}; status: gyro deadlines missed {}, \
         wheel deadlines missed {}, wheel skipped {}",
        lost.len(),
        f(e, "frames"),
        f(e, "lost_by_time"),
        f(e, "gaps"),
        f(e, "gyro"),
        f(d, "poses"),
        gyro_poses(poses),
        after.flags,
        after.flags & pose_flags::GYRO_GAP != 0,
        after.flags & pose_flags::WHEEL_SILENT != 0,
        after.flags & pose_flags::GYRO_SILENT != 0,
        recovery_s,
        st.gyro.deadlines_missed,
        st.wheel.deadlines_missed,
        st.wheel.skipped_invalid,
    );
    assert_eq!(f(e, "frames"), written, "{e}");
    assert_eq!(f(e, "kernel_drops"), 0, "{e}");
    assert_eq!(f(e, "gyro"), sent_yaw, "{e}");
    // Counted by time: at least the frames dropped. Not a count of the burst alone:
    // every interval over 1.5 learnt periods counts, and the RAV4 log's own jitter
    // (0x024: median 11.2 ms, mean 12.1 ms) and the VM's stalls add hundreds.
    assert!(
        f(e, "lost_by_time") >= (lost_yaw + lost_wheel) * 9 / 10,
        "lost_by_time {} for {} dropped: {e}",
        f(e, "lost_by_time"),
        lost_yaw + lost_wheel
    );
    assert!(f(e, "gaps") >= 2, "{e}");
    // One pose per yaw frame sent, none for the lost ones; the stream resumed.
    assert_eq!(gyro_poses(poses), sent_yaw, "{d}");
    assert!(
        (0.45..1.5).contains(&gap_s),
        "the pose gap is the loss: {gap_s} s"
    );
    assert!(poses.len() - k_gap > 100, "poses after the gap");
    assert_ne!(after.flags & pose_flags::GYRO_GAP, 0, "the gap is flagged");
    // The first input after the gap is a yaw frame (the wheels are then silent) or a
    // wheel frame (a pose from it, the gyro silent).
    assert_ne!(
        after.flags & (pose_flags::WHEEL_SILENT | pose_flags::GYRO_SILENT),
        0,
        "the silence is flagged"
    );
    assert!(
        gyro_gap_flagged,
        "GYRO_GAP held for the second after the gap"
    );
    let recovery_s = recovery_s.expect("the silent flags clear");
    assert!(
        recovery_s < 1.0,
        "silent flags clear with the next wheel frame"
    );
    assert!(
        st.gyro.deadlines_missed >= 1,
        "the gyro's missed deadline is counted"
    );
    // Not asserted: gpsdrd counts a wheel deadline only when a pose sees the wheels
    // silent, so a gap ended by a wheel frame (which comes first half the time) is
    // not counted (daemon/src/feeder.rs, silent_flags); the figure is printed.
}

/// Fault 3: a gyro spike, three yaw-rate frames at the signal's top (124.6 deg/s). The
/// Toyota frames have no counter or checksum, so gpsdr-can publishes them; the core's
/// spike gate (a step of more than 50 deg/s from the previous sample) drops each and
/// counts it, and the pose for a dropped sample repeats the previous one's time.
#[test]
fn vcan_fault_gyro_spike_is_published_then_dropped_and_counted_by_the_core() {
    let name = "vcan_fault_gyro_spike_is_published_then_dropped_and_counted_by_the_core";
    let Some(tx) = vcan_or_skip(name, "vcan0") else {
        return;
    };
    let mut frames = rav4_frames(30.0, 36.0);
    let spike_at = 3.0;
    let k0 = frames
        .iter()
        .position(|f| f.id == YAW && f.t_s >= spike_at)
        .unwrap();
    let mut spiked = Vec::new();
    for fr in frames[k0..].iter_mut().filter(|f| f.id == YAW).take(3) {
        let before =
            (((u32::from(fr.data[0]) & 3) << 8) | u32::from(fr.data[1])) as f64 * 0.244 - 125.0;
        fr.data[0] |= 3;
        fr.data[1] = 0xFF;
        spiked.push((fr.t_s, before));
    }
    let top = 1023.0 * 0.244 - 125.0;
    let n_yaw = frames.iter().filter(|f| f.id == YAW).count() as u64;
    let (run, written) = run_with_daemon(&tx, name, "gyrospike", &toyota(), TOYOTA_CORE, &frames);
    let (e, d, poses) = run.parts();
    let over_100 = poses.iter().filter(|p| p.yaw_rate_ccw_dps > 100.0).count();
    // A dropped sample's pose is the state at the previous sample: the same time.
    let repeats: Vec<usize> = (1..poses.len())
        .filter(|&k| poses[k].header.t_valid_ns == poses[k - 1].header.t_valid_ns)
        .collect();
    // Heading across the spike against the rate just before it (the car's own turn over
    // the same interval is well under a degree at the RAV4's rates).
    let (heading_step_deg, span_s) = match (repeats.first(), repeats.last()) {
        (Some(&a), Some(&b)) if a >= 1 && b + 1 < poses.len() => {
            let (p0, p1) = (&poses[a - 1], &poses[b + 1]);
            let dt = (p1.header.t_valid_ns - p0.header.t_valid_ns) as f64 * 1e-9;
            let turn = -p0.yaw_rate_ccw_dps * dt;
            let dh = (p1.heading_deg - p0.heading_deg + 540.0).rem_euclid(360.0) - 180.0;
            ((dh - turn).abs(), dt)
        }
        _ => (f64::NAN, f64::NAN),
    };
    eprintln!(
        "FIGURES {name}: 3 yaw frames at {top:.1} deg/s (they were {:?}); gpsdr-can: gyro {} \
         dropped {}; gpsdrd: poses {} of {n_yaw} yaw frames, gyro_spikes {}, {over_100} poses \
         over 100 deg/s, poses repeating the previous time at {repeats:?}; heading across the \
         spike {heading_step_deg:.3} deg off the rate before it (over {span_s:.3} s); longest \
         pose gap {:.3} s",
        spiked
            .iter()
            .map(|s| format!("{:.2}", s.1))
            .collect::<Vec<_>>(),
        f(e, "gyro"),
        f(e, "dropped_frames"),
        f(d, "poses"),
        f(d, "gyro_spikes"),
        longest_pose_gap_s(poses),
    );
    assert_eq!(f(e, "frames"), written, "{e}");
    assert_eq!(f(e, "gyro"), n_yaw, "{e}");
    assert_eq!(
        f(e, "dropped_frames"),
        0,
        "no counter or checksum to catch it on the bus: {e}"
    );
    assert_eq!(
        gyro_poses(poses),
        n_yaw,
        "one pose per yaw frame, spike included: {d}"
    );
    assert_eq!(f(d, "gyro_spikes"), 3, "the core counted each spike: {d}");
    assert_eq!(over_100, 0, "no pose carries the spike's rate");
    assert_eq!(repeats.len(), 3, "three dropped samples: {repeats:?}");
    assert!(repeats.windows(2).all(|w| w[1] == w[0] + 1), "consecutive");
    assert!(
        heading_step_deg < 0.5,
        "the spike leaves the heading alone: {heading_step_deg:.3} deg (undropped, 3 x 130 deg/s x 12 ms is over 4 deg)"
    );
    assert!(
        longest_pose_gap_s(poses) < 0.5,
        "the pose stream never stops"
    );
}

/// Fault 2a: a stuck value on a bus without alive counters (Toyota): the wheel speeds
/// and the yaw rate frozen at one frame's bytes for 2 s while the car moves. Nothing on
/// the bus tells a frozen value from a steady one: gpsdr-can publishes every frame and
/// gpsdrd fuses them (no flag exists for it); the test pins that and prints the error.
#[test]
fn vcan_fault_frozen_toyota_signals_are_not_detectable_and_do_not_stop_the_pose() {
    let name = "vcan_fault_frozen_toyota_signals_are_not_detectable_and_do_not_stop_the_pose";
    let Some(tx) = vcan_or_skip(name, "vcan0") else {
        return;
    };
    let mut frames = rav4_frames(0.0, 6.0);
    let (t0, t1) = (2.0, 4.0);
    let mut frozen: [Option<Vec<u8>>; 2] = [None, None];
    let mut true_dist_m = 0.0;
    let mut frozen_dist_m = 0.0;
    let mut true_yaw_int = 0.0;
    let mut frozen_yaw_int = 0.0;
    let speed = |d: &[u8]| {
        // Rear axle, WHEEL_SPEED_RR 38|15@0+ and _RL 54|15@0+ (0.01,-67.67) km/h.
        let w = |b: usize| {
            ((u32::from(d[b]) & 0x7F) << 8 | u32::from(*d.get(b + 1).unwrap_or(&0))) as f64
        };
        ((w(4) + w(6)) / 2.0 * 0.01 - 67.67) / 3.6
    };
    let yaw = |d: &[u8]| (((u32::from(d[0]) & 3) << 8) | u32::from(d[1])) as f64 * 0.244 - 125.0;
    for fr in frames.iter_mut() {
        if !(t0..t1).contains(&fr.t_s) || fr.data.len() < 8 {
            continue;
        }
        let slot = match fr.id {
            WHEELS => 0,
            YAW => 1,
            _ => continue,
        };
        let held = frozen[slot].get_or_insert_with(|| fr.data.clone()).clone();
        // 0x0AA at ~83 Hz, 0x024 at ~83 Hz: 12 ms a frame.
        if slot == 0 {
            true_dist_m += speed(&fr.data) * 0.012;
            frozen_dist_m += speed(&held) * 0.012;
        } else {
            true_yaw_int += yaw(&fr.data) * 0.012;
            frozen_yaw_int += yaw(&held) * 0.012;
        }
        fr.data = held;
    }
    let n_yaw = frames.iter().filter(|f| f.id == YAW).count() as u64;
    let n_wheel = frames.iter().filter(|f| f.id == WHEELS).count() as u64;
    let (run, written) =
        run_with_daemon(&tx, name, "frozentoyota", &toyota(), TOYOTA_CORE, &frames);
    let (e, d, poses) = run.parts();
    let flags_any = poses.iter().fold(0, |a, p| a | p.flags);
    eprintln!(
        "FIGURES {name}: wheel speeds and yaw rate frozen over [{t0}, {t1}) s; gpsdr-can: gyro {} \
         wheel {} stale {} dropped {}; gpsdrd: poses {} ({} from yaw frames, of {n_yaw}), longest pose gap {:.3} s, flags \
         seen {flags_any:#x}; error the freeze puts in: distance {:+.2} m ({true_dist_m:.1} m driven), \
         heading {:+.2} deg",
        f(e, "gyro"),
        f(e, "wheel"),
        f(e, "stale"),
        f(e, "dropped_frames"),
        f(d, "poses"),
        gyro_poses(poses),
        longest_pose_gap_s(poses),
        frozen_dist_m - true_dist_m,
        frozen_yaw_int - true_yaw_int,
    );
    assert_eq!(f(e, "frames"), written, "{e}");
    assert_eq!((f(e, "gyro"), f(e, "wheel")), (n_yaw, n_wheel), "{e}");
    assert_eq!(
        f(e, "stale") + f(e, "dropped_frames"),
        0,
        "no counter to see it: {e}"
    );
    assert_eq!(gyro_poses(poses), n_yaw, "{d}");
    assert!(
        longest_pose_gap_s(poses) < 0.5,
        "the pose stream never stops"
    );
    // No flag says "frozen" (none exists); silent flags here could only come from a VM
    // stall of the writer, so they are printed, not asserted.
    // The poses over the freeze carry the frozen rate (give or take the bias estimate).
    // A GYRO_SILENT pose (made from a wheel frame while a VM stall held the yaw frames
    // back) reports no rate (0), so it is left out: it measures the stall, not the freeze.
    let held_yaw = yaw(frozen[1].as_ref().unwrap());
    let t_first = poses[0].header.t_valid_ns;
    let in_freeze: Vec<&PoseV1> = poses
        .iter()
        .filter(|p| {
            let t = (p.header.t_valid_ns - t_first) as f64 * 1e-9;
            (t0 + 0.3..t1 - 0.3).contains(&t) && p.flags & pose_flags::GYRO_SILENT == 0
        })
        .collect();
    let spread = in_freeze
        .iter()
        .map(|p| p.yaw_rate_ccw_dps)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    eprintln!(
        "FIGURES {name}: {} poses inside the freeze, yaw rate {:.3} to {:.3} deg/s (frozen raw {held_yaw:.3})",
        in_freeze.len(),
        spread.0,
        spread.1
    );
    assert!(in_freeze.len() > 50);
    assert!(spread.1 - spread.0 < 0.3, "a constant rate while frozen");
}

/// Fault 2b: a stuck yaw-rate frame on a bus with alive counters (Hyundai ESP12): the
/// same bytes, counter included, repeated for 1 s. gpsdr-can counts the repeats as stale
/// and stuck and drops them, so the gyro falls silent; gpsdrd keeps posing from the
/// wheel frames (GYRO_SILENT), and the gyro poses resume with the next fresh frame.
#[test]
fn vcan_fault_stuck_alive_counter_drops_the_gyro_and_the_pose_goes_on() {
    let name = "vcan_fault_stuck_alive_counter_drops_the_gyro_and_the_pose_goes_on";
    let Some(tx) = vcan_or_skip(name, "vcan0") else {
        return;
    };
    let mut frames = hyundai_frames(5.0, |k| 17 + PULSES_PER_FRAME * k);
    let (t0, t1) = (2.0, 3.0);
    let mut held: Option<Vec<u8>> = None;
    let mut n_frozen = 0u64;
    for fr in frames
        .iter_mut()
        .filter(|f| f.id == ESP12 && (t0..t1).contains(&f.t_s))
    {
        fr.data = held.get_or_insert_with(|| fr.data.clone()).clone();
        n_frozen += 1;
    }
    let n_yaw = frames.iter().filter(|f| f.id == ESP12).count() as u64;
    let n_wheel = frames.iter().filter(|f| f.id == WHL_PUL11).count() as u64;
    let core = format!("metres_per_pulse = {METRES_PER_PULSE}");
    let (run, written) = run_with_daemon(&tx, name, "stuckcounter", &hyundai(), &core, &frames);
    let (e, d, poses) = run.parts();
    let silent: Vec<&PoseV1> = poses
        .iter()
        .filter(|p| p.flags & pose_flags::GYRO_SILENT != 0)
        .collect();
    let first_back = poses
        .iter()
        .skip_while(|p| p.flags & pose_flags::GYRO_SILENT == 0)
        .find(|p| p.flags & pose_flags::GYRO_SILENT == 0);
    let recovery_s = match (silent.last(), first_back) {
        (Some(a), Some(b)) => Some((b.header.t_valid_ns - a.header.t_valid_ns) as f64 * 1e-9),
        _ => None,
    };
    let st = run.seen.status.expect("a status");
    eprintln!(
        "FIGURES {name}: ESP12 frozen (counter included) for [{t0}, {t1}) s: {n_frozen} frames; \
         gpsdr-can: stale {} stuck {} dropped {} gyro {} of {n_yaw} wheel {} of {n_wheel}; gpsdrd: \
         poses {} ({} GYRO_SILENT, from the wheel frames), longest pose gap {:.3} s, gyro pose again \
         {recovery_s:?} s after the last silent one, gyro deadlines missed {}",
        f(e, "stale"),
        f(e, "stuck"),
        f(e, "dropped_frames"),
        f(e, "gyro"),
        f(e, "wheel"),
        f(d, "poses"),
        silent.len(),
        longest_pose_gap_s(poses),
        st.gyro.deadlines_missed,
    );
    assert_eq!(f(e, "frames"), written, "{e}");
    assert_eq!(
        f(e, "stale"),
        n_frozen - 1,
        "every repeat after the first: {e}"
    );
    assert_eq!(f(e, "stuck"), n_frozen - 2, "third and later in a row: {e}");
    assert_eq!(f(e, "dropped_frames"), n_frozen - 1, "{e}");
    assert_eq!(f(e, "gyro"), n_yaw - (n_frozen - 1), "{e}");
    assert_eq!(f(e, "wheel"), n_wheel, "{e}");
    assert_eq!(
        gyro_poses(poses),
        f(e, "gyro"),
        "one pose per yaw frame used"
    );
    // Wheel frames every 20 ms for ~0.9 s of silence past the gyro's 100 ms deadline.
    assert!(
        (30..=60).contains(&silent.len()),
        "poses from the wheels while the gyro is stuck: {}",
        silent.len()
    );
    assert!(
        longest_pose_gap_s(poses) < 0.5,
        "the pose stream never stops"
    );
    assert!(recovery_s.expect("the gyro poses resume") < 0.5);
    assert!(st.gyro.deadlines_missed >= 1);
}

/// Fault 4: wheel pulse counters wrapping (8 bits, every 1.7 s) and reset to 0 twice
/// (an ECU reset), once from 125 and once from 20; a few WHL_PUL11 frames are also 8
/// bytes long (6 in the DBC: a frame longer than the DBC). gpsdrd unwraps the wraps
/// without losing a pulse and drops each reset's interval; the distance never goes back.
#[test]
fn vcan_fault_pulse_counter_wraps_and_resets_lose_at_most_a_frame_each() {
    let name = "vcan_fault_pulse_counter_wraps_and_resets_lose_at_most_a_frame_each";
    let Some(tx) = vcan_or_skip(name, "vcan0") else {
        return;
    };
    // Counter of wheel frame k: 3 a frame from 11, back to 0 at frame r1 = 38 (from
    // 122), counting on from there, and back to 0 again at the first frame r2 at least
    // 2 s later where the counter had reached 15 to 21 since its last wrap.
    let start = 11u64;
    let r1 = 38u64;
    let r2 = (r1 + 100..)
        .find(|&k| (15..=21).contains(&((PULSES_PER_FRAME * (k - 1 - r1)) % 256)))
        .unwrap();
    let counter = move |k: u64| {
        if k < r1 {
            start + PULSES_PER_FRAME * k
        } else if k < r2 {
            PULSES_PER_FRAME * (k - r1)
        } else {
            PULSES_PER_FRAME * (k - r2)
        }
    };
    let before_r1 = counter(r1 - 1) % 256;
    let before_r2 = counter(r2 - 1) % 256;
    let mut frames = hyundai_frames(7.0, counter);
    let mut longer = 0;
    for fr in frames
        .iter_mut()
        .filter(|f| f.id == WHL_PUL11)
        .skip(120)
        .take(5)
    {
        fr.data.extend_from_slice(&[0xAA, 0x55]);
        longer += 1;
    }
    let n_wheel = frames.iter().filter(|f| f.id == WHL_PUL11).count() as u64;
    let n_yaw = frames.iter().filter(|f| f.id == ESP12).count() as u64;
    let wraps = (0..n_wheel)
        .filter(|&k| k > 0 && k != r1 && k != r2 && counter(k) % 256 < counter(k - 1) % 256)
        .count();
    let core = format!("metres_per_pulse = {METRES_PER_PULSE}");
    let (run, written) = run_with_daemon(&tx, name, "pulsewrap", &hyundai(), &core, &frames);
    let (e, d, poses) = run.parts();
    let st = run.seen.status.expect("a status");
    // A VM stall of the writer can leave an interval between two wheel frames so long
    // that 8-bit counters could have wrapped unseen (2,000 pulses/s at most: 128 ms); the
    // tracker then declares a gap, as it must, and that interval's pulses are lost too.
    let w = &run.seen.wheel;
    assert_eq!(
        w.len() as u64,
        n_wheel,
        "the subscriber saw every wheel sample"
    );
    let dts_s: Vec<f64> = w
        .windows(2)
        .map(|p| (p[1].header.t_valid_ns - p[0].header.t_valid_ns) as f64 * 1e-9)
        .collect();
    let stall_gaps = dts_s
        .iter()
        .filter(|&&dt| DEFAULT_MAX_PULSES_PER_S * dt >= 256.0)
        .count() as u64;
    // And the frames written in a rush after the stall come stamped a few µs apart: 3
    // pulses in under 0.5 ms is more than 2,000 pulses/s (+2) allow, a "reset" to the
    // tracker, and in under 0.6 ms over 100 m/s (at 0.02 m a pulse), which the core
    // drops. Those pulses are lost too (a USB adapter that batches frames would do it).
    let bunched = dts_s
        .iter()
        .filter(|&&dt| dt * 100.0 < PULSES_PER_FRAME as f64 * METRES_PER_PULSE)
        .count() as u64;
    let shortest_ms = dts_s.iter().fold(f64::INFINITY, |a, &b| a.min(b)) * 1e3;
    // Truth: 3 pulses every interval but the two reset intervals (their pulses are
    // unknown to anyone), the stall gaps and the bunched ones, to the last wheel frame.
    let true_m = (n_wheel - 1 - 2 - stall_gaps - bunched) as f64
        * PULSES_PER_FRAME as f64
        * METRES_PER_PULSE;
    let end_m = poses.last().unwrap().distance_m;
    let back_steps = poses
        .windows(2)
        .filter(|w| w[1].distance_m < w[0].distance_m)
        .count();
    let min_step = poses
        .windows(2)
        .map(|w| w[1].distance_m - w[0].distance_m)
        .fold(f64::INFINITY, f64::min);
    let reversing = poses
        .iter()
        .filter(|p| p.flags & pose_flags::REVERSING != 0)
        .count();
    eprintln!(
        "FIGURES {name}: {n_wheel} WHL_PUL11 frames ({longer} of 8 bytes), {wraps} wraps, resets at frame \
         {r1} (from {before_r1}) and {r2} (from {before_r2}); gpsdr-can: wheel {} zero_padded {}; \
         intervals over 128 ms (VM stalls) {stall_gaps}, under 0.6 ms (bunched after a stall) \
         {bunched}, shortest {shortest_ms:.3} ms; gpsdrd: poses {} ({} from yaw frames, of \
         {n_yaw}), wheel samples skipped {} (first frame + resets + stall gaps + bunched), distance at the end {end_m:.3} m, truth without the lost intervals {true_m:.3} m ({:+.3} m, {:+.1} \
         pulses), distance going back {back_steps} times (smallest step {min_step:.4} m), REVERSING \
         poses {reversing}",
        f(e, "wheel"),
        f(e, "zero_padded"),
        f(d, "poses"),
        gyro_poses(poses),
        st.wheel.skipped_invalid,
        end_m - true_m,
        (end_m - true_m) / METRES_PER_PULSE,
    );
    assert_eq!(f(e, "frames"), written, "{e}");
    assert_eq!(f(e, "wheel"), n_wheel, "longer frames decoded too: {e}");
    assert_eq!(f(e, "zero_padded"), 0, "{e}");
    assert_eq!(gyro_poses(poses), n_yaw, "{d}");
    assert!(wraps >= 3);
    assert!(
        (3 + stall_gaps..=3 + stall_gaps + bunched).contains(&st.wheel.skipped_invalid),
        "the first frame, the two resets, the stall gaps and the bunched: {}",
        st.wheel.skipped_invalid
    );
    assert_eq!(back_steps, 0, "the distance never goes back");
    assert_eq!(reversing, 0, "a reset is not a reversal");
    // The last pose may come before the last wheel frame or two.
    assert!(
        (end_m - true_m).abs() <= 2.0 * PULSES_PER_FRAME as f64 * METRES_PER_PULSE + 1e-9,
        "every wrap unwrapped, each reset costs its interval only: {end_m} vs {true_m}"
    );
}
