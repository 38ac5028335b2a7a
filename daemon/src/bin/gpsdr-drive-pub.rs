//! `gpsdr-drive-pub`: a drive folder's samples on the bus, as a sensor process would
//! publish them (`gpsdr_daemon::drive_messages`), for the multi-process tests and the
//! live demo. One process per sensor (`--sensor can` or `--sensor gps`).
//!
//! Messages are numbered across the process's services (one sequence, as the daemon's
//! merger expects) and paced by the daemon's poses, on the data clock: CAN keeps at most
//! `--window` messages ahead of the last pose, GPS at most `--fixes-ahead` fixes ahead
//! of it, so no queue overflows and the result does not depend on scheduling.
//! `--speed X` also holds the publishing to X times real time.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::Context;
use clap::{Parser, ValueEnum};
use gpsdr_daemon::drive_messages::DriveMessages;
use gpsdr_daemon::merge::Input;
use gpsdr_decode::drive_folder::{DriveConfig, DriveFolder};
use gpsdr_ipc_types::clock::monotonic_now;
use gpsdr_ipc_types::services::{CAN_GYRO, CAN_WHEEL, FUSION_POSE, GPS_FIX};
use gpsdr_ipc_types::{Bus, BusConfig, PoseV1, TopicSubscriber};

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Sensor {
    Can,
    Gps,
}

#[derive(Parser, Debug)]
#[command(name = "gpsdr-drive-pub")]
struct Args {
    /// Which sensor process to be.
    #[arg(long, value_enum)]
    sensor: Sensor,
    /// The drive folder.
    dir: PathBuf,
    /// CAN: most messages published ahead of the daemon's last pose.
    #[arg(long, default_value_t = 32)]
    window: u64,
    /// GPS: most fixes published ahead of the daemon's last pose.
    #[arg(long, default_value_t = 4)]
    fixes_ahead: usize,
    /// Times real time (0: as fast as the daemon takes them).
    #[arg(long, default_value_t = 0.0)]
    speed: f64,
    /// Give up pacing after this long without a pose, seconds.
    #[arg(long, default_value_t = 5.0)]
    pose_timeout_s: f64,
    #[arg(long)]
    iox2_prefix: Option<String>,
    #[arg(long)]
    iox2_root: Option<String>,
}

struct Pacer {
    poses: TopicSubscriber<PoseV1>,
    last: Option<PoseV1>,
    timeout: Duration,
    paced: bool,
}

impl Pacer {
    /// Waits until `ok(last pose)`; false if SIGTERM/SIGINT came.
    fn until(&mut self, bus: &Bus, ok: impl Fn(&PoseV1) -> bool) -> anyhow::Result<bool> {
        let mut since = Instant::now();
        loop {
            while let Some(p) = self.poses.receive()? {
                self.last = Some(p);
                since = Instant::now();
            }
            if !self.paced || self.last.as_ref().is_some_and(&ok) {
                return Ok(true);
            }
            if since.elapsed() > self.timeout {
                eprintln!(
                    "gpsdr-drive-pub: no pose for {:?}: no longer paced",
                    self.timeout
                );
                self.paced = false;
                return Ok(true);
            }
            let _ = self.poses.take_events();
            // Woken by the next pose (or after 10 ms to re-check).
            let _ = self
                .poses
                .listener()
                .timed_wait(|_| {}, Duration::from_millis(10));
            if bus.node().wait(Duration::ZERO).is_err() {
                return Ok(false);
            }
        }
    }
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let mut bus_cfg = BusConfig::from_env();
    bus_cfg.prefix = args.iox2_prefix.clone().or(bus_cfg.prefix);
    bus_cfg.root = args.iox2_root.clone().or(bus_cfg.root);
    let name = match args.sensor {
        Sensor::Can => "gpsdr-drive-pub-can",
        Sensor::Gps => "gpsdr-drive-pub-gps",
    };
    let bus = Bus::open(name, &bus_cfg).context("opening the bus")?;
    let folder = DriveFolder::open(&args.dir).with_context(|| format!("{}", args.dir.display()))?;
    let mut gyro = bus.publisher(CAN_GYRO)?;
    let mut wheel = bus.publisher(CAN_WHEEL)?;
    let mut gps = bus.publisher(GPS_FIX)?;
    let mut pacer = Pacer {
        poses: bus.subscriber(FUSION_POSE)?,
        last: None,
        timeout: Duration::from_secs_f64(args.pose_timeout_s),
        paced: true,
    };
    // Nobody would get what is published before the daemon subscribes (no history).
    let subscribed = || match args.sensor {
        Sensor::Can => gyro.subscriber_count() > 0 && wheel.subscriber_count() > 0,
        Sensor::Gps => gps.subscriber_count() > 0,
    };
    while !subscribed() {
        if bus.node().wait(Duration::from_millis(10)).is_err() {
            return Ok(());
        }
    }
    let mut conv = DriveMessages::default();
    let mut seq: u64 = 0;
    let mut fix_keys: Vec<i64> = Vec::new();
    let start = Instant::now();
    let mut t0: Option<i64> = None;
    let mut announced = false;
    let mut last_gyro_seq: Option<u64> = None;
    for input in folder.inputs(DriveConfig::default())? {
        let Some(msg) = conv.push(&input?) else {
            continue;
        };
        let t = msg.header().t_receive_ns;
        let mine = matches!(
            (args.sensor, &msg),
            (Sensor::Can, Input::Gyro(_) | Input::Wheel(_)) | (Sensor::Gps, Input::Gps(_))
        );
        if !mine {
            continue;
        }
        if args.speed > 0.0 {
            let origin = *t0.get_or_insert(t);
            let due = Duration::from_secs_f64(((t - origin) as f64 * 1e-9 / args.speed).max(0.0));
            let left = due.saturating_sub(start.elapsed());
            if !left.is_zero() && bus.node().wait(left).is_err() {
                return Ok(());
            }
        }
        let ok = match args.sensor {
            Sensor::Can => {
                let window = args.window;
                seq < window || pacer.until(&bus, |p| seq <= p.gyro_seq + window)?
            }
            Sensor::Gps => {
                let n = fix_keys.len();
                let k = args.fixes_ahead;
                n < k || pacer.until(&bus, |p| p.header.t_receive_ns >= fix_keys[n - k])?
            }
        };
        if !ok {
            return Ok(());
        }
        let now = monotonic_now().as_ns();
        match msg {
            Input::Gyro(mut m) => {
                last_gyro_seq = Some(seq);
                m.header.seq = seq;
                m.header.t_publish_ns = now;
                gyro.publish_as_is(m)?;
            }
            Input::Wheel(mut m) => {
                m.header.seq = seq;
                m.header.t_publish_ns = now;
                wheel.publish_as_is(m)?;
            }
            Input::Gps(mut m) => {
                m.header.seq = seq;
                m.header.t_publish_ns = now;
                gps.publish_as_is(m)?;
                if std::env::var_os("GPSDR_DRIVE_PUB_TRACE").is_some() {
                    eprintln!(
                        "fix {} key {t} last pose {:?}",
                        fix_keys.len(),
                        pacer.last.map(|p| p.header.t_receive_ns)
                    );
                }
                fix_keys.push(t);
                if !announced && fix_keys.len() >= args.fixes_ahead {
                    println!("ready");
                    announced = true;
                }
            }
        }
        seq += 1;
    }
    if !announced {
        println!("ready");
    }
    // Stay until the daemon has used everything (or stops answering), then leave.
    let last = fix_keys.last().copied();
    match args.sensor {
        Sensor::Can => pacer.until(&bus, |p| last_gyro_seq.is_none_or(|s| p.gyro_seq >= s))?,
        Sensor::Gps => pacer.until(&bus, |p| last.is_none_or(|t| p.header.t_receive_ns >= t))?,
    };
    eprintln!(
        "gpsdr-drive-pub: {:?} published {seq} messages: {:?}",
        args.sensor, conv.counts
    );
    Ok(())
}
