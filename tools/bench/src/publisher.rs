//! The benchmark's sensor publisher: a drive folder's gyro, wheel and GPS messages (the
//! bus messages gpsdr-can and gpsdr-gps would publish of it, `gpsdr_messages::drive`), sent on
//! their own schedule: the first `prime_s` of the drive at `prime_speed` times real time
//! (the car's start, so the measurement sees a moving car), then real time, each message
//! on an absolute deadline (100 Hz gyro). Over iceoryx2 (gpsdr's services, the table's
//! settings) or over a Unix socket (the same bytes).
//!
//! Records, per gyro sample in the window: (deadline, publish time, seq, time the send
//! and notify calls returned).

use std::io::Write;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Context, Result, bail};
use gpsdr_daemon::merge::Input;
use gpsdr_decode::drive_folder::{DriveConfig, DriveFolder};
use gpsdr_ipc_types::services::{CAN_GYRO, CAN_WHEEL, GPS_FIX};
use gpsdr_ipc_types::zerocopy::IntoBytes;
use gpsdr_ipc_types::{GpsFixV1, GyroSampleV1, WheelSampleV1};
use gpsdr_messages::drive::DriveMessages;

use crate::clock::{mono_ns, s_to_ns, sleep_until};
use crate::iox;
use crate::records;
use crate::uds;

pub struct PubOptions {
    pub drive: PathBuf,
    pub prime_s: f64,
    pub prime_speed: f64,
    pub warmup_s: f64,
    pub duration_s: f64,
    pub tail_s: f64,
    pub out: PathBuf,
}

pub struct IoxSink {
    _node: iceoryx2::prelude::Node<iceoryx2::prelude::ipc::Service>,
    gyro: iox::Out<GyroSampleV1>,
    wheel: iox::Out<WheelSampleV1>,
    gps: iox::Out<GpsFixV1>,
}

pub enum Sink {
    Iox(Box<IoxSink>),
    Uds(std::os::fd::OwnedFd),
}

impl Sink {
    pub fn iox(prefix: &str, root: &str) -> Result<Sink> {
        let node = iox::node("bench-publisher", prefix, root)?;
        let gyro = iox::Out::open(&node, &CAN_GYRO.spec)?;
        let wheel = iox::Out::open(&node, &CAN_WHEEL.spec)?;
        let gps = iox::Out::open(&node, &GPS_FIX.spec)?;
        // Nobody gets what is sent before the middle process has subscribed (no history).
        let t0 = std::time::Instant::now();
        while !(gyro.has_reader() && wheel.has_reader() && gps.has_reader()) {
            if t0.elapsed() > Duration::from_secs(20) {
                bail!("nobody subscribed to the sensor services within 20 s");
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        Ok(Sink::Iox(Box::new(IoxSink {
            _node: node,
            gyro,
            wheel,
            gps,
        })))
    }

    pub fn uds(path: &std::path::Path) -> Result<Sink> {
        let fd = uds::connect(path, Duration::from_secs(20))
            .with_context(|| format!("connecting to {}", path.display()))?;
        uds::send(&fd, b"P")?;
        Ok(Sink::Uds(fd))
    }

    fn send(&self, m: &Input) -> Result<()> {
        match (self, m) {
            (Sink::Iox(s), Input::Gyro(g)) => s.gyro.send(*g),
            (Sink::Iox(s), Input::Wheel(w)) => s.wheel.send(*w),
            (Sink::Iox(s), Input::Gps(f)) => s.gps.send(*f),
            (Sink::Uds(fd), Input::Gyro(g)) => Ok(uds::send(fd, g.as_bytes())?),
            (Sink::Uds(fd), Input::Wheel(w)) => Ok(uds::send(fd, w.as_bytes())?),
            (Sink::Uds(fd), Input::Gps(f)) => Ok(uds::send(fd, f.as_bytes())?),
        }
    }
}

/// Publishes until the window plus the tail has passed; prints `window T_A T_B` (the
/// measurement window, CLOCK_MONOTONIC ns) first and `done gyro=.. wheel=.. gps=..` last.
pub fn run(sink: Sink, o: &PubOptions) -> Result<()> {
    let folder = DriveFolder::open(&o.drive).with_context(|| format!("{}", o.drive.display()))?;
    let prime_ns = s_to_ns(o.prime_s);
    let t_start = mono_ns() + 50_000_000;
    let t_real = t_start + (prime_ns as f64 / o.prime_speed) as i64;
    let t_a = t_real + s_to_ns(o.warmup_s);
    let t_b = t_a + s_to_ns(o.duration_s);
    let t_end = t_b + s_to_ns(o.tail_s);
    let mut log = Vec::with_capacity(((o.duration_s + 1.0) * 110.0) as usize);
    println!("window {t_a} {t_b}");
    std::io::stdout().flush()?;

    let (mut can_seq, mut gps_seq) = (0u64, 0u64);
    let (mut n_gyro, mut n_wheel, mut n_gps) = (0u64, 0u64, 0u64);
    let mut t0: Option<i64> = None;
    let mut ended = true;
    for m in DriveMessages::open(&folder, DriveConfig::default())? {
        let mut msg = Input::from(m.context("reading the drive")?);
        let t = msg.header().t_receive_ns;
        let d = t - *t0.get_or_insert(t);
        let due = if d < prime_ns {
            t_start + (d as f64 / o.prime_speed) as i64
        } else {
            t_real + (d - prime_ns)
        };
        if due >= t_end {
            ended = false;
            break;
        }
        sleep_until(due);
        let (seq, is_gyro) = match &mut msg {
            Input::Gyro(_) => (&mut can_seq, true),
            Input::Wheel(_) => (&mut can_seq, false),
            Input::Gps(_) => (&mut gps_seq, false),
        };
        let now = mono_ns();
        let h = match &mut msg {
            Input::Gyro(m) => &mut m.header,
            Input::Wheel(m) => &mut m.header,
            Input::Gps(m) => &mut m.header,
        };
        h.seq = *seq;
        h.t_publish_ns = now;
        let this_seq = *seq;
        *seq += 1;
        sink.send(&msg)?;
        let sent = mono_ns();
        match msg {
            Input::Gyro(_) => n_gyro += 1,
            Input::Wheel(_) => n_wheel += 1,
            Input::Gps(_) => n_gps += 1,
        }
        if is_gyro && (t_a..t_b).contains(&due) {
            log.push([due, now, this_seq as i64, sent]);
        }
    }
    if ended && mono_ns() < t_b {
        bail!(
            "the drive {} ended before the window did: use a longer drive or a shorter --duration-s",
            o.drive.display()
        );
    }
    records::write(&o.out, &log)?;
    // Let the last messages reach the readers before the ports close.
    std::thread::sleep(Duration::from_millis(200));
    drop(sink);
    println!("done gyro={n_gyro} wheel={n_wheel} gps={n_gps}");
    Ok(())
}
