//! `gpsdrd`: the fusion daemon. See the crate docs and docs/ARCHITECTURE.md.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::Context;
use clap::Parser;
use gpsdr_daemon::calibration::{self, CalibrationFile, CalibrationLoadError};
use gpsdr_daemon::config::Config;
use gpsdr_daemon::feeder::{Feeder, nav_config};
use gpsdr_daemon::merge::{Input, Merger};
use gpsdr_daemon::record::{Recorder, RecordingMeta};
use gpsdr_fusion::Navigator;
use gpsdr_fusion::startup::Calibration;
use gpsdr_ipc_types::header::source;
use gpsdr_ipc_types::iceoryx2::prelude::*;
use gpsdr_ipc_types::iceoryx2::waitset::WaitSetRunResult;
use gpsdr_ipc_types::notify::Notifier;
use gpsdr_ipc_types::process::{ProcessArgs, init_logging};
use gpsdr_ipc_types::services::{self, CAN_GYRO, CAN_WHEEL, FUSION_POSE, FUSION_STATUS, GPS_FIX};
use gpsdr_ipc_types::{Bus, Message, TopicSubscriber};
use tracing::{info, warn};

/// gpsdr's fusion daemon: sensor samples from the bus, poses and status to it.
#[derive(Parser, Debug)]
#[command(name = "gpsdrd", version)]
struct Args {
    #[command(flatten)]
    process: ProcessArgs,
    /// Record the exact input sequence fed to the core into DIR (recording.toml,
    /// inputs.bin, warm-start.toml); `gpsdr replay DIR` gives these poses again, bit for
    /// bit. About 1 MB a minute. Turns a field problem into a test.
    #[arg(long, value_name = "DIR")]
    record: Option<PathBuf>,
}

fn load_config(path: Option<&Path>) -> anyhow::Result<Config> {
    match path {
        Some(p) => {
            let text = gpsdr_decode::trusted_file::read_to_string(
                p,
                gpsdr_decode::trusted_file::MAX_CONFIG_BYTES,
            )?;
            let base = p.parent().unwrap_or(Path::new("."));
            Config::from_toml(&text, base).with_context(|| format!("{}", p.display()))
        }
        None => Ok(Config::from_toml("", Path::new("/etc/gpsdr"))?),
    }
}

/// The mapping's pulse modulus and the hash the calibration file is checked against.
fn mapping_facts(path: &Path) -> anyhow::Result<(Option<u64>, String)> {
    let mapping = gpsdr_decode::drive_folder::load_mapping(path)
        .with_context(|| format!("loading the mapping {}", path.display()))?;
    let text = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    let cfg: gpsdr_decode::can_mapping::MappingConfig =
        toml::from_str(&String::from_utf8_lossy(&text))?;
    let dbc_path = path.parent().unwrap_or(Path::new(".")).join(&cfg.dbc);
    let dbc =
        std::fs::read(&dbc_path).with_context(|| format!("reading {}", dbc_path.display()))?;
    Ok((
        mapping.pulse_modulus,
        calibration::mapping_hash(&[&text, &dbc]),
    ))
}

/// Saves the calibration. The test hook `GPSDR_TEST_PAUSE_BEFORE_CALIBRATION_RENAME_MS=N`
/// pauses N ms between the temp file's fsync and the rename (saying so on stderr), so
/// the fault tests can SIGKILL the daemon in that window.
fn save_calibration(
    path: &Path,
    f: &CalibrationFile,
) -> Result<(), calibration::CalibrationSaveError> {
    let pause = std::env::var("GPSDR_TEST_PAUSE_BEFORE_CALIBRATION_RENAME_MS")
        .ok()
        .and_then(|v| v.parse::<u64>().ok());
    calibration::save_with_hook(path, f, || {
        if let Some(ms) = pause {
            eprintln!(
                "gpsdrd: test hook: between fsync and rename of {}",
                path.display()
            );
            std::thread::sleep(Duration::from_millis(ms));
        }
    })
}

fn ns(d: Duration) -> i64 {
    i64::try_from(d.as_nanos()).unwrap_or(i64::MAX)
}

/// Drains every subscriber until one full pass finds them all empty: afterwards
/// everything sent before that pass began has been received (see `merge`).
fn drain(
    gyro: &TopicSubscriber<gpsdr_ipc_types::GyroSampleV1>,
    wheel: &TopicSubscriber<gpsdr_ipc_types::WheelSampleV1>,
    gps: &TopicSubscriber<gpsdr_ipc_types::GpsFixV1>,
    merger: &mut Merger,
) -> anyhow::Result<u64> {
    let mut total = 0;
    loop {
        let mut n = 0;
        while let Some(m) = gyro.receive()? {
            merger.push(Input::Gyro(m), ns(gyro.spec().deadline));
            n += 1;
        }
        while let Some(m) = wheel.receive()? {
            merger.push(Input::Wheel(m), ns(wheel.spec().deadline));
            n += 1;
        }
        while let Some(m) = gps.receive()? {
            merger.push(Input::Gps(m), ns(gps.spec().deadline));
            n += 1;
        }
        total += n;
        if n == 0 {
            return Ok(total);
        }
    }
}

fn gone<T: Message>(sub: &TopicSubscriber<T>) -> bool {
    let mut gone = false;
    sub.for_each_event(|e| {
        gone |= e == services::event_id::NOTIFIER_DROPPED || e == services::event_id::NOTIFIER_DEAD;
    });
    gone
}

fn main() -> anyhow::Result<()> {
    let Args {
        process: args,
        record,
    } = Args::parse();
    let cfg = load_config(args.config.as_deref())?;
    if args.print_config {
        print!("{}", cfg.to_toml());
        return Ok(());
    }
    init_logging();
    let (pulse_modulus, hash) = mapping_facts(&cfg.mapping)?;
    let nav_cfg = nav_config(
        cfg.mode,
        cfg.yaw_lsb_dps,
        pulse_modulus,
        cfg.metres_per_pulse,
    );
    let mut saved: Option<Calibration> = None;
    let nav = match &cfg.calibration_path {
        Some(p) => match calibration::load(p, &cfg.vehicle_id, &hash) {
            Ok(f) => {
                info!(path = %p.display(), "warm start from the stored calibration");
                saved = Some(f.calibration());
                Navigator::with_calibration(nav_cfg, f.calibration())
            }
            Err(e @ CalibrationLoadError::Missing(_)) => {
                info!("cold start: {e}");
                Navigator::new(nav_cfg)
            }
            Err(e) => {
                warn!("cold start, the calibration is ignored: {e}");
                Navigator::new(nav_cfg)
            }
        },
        None => Navigator::new(nav_cfg),
    };
    let mut recorder = match &record {
        Some(dir) => {
            let meta = RecordingMeta::new(
                &cfg.vehicle_id,
                &hash,
                cfg.mode,
                cfg.yaw_lsb_dps,
                pulse_modulus,
                cfg.metres_per_pulse,
            );
            let warm = saved.map(|c| CalibrationFile::new(&cfg.vehicle_id, &hash, &c));
            let r = Recorder::create(dir, &meta, warm.as_ref())
                .with_context(|| format!("--record {}", dir.display()))?;
            info!(dir = %dir.display(), "recording the core's inputs");
            Some(r)
        }
        None => None,
    };
    let mut feeder = Feeder::new(nav, pulse_modulus);
    let mut merger = Merger::new((!cfg.exact_order).then(|| ns(cfg.max_wait)));
    if cfg.exact_order {
        // From the first message on: the CAN reader's and the GPS reader's.
        merger.expect((source::CAN_READER, 0), ns(CAN_WHEEL.spec.deadline));
        merger.expect((source::GPS_READER, 0), ns(GPS_FIX.spec.deadline));
    }

    let bus = Bus::open("gpsdrd", &args.bus_config()).context("opening the bus")?;
    let gyro = bus.subscriber(CAN_GYRO)?;
    let wheel = bus.subscriber(CAN_WHEEL)?;
    let gps = bus.subscriber(GPS_FIX)?;
    let mut pose_pub = bus.publisher(FUSION_POSE)?;
    let mut status_pub = bus.publisher(FUSION_STATUS)?;

    let waitset = WaitSetBuilder::new()
        .create::<ipc::Service>()
        .context("creating the WaitSet")?;
    let g_gyro = waitset.attach_notification(gyro.listener())?;
    let g_wheel = waitset.attach_notification(wheel.listener())?;
    let g_gps = waitset.attach_notification(gps.listener())?;
    let tick = waitset.attach_interval(cfg.status_interval)?;
    let mut notifier = Notifier::from_env().context("$NOTIFY_SOCKET")?;
    // The watchdog's own tick, when systemd asks for pings more often than the status.
    let _watchdog_tick = match notifier.ping_interval() {
        Some(every) if every < cfg.status_interval => Some(waitset.attach_interval(every)?),
        _ => None,
    };
    info!(
        mapping = %cfg.mapping.display(),
        vehicle = %cfg.vehicle_id,
        exact_order = cfg.exact_order,
        "gpsdrd started"
    );
    // The pose and status services exist now: a subscriber can see them.
    notifier.ready("fusing");

    let mut failure: Option<anyhow::Error> = None;
    let mut last_arrival = Instant::now();
    let mut last_save = Instant::now();
    let mut publish_errors = 0u64;
    let mut run =
        |feeder: &mut Feeder, merger: &mut Merger, recorder: &mut Option<Recorder>, flush: bool| {
            let mut out = Vec::new();
            if flush {
                out = merger.drain_all();
            }
            // Each pose is published as soon as the core makes it (no buffer: no
            // allocation per sample, and the pose leaves before the next input is read).
            let mut feed = |x: &Input| {
                if let Some(r) = recorder.as_mut()
                    && let Err(e) = r.write(x)
                {
                    warn!("recording stopped: {e}");
                    *recorder = None;
                }
                if let Some(p) = feeder.feed(x)
                    && let Err(e) = pose_pub.publish(p)
                {
                    publish_errors += 1;
                    if publish_errors == 1 {
                        warn!("publishing a pose failed: {e}");
                    }
                }
            };
            while let Some(x) = merger.pop() {
                feed(&x);
            }
            for x in out {
                feed(&x);
            }
        };

    let result = waitset.wait_and_process(|id| {
        notifier.main_loop_tick();
        let mut gone_sources = Vec::new();
        if id.has_event_from(&g_gyro) && gone(&gyro) {
            gone_sources.push(source::CAN_READER);
        }
        if id.has_event_from(&g_wheel) && gone(&wheel) {
            gone_sources.push(source::CAN_READER);
        }
        if id.has_event_from(&g_gps) && gone(&gps) {
            gone_sources.push(source::GPS_READER);
        }
        match drain(&gyro, &wheel, &gps, &mut merger) {
            Ok(n) if n > 0 => last_arrival = Instant::now(),
            Ok(_) => {}
            Err(e) => {
                failure = Some(e);
                return CallbackProgression::Stop;
            }
        }
        for s in gone_sources {
            info!(source = s, "a sensor publisher left");
            merger.source_gone(s);
        }
        run(&mut feeder, &mut merger, &mut recorder, false);
        if id.has_event_from(&tick) {
            if merger.pending() > 0 && last_arrival.elapsed() >= cfg.stall {
                warn!(sources = ?merger.describe(), "stalled");
                let unseen = last_arrival.elapsed() >= cfg.stall * 5;
                for s in merger.break_stall(unseen) {
                    warn!(
                        source = s.0,
                        instance = s.1,
                        "sensor silent: no longer waited for"
                    );
                }
                run(&mut feeder, &mut merger, &mut recorder, false);
            }
            if let Some(r) = recorder.as_mut()
                && let Err(e) = r.flush()
            {
                warn!("recording stopped: {e}");
                recorder = None;
            }
            if let Err(e) = status_pub.publish(feeder.status()) {
                warn!("publishing the status failed: {e}");
            }
            if let Some(p) = &cfg.calibration_path
                && last_save.elapsed() >= cfg.save_interval
            {
                let now = feeder.navigator().calibration();
                if saved.is_none_or(|s| calibration::changed(&s, &now)) {
                    match save_calibration(p, &CalibrationFile::new(&cfg.vehicle_id, &hash, &now)) {
                        Ok(()) => saved = Some(now),
                        Err(e) => warn!("{e}"),
                    }
                }
                last_save = Instant::now();
            }
        }
        CallbackProgression::Continue
    });
    if let Some(e) = failure {
        return Err(e);
    }
    let why = match result.context("waiting on the WaitSet")? {
        WaitSetRunResult::TerminationRequest => "SIGTERM",
        WaitSetRunResult::Interrupt => "SIGINT",
        WaitSetRunResult::StopRequest | WaitSetRunResult::AllEventsHandled => "stop",
    };
    notifier.stopping();
    // What is still waiting goes to the core before the calibration is taken.
    let _ = drain(&gyro, &wheel, &gps, &mut merger);
    run(&mut feeder, &mut merger, &mut recorder, true);
    if let Some(r) = recorder.as_mut() {
        match r.flush() {
            Ok(()) => info!(inputs = r.inputs, "recording complete"),
            Err(e) => warn!("{e}"),
        }
    }
    if let Some(p) = &cfg.calibration_path {
        let now = feeder.navigator().calibration();
        save_calibration(p, &CalibrationFile::new(&cfg.vehicle_id, &hash, &now))?;
        info!(path = %p.display(), "calibration saved");
    }
    let m = merger.counts();
    // What the core would not use, and its gates' decisions (the poses carry only flags).
    let (faults, gates) = feeder
        .last_pose()
        .map(|p| (p.faults, p.gates))
        .unwrap_or_default();
    info!(
        poses = feeder.poses,
        gyro = feeder.gyro.received,
        wheel = feeder.wheel.received,
        gps = feeder.gps.received,
        late = m.late,
        expired_deadline = m.expired_deadline,
        expired_stall = m.expired_stall,
        expired_gone = m.expired_gone,
        gps_frozen = faults.gps_frozen,
        gps_position_rejected = gates.position_rejected,
        gps_course_rejected = gates.course_rejected,
        gps_reacquisitions = gates.reacquisitions,
        gps_utc_steps = feeder.gps_utc_steps,
        duplicate = faults.duplicate,
        backwards = faults.backwards,
        non_finite = faults.non_finite,
        implausible = faults.implausible,
        gyro_gaps = faults.gyro_gaps,
        odo_gaps = faults.odo_gaps,
        gyro_spikes = faults.gyro_spikes,
        "exit on {why}"
    );
    Ok(())
}
