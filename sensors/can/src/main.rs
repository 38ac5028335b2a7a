//! `gpsdr-can`: SocketCAN frames (or a candump log) to wheel and gyro samples. See the crate docs.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use anyhow::Context;
use clap::Parser;
use gpsdr_can::replay::ReplayOptions;
use gpsdr_can::wake::StopRequest;
use gpsdr_ipc_types::Bus;
use gpsdr_process::{ProcessArgs, init_logging, load_config};

/// gpsdr's CAN reader: SocketCAN frames through the car mapping, published as samples.
///
/// Reads the config's `[can] interface` (kernel-filtered to the mapped ids, reopened
/// with back-off when it goes down), decodes the frames through the car's mapping and
/// publishes wheel and gyro samples on gpsdr/sensor/can/wheel and .../gyro, numbered
/// with one sequence. Odd frames are counted (status lines), never fatal.
///
/// With --replay it publishes a candump log instead, with the times `gpsdr replay`
/// gives its samples; with --record it also writes the frames read to a candump log.
#[derive(Parser, Debug)]
#[command(name = "gpsdr-can", version)]
struct Args {
    #[command(flatten)]
    process: ProcessArgs,
    /// Publish this candump log (`(secs.frac) IFACE ID#DATA` lines, as `candump -l`
    /// writes) instead of reading the interface.
    #[arg(long, value_name = "FILE", conflicts_with = "record")]
    replay: Option<PathBuf>,
    /// Replay speed on the log's clock: 1 real time, 20 twenty times faster, 0 as fast as
    /// gpsdrd takes the samples (held to --ahead messages ahead of its poses).
    #[arg(long, default_value_t = 1.0, value_parser = gpsdr_pace::parse_speed, requires = "replay")]
    speed: f64,
    /// Replay: the log's interface names to read, as if received on `[can] interface`
    /// (repeat or separate with commas; default: every interface in the log, as a drive
    /// folder is replayed).
    #[arg(long, value_name = "NAME", value_delimiter = ',', requires = "replay")]
    replay_iface: Vec<String>,
    /// Replay: most messages published ahead of gpsdrd's last pose (while it runs); the
    /// daemon's wheel and gyro queues hold 64 each. The same flag as gpsdr-gps's (was
    /// --window).
    #[arg(long = "ahead", alias = "window", default_value_t = 32, value_parser = clap::value_parser!(u64).range(1..=64), requires = "replay")]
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
    /// Also write every frame read to FILE (appended) in candump -l format, kernel
    /// stamps on CLOCK_REALTIME, after a `# clock=realtime` line.
    #[arg(long, value_name = "FILE")]
    record: Option<PathBuf>,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let cfg = load_config::<gpsdr_can::Config>(args.process.config.as_deref())?;
    if args.process.print_config {
        print!("{}", cfg.to_toml());
        return Ok(());
    }
    init_logging();
    // SIGINT/SIGTERM set the flag and wake the main loop's poll (gpsdr_can::wake).
    let stop = Arc::new(StopRequest::new().context("creating the stop eventfd")?);
    let s = stop.clone();
    ctrlc::set_handler(move || s.request()).context("installing the SIGINT/SIGTERM handler")?;
    let bus = Bus::open("gpsdr-can", &args.process.bus_config()).context("opening the bus")?;
    match args.replay {
        Some(path) => {
            anyhow::ensure!(
                args.sync.is_none() || args.speed > 0.0,
                "--sync needs a --speed above 0 (at 0 the daemon's poses set the pace)"
            );
            let opts = ReplayOptions {
                path,
                speed: args.speed,
                window: args.ahead,
                pose_timeout: Duration::from_secs_f64(args.pose_timeout_s),
                linger: Duration::from_millis(500),
                sync: args.sync,
                ifaces: args.replay_iface,
            };
            gpsdr_can::replay::replay(&cfg, &bus, stop.flag(), &opts)?;
        }
        None => {
            gpsdr_can::run(&cfg, &bus, &stop, args.record.as_deref())?;
        }
    }
    Ok(())
}
