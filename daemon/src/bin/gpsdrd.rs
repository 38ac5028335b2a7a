//! `gpsdrd`: the fusion daemon. See the crate docs and docs/ARCHITECTURE.md.
//!
//! The IO around [`Service`]: the arguments, the WaitSet (the sensor listeners, the
//! status interval, SIGINT and SIGTERM) and systemd's notify protocol.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use clap::Parser;
use gpsdr_daemon::config::Config;
use gpsdr_daemon::service::{Inputs, Outputs, Service};
use gpsdr_ipc_types::Bus;
use gpsdr_ipc_types::iceoryx2::prelude::*;
use gpsdr_ipc_types::iceoryx2::waitset::WaitSetRunResult;
use gpsdr_ipc_types::waitset_loop::wait_and_process_until_signal;
use gpsdr_process::{Notifier, ProcessArgs, init_logging, load_config};
use iceoryx2_bb_posix::signal::SignalHandler;
use tracing::info;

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

/// iceoryx2's handler (installed once, above) catches SIGABRT too: it records the signal
/// and returns. SIGABRT is what systemd's watchdog sends (`WatchdogSignal=`), so a stalled
/// gpsdrd lived on until the SIGKILL `TimeoutAbortSec=` later (10 s in the shipped unit):
/// the systemd VM measured 16 s from the stall to the new process instead of about 6
/// (issue 31). SIGABRT ends the process again, as its default action.
fn abort_is_fatal() {
    // SAFETY: only the disposition of SIGABRT changes, to the default, before any thread
    // starts; iceoryx2 never installs its handlers again.
    unsafe {
        libc::signal(libc::SIGABRT, libc::SIG_DFL);
    }
}

fn main() -> anyhow::Result<()> {
    // iceoryx2 installs its SIGINT/SIGTERM handler on the first WaitSet wait; a SIGTERM
    // before it (start-up takes 100 ms to seconds on a loaded head unit: the calibration,
    // the bus, the services) took the default action, with no exit save and the bus's
    // files left behind. Installed now, a signal from here on is kept, and the WaitSet's
    // first wait returns TerminationRequest: the normal shutdown (issue 30, item 4).
    let _ = SignalHandler::termination_requested();
    abort_is_fatal();
    let Args {
        process: args,
        record,
    } = Args::parse();
    let cfg: Config = load_config(args.config.as_deref())?;
    if args.print_config {
        print!("{}", cfg.to_toml());
        return Ok(());
    }
    init_logging();
    let mut service = Service::new(cfg, record.as_deref(), Instant::now())?;
    let status_interval = service.config().status_interval;

    let bus = Bus::open("gpsdrd", &args.bus_config()).context("opening the bus")?;
    let inputs = Inputs::open(&bus)?;
    let mut outputs = Outputs::open(&bus)?;

    let waitset = WaitSetBuilder::new()
        .create::<ipc::Service>()
        .context("creating the WaitSet")?;
    let g_gyro = waitset.attach_notification(inputs.gyro.listener())?;
    let g_wheel = waitset.attach_notification(inputs.wheel.listener())?;
    let g_gps = waitset.attach_notification(inputs.gps.listener())?;
    let tick = waitset.attach_interval(status_interval)?;
    let mut notifier = Notifier::from_env().context("$NOTIFY_SOCKET")?;
    // The watchdog's own tick, when systemd asks for pings more often than the status.
    let _watchdog_tick = match notifier.ping_interval() {
        Some(every) if every < status_interval => Some(waitset.attach_interval(every)?),
        _ => None,
    };
    let cfg = service.config();
    info!(
        mapping = %cfg.mapping.display(),
        vehicle = %cfg.vehicle_id,
        exact_order = cfg.exact_order,
        "gpsdrd started"
    );
    // The pose and status services exist now: a subscriber can see them.
    notifier.ready("fusing");

    let mut failure = None;
    let result = wait_and_process_until_signal(&waitset, |id| {
        notifier.main_loop_tick();
        let gone = inputs.sources_gone([
            id.has_event_from(&g_gyro),
            id.has_event_from(&g_wheel),
            id.has_event_from(&g_gps),
        ]);
        if let Err(e) = service.on_wake(&inputs, &mut outputs, &gone, Instant::now()) {
            failure = Some(e);
            return CallbackProgression::Stop;
        }
        if id.has_event_from(&tick) {
            service.on_tick(&mut outputs, Instant::now());
        }
        CallbackProgression::Continue
    });
    if let Some(e) = failure {
        return Err(e.into());
    }
    let why = match result.context("waiting on the WaitSet")? {
        WaitSetRunResult::TerminationRequest => "SIGTERM",
        WaitSetRunResult::Interrupt => "SIGINT",
        WaitSetRunResult::StopRequest | WaitSetRunResult::AllEventsHandled => "stop",
    };
    notifier.stopping();
    service.shutdown(&inputs, &mut outputs, why)?;
    Ok(())
}
