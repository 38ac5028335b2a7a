//! `gpsdr-gps`: NMEA from a serial port (or a log) to `gpsdr/sensor/gps/fix`. See the crate docs.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use anyhow::Context;
use clap::Parser;
use gpsdr_gps::replay::ReplayOptions;
use gpsdr_ipc_types::Bus;
use gpsdr_process::{ProcessArgs, init_logging, load_config};

/// gpsdr's GPS reader: NMEA from a serial port, published as GPS fixes.
///
/// Reads the receiver named by the config's `[serial] device` (reopened with back-off
/// when it vanishes), assembles each cycle's sentences into one fix and publishes it on
/// gpsdr/sensor/gps/fix. Bad bytes and sentences are counted (status lines), never fatal.
///
/// With --replay it publishes a log instead, with the times `gpsdr replay` gives its
/// fixes; with --record it also writes what the receiver sends to a file.
#[derive(Parser, Debug)]
#[command(name = "gpsdr-gps", version)]
struct Args {
    #[command(flatten)]
    process: ProcessArgs,
    /// Publish this log instead of reading the device: timestamped NMEA
    /// (`(secs.frac) $GPGGA,...` lines under a `# clock=` header, docs/FORMATS.md) or plain NMEA.
    #[arg(long, value_name = "FILE", conflicts_with = "record")]
    replay: Option<PathBuf>,
    /// Replay speed on the log's clock: 1 real time, 20 twenty times faster, 0 as fast as
    /// gpsdrd takes the fixes (held to --ahead fixes ahead of its poses). Beside
    /// `gpsdr-can --replay` and gpsdrd in exact order, use 0: the CAN replay sets the pace.
    #[arg(long, default_value_t = 1.0, value_parser = gpsdr_pace::parse_speed, requires = "replay")]
    speed: f64,
    /// Replay: most fixes published ahead of gpsdrd's last pose (while it runs); the
    /// same flag as gpsdr-can's, counted in this stream's messages (was --fixes-ahead).
    #[arg(long = "ahead", alias = "fixes-ahead", default_value_t = 4, value_parser = clap::value_parser!(u64).range(1..=12), requires = "replay")]
    ahead: u64,
    /// Replay: pace by a drive clock shared through FILE with the other replays of the
    /// same drive (give gpsdr-can and gpsdr-gps the same FILE and --speed): their streams
    /// stay aligned whenever each starts. The first to start writes FILE; a replay started
    /// later, or restarted, resumes at the drive's current time. Delete FILE for a new drive.
    #[arg(long, value_name = "FILE", requires = "replay")]
    sync: Option<PathBuf>,
    /// Replay: without a pose from gpsdrd for this long, stop waiting for it (seconds).
    #[arg(long, default_value_t = 5.0, value_parser = gpsdr_pace::parse_seconds, requires = "replay")]
    pose_timeout_s: f64,
    /// Also write every line the receiver sends to FILE (appended), as timestamped NMEA
    /// on CLOCK_REALTIME with a `# clock=realtime` header: the clock candump -l uses.
    #[arg(long, value_name = "FILE")]
    record: Option<PathBuf>,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let cfg = load_config::<gpsdr_gps::Config>(args.process.config.as_deref())?;
    if args.process.print_config {
        print!("{}", cfg.to_toml());
        return Ok(());
    }
    init_logging();
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    ctrlc::set_handler(move || s.store(true, Ordering::Relaxed))
        .context("installing the SIGINT/SIGTERM handler")?;
    let bus = Bus::open("gpsdr-gps", &args.process.bus_config()).context("opening the bus")?;
    match args.replay {
        Some(path) => {
            anyhow::ensure!(
                args.sync.is_none() || args.speed > 0.0,
                "--sync needs a --speed above 0 (at 0 the daemon's poses set the pace)"
            );
            let opts = ReplayOptions {
                path,
                speed: args.speed,
                fixes_ahead: args.ahead as usize,
                pose_timeout: Duration::from_secs_f64(args.pose_timeout_s),
                linger: Duration::from_millis(500),
                sync: args.sync,
            };
            gpsdr_gps::replay::replay(&cfg, &bus, stop, &opts)?;
        }
        None => {
            gpsdr_gps::run(&cfg, &bus, stop, args.record.as_deref())?;
        }
    }
    Ok(())
}
