//! The live half of `gpsdr demo`: the same drive through the real system, as separate
//! processes on a private iceoryx2 bus: `gpsdr-can --replay` (the CAN log, paced),
//! `gpsdr-gps --replay` (the GPS log with the outage's sentences removed, as a receiver
//! in a tunnel sends none), `gpsdrd`, and this process subscribed to the pose.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use gpsdr_fusion::geodesy::{Geodetic, enu_offset};
use gpsdr_ipc_types::iceoryx2::prelude::*;
use gpsdr_ipc_types::pose::pose_valid;
use gpsdr_ipc_types::services::FUSION_POSE;
use gpsdr_ipc_types::waitset_loop::wait_and_process_until_signal;
use gpsdr_ipc_types::{Bus, BusConfig, PoseV1};
use gpsdr_replay::Outage;

use crate::cmd::view::event::{class_name, mode_name};
use gpsdr_replay::eval::Truth;

/// What the live run measured.
pub struct LiveResult {
    pub poses: usize,
    pub wall_s: f64,
    /// Horizontal error against truth at the end of the outage, m.
    pub end_error_m: Option<f64>,
    pub max_error_m: f64,
    /// `gpsdr view` of the run's bus, when asked for (`gpsdr demo --view`).
    pub view: Option<crate::cmd::view::BusView>,
}

const BINARIES: [(&str, &str); 3] = [
    ("gpsdr-gps", "gpsdr-gps"),
    ("gpsdr-can", "gpsdr-can"),
    ("gpsdr-daemon", "gpsdrd"),
];

/// The three programs beside this one; built first (once) when run through cargo.
fn binaries() -> anyhow::Result<[PathBuf; 3]> {
    let me = std::env::current_exe().context("locating gpsdr")?;
    let dir = me.parent().context("gpsdr's directory")?.to_path_buf();
    let paths = BINARIES.map(|(_, b)| dir.join(b));
    if paths.iter().all(|p| p.is_file()) {
        return Ok(paths);
    }
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut cmd = Command::new(&cargo);
    cmd.arg("build").arg("--quiet");
    if dir.ends_with("release") {
        cmd.arg("--release");
    }
    for (p, b) in BINARIES {
        cmd.args(["-p", p, "--bin", b]);
    }
    println!(
        "building the sensor processes and the daemon (once): {}",
        BINARIES.map(|(_, b)| b).join(", ")
    );
    let ok = cmd
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .status()
        .is_ok_and(|s| s.success());
    if !ok || !paths.iter().all(|p| p.is_file()) {
        bail!(
            "the live demo needs gpsdr-gps, gpsdr-can and gpsdrd beside {}: build them with \
             `cargo build -p gpsdr-gps -p gpsdr-can -p gpsdr-daemon`, or run `gpsdr demo --offline`",
            me.display()
        );
    }
    Ok(paths)
}

/// The first timestamp of a candump or timestamped-NMEA log, `(seconds)` first.
fn first_stamp(text: &str) -> Option<f64> {
    text.lines().find_map(stamp)
}

fn stamp(line: &str) -> Option<f64> {
    let rest = line.strip_prefix('(')?;
    rest[..rest.find(')')?].parse().ok()
}

/// `gps.tnmea` without the sentences received in the outage (seconds from the drive's
/// first logged line, CAN or GPS).
fn cut_gps_log(drive: &Path, outage: Outage, out: &Path) -> anyhow::Result<usize> {
    let read = |p: PathBuf| {
        std::fs::read_to_string(&p).with_context(|| format!("reading {}", p.display()))
    };
    let gps = read(drive.join("gps.tnmea"))
        .context("the live demo needs a timestamped GPS log (gps.tnmea)")?;
    let can = read(drive.join("can.log"))?;
    let t0 = match (first_stamp(&can), first_stamp(&gps)) {
        (Some(a), Some(b)) => a.min(b),
        _ => bail!("{}: no timestamps in can.log or gps.tnmea", drive.display()),
    };
    let mut kept = String::with_capacity(gps.len());
    let mut cut = 0;
    for line in gps.lines() {
        match stamp(line) {
            Some(t) if (outage.start_s..=outage.end_s).contains(&(t - t0)) => cut += 1,
            _ => {
                kept.push_str(line);
                kept.push('\n');
            }
        }
    }
    std::fs::write(out, kept).with_context(|| format!("writing {}", out.display()))?;
    Ok(cut)
}

struct Procs(Vec<Child>);

impl Drop for Procs {
    fn drop(&mut self) {
        for c in &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// What the live run is given: the drive, and what the offline replay found in it.
pub struct LiveRun<'a> {
    pub drive: &'a Path,
    pub outage: Outage,
    pub out: &'a Path,
    /// Times real time.
    pub speed: f64,
    pub lsb_dps: f64,
    /// Poses the offline replay made (one per gyro sample): the run ends when all came.
    pub expected: usize,
    pub truth: &'a Truth,
    /// The drive's first input, seconds on its clock.
    pub t0_s: f64,
    /// Serve `gpsdr view` of the run's bus on this address.
    pub view: Option<std::net::SocketAddr>,
}

/// The GPS log without the outage's sentences and the processes' configurations, in
/// `live`: (GPS log, sentences cut, gpsdrd.toml, gpsdr-can.toml).
fn write_inputs(
    drive: &Path,
    outage: Outage,
    lsb_dps: f64,
    live: &Path,
) -> anyhow::Result<(PathBuf, usize, PathBuf, PathBuf)> {
    let gps_log = live.join("gps-with-outage.tnmea");
    let cut = cut_gps_log(drive, outage, &gps_log)?;
    let mapping = std::fs::canonicalize(drive.join("mapping.toml"))?;
    let daemon_cfg = live.join("gpsdrd.toml");
    std::fs::write(
        &daemon_cfg,
        format!(
            "[vehicle]\nid = \"demo\"\nmapping = {mapping:?}\n[core]\nyaw_lsb_dps = {lsb_dps:?}\n\
             [merge]\nexact_order = true\n[calibration]\npath = \"\"\n"
        ),
    )?;
    let can_cfg = live.join("gpsdr-can.toml");
    std::fs::write(&can_cfg, format!("[can]\nmapping = {mapping:?}\n"))?;
    Ok((gps_log, cut, daemon_cfg, can_cfg))
}

/// Starts gpsdrd, gpsdr-can replaying `can_log` at `speed` times real time and gpsdr-gps
/// replaying the GPS log (`--speed 0`), on the bus `bus_cfg`.
fn spawn_all(
    bus_cfg: &BusConfig,
    [gps_exe, can_exe, daemon_exe]: &[PathBuf; 3],
    [gps_log, daemon_cfg, can_cfg]: [&Path; 3],
    can_log: &Path,
    speed: f64,
) -> anyhow::Result<Procs> {
    let spawn = |exe: &Path, args: &[&std::ffi::OsStr]| -> anyhow::Result<Child> {
        Command::new(exe)
            .args(args)
            .env(
                "GPSDR_IOX2_PREFIX",
                bus_cfg.prefix.as_deref().unwrap_or_default(),
            )
            .env(
                "GPSDR_IOX2_ROOT",
                bus_cfg.root.as_deref().unwrap_or_default(),
            )
            .env("RUST_LOG", "warn")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .spawn()
            .with_context(|| format!("starting {}", exe.display()))
    };
    let speed_arg = speed.to_string();
    let mut procs = Procs(Vec::new());
    procs.0.push(spawn(
        daemon_exe,
        &["--config".as_ref(), daemon_cfg.as_os_str()],
    )?);
    procs.0.push(spawn(
        can_exe,
        &[
            "--config".as_ref(),
            can_cfg.as_os_str(),
            "--replay".as_ref(),
            can_log.as_os_str(),
            "--speed".as_ref(),
            speed_arg.as_ref(),
        ],
    )?);
    procs.0.push(spawn(
        gps_exe,
        &[
            "--replay".as_ref(),
            gps_log.as_os_str(),
            "--speed".as_ref(),
            "0".as_ref(),
        ],
    )?);
    Ok(procs)
}

/// The live poses as CSV rows, and their error against truth through the outage: at
/// its end, and the largest.
fn outage_errors(
    got: &[PoseV1],
    truth: &Truth,
    t0_s: f64,
    outage: Outage,
) -> (String, Option<f64>, f64) {
    let (start_s, end_s) = (t0_s + outage.start_s, t0_s + outage.end_s);
    let mut end_error_m = None;
    let mut max_error_m: f64 = 0.0;
    let mut rows =
        String::from("t_s,lat_deg,lon_deg,heading_deg,speed_mps,fusion_mode,motion_class\n");
    for p in got {
        let t = p.header.t_valid_ns as f64 * 1e-9;
        rows.push_str(&format!(
            "{:.3},{},{},{},{},{},{}\n",
            t - t0_s,
            p.lat_deg,
            p.lon_deg,
            p.heading_deg,
            p.speed_mps,
            mode_name(p.fusion_mode),
            class_name(p.motion_class)
        ));
        if p.valid_mask & pose_valid::POSITION == 0 || !(start_s..=end_s).contains(&t) {
            continue;
        }
        if let Some((truth_pos, _, _)) = truth.at(t) {
            let est = Geodetic {
                lat_deg: p.lat_deg,
                lon_deg: p.lon_deg,
                h_m: 0.0,
            };
            let e = enu_offset(truth_pos, est).norm_m();
            max_error_m = max_error_m.max(e);
            end_error_m = Some(e);
        }
    }
    (rows, end_error_m, max_error_m)
}

/// One progress line: the pose `p` at `t` seconds from the start, `n` poses so far.
fn progress(p: &PoseV1, t: f64, n: usize) -> String {
    format!(
        "  t {t:6.1} s  {:10.6} {:11.6}  heading {:6.1} deg  {:5.1} m/s  {:<15} {:<11} {:>6} poses",
        p.lat_deg,
        p.lon_deg,
        p.heading_deg,
        p.speed_mps,
        mode_name(p.fusion_mode),
        class_name(p.motion_class),
        n
    )
}

/// Runs the drive through the processes.
pub fn run(r: &LiveRun<'_>) -> anyhow::Result<LiveResult> {
    let LiveRun {
        drive,
        outage,
        out,
        speed,
        lsb_dps,
        expected,
        truth,
        t0_s,
        view,
    } = *r;
    let [gps_exe, can_exe, daemon_exe] = binaries()?;
    let live = out.join("live");
    let _ = std::fs::remove_dir_all(&live);
    std::fs::create_dir_all(&live).with_context(|| format!("creating {}", live.display()))?;
    let (gps_log, cut, daemon_cfg, can_cfg) = write_inputs(drive, outage, lsb_dps, &live)?;
    let bus_cfg = BusConfig {
        prefix: Some(format!("gpsdrdemo{}_", std::process::id())),
        root: Some(format!("{}/", live.join("iox2").display())),
    };
    println!(
        "\nlive: gpsdrd, gpsdr-can --replay and gpsdr-gps --replay as separate processes at {speed} \
         times real time ({cut} GPS sentences of the outage removed from the log)"
    );
    let view = view
        .map(|addr| crate::cmd::view::BusView::start(addr, &bus_cfg))
        .transpose()?;
    let bus = Bus::open("gpsdr-demo", &bus_cfg).context("opening the demo's bus")?;
    let poses = bus.subscriber(FUSION_POSE)?;
    let waitset = WaitSetBuilder::new()
        .create::<ipc::Service>()
        .context("creating the WaitSet")?;
    let guard = waitset.attach_notification(poses.listener())?;
    let tick = waitset.attach_interval(Duration::from_millis(250))?;
    let procs = spawn_all(
        &bus_cfg,
        &[gps_exe, can_exe, daemon_exe],
        [&gps_log, &daemon_cfg, &can_cfg],
        &drive.join("can.log"),
        speed,
    )?;
    let start = Instant::now();
    let mut got: Vec<PoseV1> = Vec::with_capacity(expected);
    let mut last_new = Instant::now();
    let mut failure = None;
    let mut stdout = std::io::stdout();
    // A terminal gets one line, rewritten; a log gets a line every 10 s of the drive.
    let tty = std::io::IsTerminal::is_terminal(&stdout);
    let mut next_log_s = 0.0;
    let result = wait_and_process_until_signal(&waitset, |id| {
        if id.has_event_from(&guard) {
            let _ = poses.take_events();
        }
        loop {
            match poses.receive() {
                Ok(Some(p)) => {
                    got.push(p);
                    last_new = Instant::now();
                }
                Ok(None) => break,
                Err(e) => {
                    failure = Some(anyhow::Error::new(e));
                    return CallbackProgression::Stop;
                }
            }
        }
        if id.has_event_from(&tick)
            && let Some(p) = got.last()
        {
            let t = p.header.t_valid_ns as f64 * 1e-9 - t0_s;
            let (lead, end) = if tty { ("\r", "") } else { ("", "\n") };
            if tty || t >= next_log_s {
                next_log_s = (t / 10.0).floor() * 10.0 + 10.0;
                let _ = write!(stdout, "{lead}{}", progress(p, t, got.len()));
                let _ = write!(stdout, "{end}");
                let _ = stdout.flush();
            }
        }
        let idle = last_new.elapsed();
        if got.len() >= expected
            || (!got.is_empty() && idle > Duration::from_secs(3))
            || (got.is_empty() && idle > Duration::from_secs(20))
        {
            return CallbackProgression::Stop;
        }
        CallbackProgression::Continue
    });
    if tty {
        println!();
    }
    if let Some(e) = failure {
        return Err(e);
    }
    result.context("waiting for poses")?;
    let wall_s = start.elapsed().as_secs_f64();
    drop(procs);
    if got.is_empty() {
        bail!("no pose arrived from the live pipeline within 20 s");
    }

    let (rows, end_error_m, max_error_m) = outage_errors(&got, truth, t0_s, outage);
    let csv = live.join("poses.csv");
    std::fs::write(&csv, rows).with_context(|| format!("writing {}", csv.display()))?;
    Ok(LiveResult {
        poses: got.len(),
        wall_s,
        end_error_m,
        max_error_m,
        view,
    })
}
