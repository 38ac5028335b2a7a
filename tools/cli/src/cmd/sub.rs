//! `gpsdr sub`: subscribe to a service from the table and print what arrives.

use std::io::{self, Write};
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use clap::Args;
use gpsdr_ipc_types::bus::Bus;
use gpsdr_ipc_types::iceoryx2::prelude::*;
use gpsdr_ipc_types::iceoryx2::waitset::WaitSetRunResult;
use gpsdr_ipc_types::services::{self, Topic};
use gpsdr_ipc_types::waitset_loop;
use gpsdr_ipc_types::{BusConfig, Message, ServiceId};

use crate::render::{self, Format};

const AFTER_HELP: &str = "\
The subscriber may start before the publisher: it creates the service with the table's
settings and waits. It prints nothing until a sample arrives, and reports a missed
deadline (no sample for the service's deadline) on stderr with --verbose.
Once its ports are open it prints `gpsdr sub: waiting on SERVICE` on stderr.

Exit status: 0 after --count messages or on SIGINT/SIGTERM; 1 on an error or when
--timeout-s passes before --count messages arrived.

Services (SERVICE may leave off the `gpsdr/` prefix):";

/// Subscribe to a service and print its messages.
#[derive(Debug, Args)]
#[command(after_help = after_help())]
pub struct SubArgs {
    /// Service name from the table, e.g. gpsdr/fusion/pose or fusion/pose
    #[arg(value_name = "SERVICE")]
    pub service: String,
    /// Output format
    #[arg(long, short, value_enum, default_value_t = Format::Table)]
    pub format: Format,
    /// Exit after N messages [default: run until SIGINT/SIGTERM]
    #[arg(long, short = 'n', value_name = "N")]
    pub count: Option<u64>,
    /// Give up (exit status 1) if --count messages have not arrived after S seconds
    #[arg(long, value_name = "S")]
    pub timeout_s: Option<f64>,
    /// Report missed deadlines and publisher changes on stderr
    #[arg(long, short)]
    pub verbose: bool,
}

fn after_help() -> String {
    format!("{AFTER_HELP}\n{}", super::services::table())
}

pub fn run(bus: &BusConfig, args: &SubArgs) -> anyhow::Result<()> {
    let Some(id) = ServiceId::from_name(&args.service) else {
        let names: Vec<_> = ServiceId::ALL.iter().map(|i| i.spec().name).collect();
        bail!(
            "unknown service {:?}; the services are: {}",
            args.service,
            names.join(", ")
        );
    };
    let bus = Bus::open("gpsdr-sub", bus).context("opening the bus")?;
    match id {
        ServiceId::GpsFix => subscribe(&bus, services::GPS_FIX, args),
        ServiceId::CanWheel => subscribe(&bus, services::CAN_WHEEL, args),
        ServiceId::CanGyro => subscribe(&bus, services::CAN_GYRO, args),
        ServiceId::FusionPose => subscribe(&bus, services::FUSION_POSE, args),
        ServiceId::FusionStatus => subscribe(&bus, services::FUSION_STATUS, args),
        ServiceId::FusionStatusV2 => subscribe(&bus, services::FUSION_STATUS_V2, args),
    }
}

/// Writes messages in the chosen format; false once stdout is closed (e.g. `| head`).
struct Printer {
    format: Format,
    service: &'static str,
    wrote_csv_header: bool,
    out: io::StdoutLock<'static>,
}

impl Printer {
    fn print<T: Message>(&mut self, msg: &T) -> io::Result<()> {
        let v = msg.inspect();
        match self.format {
            Format::Table => writeln!(self.out, "{}", render::table(self.service, &v))?,
            Format::Json => writeln!(self.out, "{}", render::json(&v))?,
            Format::Csv => {
                if !self.wrote_csv_header {
                    writeln!(self.out, "{}", render::csv_header(&v))?;
                    self.wrote_csv_header = true;
                }
                writeln!(self.out, "{}", render::csv_row(&v))?;
            }
        }
        self.out.flush()
    }
}

fn subscribe<T: Message>(bus: &Bus, topic: Topic<T>, args: &SubArgs) -> anyhow::Result<()> {
    let spec = topic.spec;
    let subscriber = bus.subscriber(topic)?;
    let waitset = WaitSetBuilder::new()
        .create::<ipc::Service>()
        .context("creating the WaitSet")?;
    let guard = waitset
        .attach_deadline(subscriber.listener(), spec.deadline)
        .context("attaching the listener to the WaitSet")?;
    eprintln!("gpsdr sub: waiting on {} ({})", spec.name, spec.type_name);

    let mut printer = Printer {
        format: args.format,
        service: spec.name,
        wrote_csv_header: false,
        out: io::stdout().lock(),
    };
    let deadline = args
        .timeout_s
        .map(|s| Instant::now() + Duration::from_secs_f64(s));
    let mut received: u64 = 0;
    let done = |n: u64| args.count.is_some_and(|c| n >= c);
    let mut failure: Option<anyhow::Error> = None;
    let mut stdout_closed = false;

    while !done(received) {
        let mut on_wake = |id: WaitSetAttachmentId<ipc::Service>| {
            if id.has_missed_deadline(&guard) && args.verbose {
                eprintln!(
                    "gpsdr sub: no sample on {} for {} ms",
                    spec.name,
                    spec.deadline.as_millis()
                );
            }
            if id.has_event_from(&guard) {
                for e in subscriber.take_events() {
                    if args.verbose && e != services::event_id::SAMPLE {
                        eprintln!("gpsdr sub: event {e} on {}", spec.name);
                    }
                }
            }
            // Drain on every wake-up: samples can be queued whatever woke us.
            while !done(received) {
                match subscriber.receive() {
                    Ok(Some(msg)) => {
                        received += 1;
                        if let Err(e) = printer.print(&msg) {
                            if e.kind() == io::ErrorKind::BrokenPipe {
                                stdout_closed = true;
                            } else {
                                failure = Some(anyhow::Error::new(e).context("writing to stdout"));
                            }
                            return CallbackProgression::Stop;
                        }
                    }
                    Ok(None) => break,
                    Err(e) => {
                        failure = Some(e.into());
                        return CallbackProgression::Stop;
                    }
                }
            }
            if done(received) {
                CallbackProgression::Stop
            } else {
                CallbackProgression::Continue
            }
        };
        let result = match deadline {
            Some(t) => {
                let left = t.saturating_duration_since(Instant::now());
                if left.is_zero() {
                    bail!(
                        "timed out on {} after {} of {} messages",
                        spec.name,
                        received,
                        args.count.unwrap_or(0)
                    );
                }
                waitset.wait_and_process_once_with_timeout(&mut on_wake, left)
            }
            None => waitset.wait_and_process_once(&mut on_wake),
        }
        .context("waiting on the WaitSet")?;
        if let Some(e) = failure.take() {
            return Err(e);
        }
        // An interrupt by SIGCONT (after Ctrl-Z) or another signal: wait again.
        match waitset_loop::resolve(result) {
            Some(WaitSetRunResult::TerminationRequest | WaitSetRunResult::Interrupt) => break,
            Some(WaitSetRunResult::StopRequest | WaitSetRunResult::AllEventsHandled) | None => {}
        }
        if stdout_closed {
            break;
        }
    }
    Ok(())
}
