//! `gpsdr nmea-out`: the fused pose as NMEA 0183 (GGA, RMC, VTG, GSA) on a serial device
//! or a pseudo-terminal, for navigation software that reads a GPS receiver.

use std::path::PathBuf;

use anyhow::{Context, bail};
use clap::{Args, ValueEnum};
use gpsdr_ipc_types::bus::Bus;
use gpsdr_ipc_types::iceoryx2::prelude::*;
use gpsdr_ipc_types::iceoryx2::waitset::WaitSetRunResult;
use gpsdr_ipc_types::waitset_loop::wait_and_process_until_signal;
use gpsdr_ipc_types::{BusConfig, GpsFixV1, PoseV1, TopicSubscriber, services};

use crate::nmea::epoch::{self, Cadence, EpochOptions, ReceiverInfo, RmcStatusInDr};
use crate::nmea::port::{NmeaPort, WriteOutcome};

const AFTER_HELP: &str = "\
What is written, once per period (--rate), from the first pose of each period of UTC:

  GGA  time, position (minutes with 5 decimals, 2 cm), quality, satellites, HDOP, altitude
  RMC  time, status, position, speed and course over ground, date, mode indicator
  VTG  course and speed over ground, mode indicator
  GSA  fix mode and DOPs (no satellite numbers: gpsdr does not know them)

Time and position are the pose's own (its UTC and WGS-84 position), so an epoch is the
fused position at the time it says. How gpsdr's fusion modes read:

  fusion mode        GGA quality  RMC status         mode ind.  GSA mode  satellites, DOPs
  GPS + DR, GPS      1 (2: DGPS)  A                  A (D)      3 (2)*    the receiver's**
  dead reckoning     6            --rmc-status-in-dr E          2         00, none
  initialising, or
  no position        0            V                  N          1         00, none

  *  2 while the altitude is held from the last fix.
  ** from gpsdr/sensor/gps/fix, while its last fix is under 2 s old; else empty.

Dead reckoning goes on being written through a tunnel: the pose keeps coming. With no
pose at all (gpsdrd stopped) nothing is written, as from a receiver without power.
RMC's status during dead reckoning: V is what NMEA 0183 2.3 and later require for any
mode but A and D; some software (gpsd 3.22 among them, see docs/CONSUMERS.md) then drops
the position, so A keeps it. `--gsa off` leaves GSA out altogether, for software that
reads GSA mode 2 as a lost fix.

--pty LINK creates a pseudo-terminal and a symlink LINK to its slave (/dev/pts/N): point
gpsd or any other software at LINK as at a serial GPS (`gpsd -n LINK`). The link is
removed on exit (SIGINT/SIGTERM); a stale symlink there from a killed run is replaced.
When nobody reads, the buffer fills and epochs are dropped (counted) rather than queued,
and what the reader writes (probes, commands) is read and ignored.

At 4800 baud (NMEA's own rate) one epoch of about 280 bytes fits once a second: choose
--baud for --rate on a real serial line (10 Hz needs 38400 or more).

On exit it prints on stderr: poses seen, epochs written, epochs dropped (no reader).";

/// Write the pose as NMEA 0183 (GGA, RMC, VTG, GSA) to a serial device or a pseudo-terminal.
#[derive(Debug, Args)]
#[command(after_help = AFTER_HELP)]
#[command(group(clap::ArgGroup::new("output").required(true).args(["device", "pty"])))]
pub struct NmeaOutArgs {
    /// Write to this serial device (e.g. /dev/ttyUSB0)
    #[arg(long, value_name = "PATH")]
    pub device: Option<PathBuf>,
    /// Create a pseudo-terminal and a symlink LINK to it, for other software to open
    #[arg(long, value_name = "LINK")]
    pub pty: Option<PathBuf>,
    /// Let this group (a name or a gid) read the pseudo-terminal: its slave becomes
    /// mode 0640 in that group. The bridge for readers that must not be on the bus
    /// (docs/SECURITY.md); this process must be a member of the group
    #[arg(long, value_name = "GROUP", requires = "pty")]
    pub pty_group: Option<String>,
    /// Once the pseudo-terminal exists, tell the gpsd whose control socket this is
    /// (`gpsd -F SOCKET`) to read it, afresh: a gpsd started with LINK follows a
    /// restarted nmea-out (a new pseudo-terminal) only so. Its answer is printed; a gpsd
    /// not there yet is asked again for 30 s, then a warning, never an error
    #[arg(long, value_name = "SOCKET", requires = "pty")]
    pub gpsd_control: Option<PathBuf>,
    /// Epochs per second, 1 to 10
    #[arg(long, value_name = "HZ", default_value_t = 1.0)]
    pub rate: f64,
    /// RMC status during dead reckoning: V (NMEA 0183 2.3 and later) or A (for software that drops V)
    #[arg(long, value_enum, value_name = "V|A", default_value_t = RmcStatusInDr::V)]
    pub rmc_status_in_dr: RmcStatusInDr,
    /// GSA sentences: on (mode 2, no satellites, during dead reckoning) or off (never sent)
    #[arg(long, value_enum, value_name = "on|off", default_value_t = OnOff::On)]
    pub gsa: OnOff,
    /// Baud rate of --device (ignored with --pty)
    #[arg(long, value_name = "BAUD", default_value_t = 115_200)]
    pub baud: u32,
    /// Report missed pose deadlines and dropped epochs on stderr as they happen
    #[arg(long, short)]
    pub verbose: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum OnOff {
    On,
    Off,
}

/// Bytes of one epoch, generously (four sentences of at most 82 characters).
const EPOCH_MAX_BYTES: f64 = 4.0 * 82.0;

#[derive(Debug, Default)]
struct Counts {
    poses: u64,
    epochs_written: u64,
    epochs_dropped: u64,
    bytes_from_reader: u64,
}

/// The port the arguments name, checked against the rate (a serial line's baud must
/// carry the epochs).
fn open_port(args: &NmeaOutArgs) -> anyhow::Result<NmeaPort> {
    if !(1.0..=10.0).contains(&args.rate) {
        bail!("--rate {} is outside 1 to 10 Hz", args.rate);
    }
    if args.device.is_some() && args.rate * EPOCH_MAX_BYTES * 10.0 > f64::from(args.baud) {
        bail!(
            "--rate {} Hz needs about {:.0} baud or more; --baud is {}",
            args.rate,
            args.rate * EPOCH_MAX_BYTES * 10.0,
            args.baud
        );
    }
    let port = match (&args.device, &args.pty) {
        (Some(path), _) => NmeaPort::device(path, args.baud)?,
        (None, Some(link)) => NmeaPort::pty(link)?,
        (None, None) => unreachable!("clap requires --device or --pty"),
    };
    if let Some(g) = &args.pty_group {
        let gid = crate::nmea::port::group_id(g)?;
        port.share_with_group(gid)
            .with_context(|| format!("--pty-group {g}"))?;
    }
    Ok(port)
}

/// Poses (and the receiver's fixes) to NMEA epochs on the port, at the cadence asked.
struct EpochWriter {
    port: NmeaPort,
    opts: EpochOptions,
    cadence: Cadence,
    receiver: Option<ReceiverInfo>,
    counts: Counts,
    verbose: bool,
}

impl EpochWriter {
    /// The receiver's latest fix, for the satellites and quality the epochs report.
    fn take_fixes(&mut self, fixes: &TopicSubscriber<GpsFixV1>) -> anyhow::Result<()> {
        while let Some(fix) = fixes.receive()? {
            if let Some(r) = ReceiverInfo::from_fix(&fix) {
                self.receiver = Some(r);
            }
        }
        Ok(())
    }

    /// Every queued pose; an epoch for those the cadence admits; then what the reader
    /// sent back is drained.
    fn write_poses(&mut self, poses: &TopicSubscriber<PoseV1>) -> anyhow::Result<()> {
        while let Some(pose) = poses.receive()? {
            self.counts.poses += 1;
            if !self.cadence.admits(&pose) {
                continue;
            }
            let text = epoch::sentences(&pose, self.receiver.as_ref(), &self.opts).concat();
            match self
                .port
                .write_epoch(text.as_bytes())
                .context("writing the sentences")?
            {
                WriteOutcome::Written => self.counts.epochs_written += 1,
                WriteOutcome::Dropped => {
                    self.counts.epochs_dropped += 1;
                    if self.verbose {
                        eprintln!("gpsdr nmea-out: epoch dropped: nobody reads");
                    }
                }
            }
        }
        let n = self
            .port
            .drain_input()
            .context("reading from the reader's side")?;
        self.counts.bytes_from_reader += n as u64;
        Ok(())
    }
}

pub fn run(bus: &BusConfig, args: &NmeaOutArgs) -> anyhow::Result<()> {
    let port = open_port(args)?;
    if let (Some(socket), Some(link)) = (&args.gpsd_control, &args.pty) {
        crate::nmea::gpsd_control::reattach_in_background(socket.clone(), link.clone());
    }
    let bus = Bus::open("gpsdr-nmea-out", bus).context("opening the bus")?;
    let poses = bus.subscriber(services::FUSION_POSE)?;
    let fixes = bus.subscriber(services::GPS_FIX)?;
    let waitset = WaitSetBuilder::new()
        .create::<ipc::Service>()
        .context("creating the WaitSet")?;
    let pose_guard = waitset
        .attach_deadline(poses.listener(), poses.spec().deadline)
        .context("attaching the pose listener")?;
    let fix_guard = waitset
        .attach_notification(fixes.listener())
        .context("attaching the GPS fix listener")?;
    eprintln!(
        "gpsdr nmea-out: writing to {} at {} Hz from {}",
        port.describe(),
        args.rate,
        poses.spec().name
    );
    let mut w = EpochWriter {
        port,
        opts: EpochOptions {
            rmc_status_in_dr: args.rmc_status_in_dr,
            gsa: args.gsa == OnOff::On,
        },
        cadence: Cadence::new(args.rate),
        receiver: None,
        counts: Counts::default(),
        verbose: args.verbose,
    };
    let mut failure: Option<anyhow::Error> = None;
    let mut silent = false;
    let mut on_wake = |id: WaitSetAttachmentId<ipc::Service>| {
        if id.has_event_from(&fix_guard) {
            fixes.take_events();
        }
        if id.has_event_from(&pose_guard) {
            poses.take_events();
        }
        if id.has_missed_deadline(&pose_guard) && !silent {
            silent = true;
            if args.verbose {
                eprintln!(
                    "gpsdr nmea-out: no pose for {} ms: nothing to write",
                    poses.spec().deadline.as_millis()
                );
            }
        }
        // Drain both on every wake-up: samples can be queued whatever woke us.
        let poses_before = w.counts.poses;
        let r = w.take_fixes(&fixes).and_then(|()| w.write_poses(&poses));
        if w.counts.poses > poses_before {
            silent = false;
        }
        match r {
            Ok(()) => CallbackProgression::Continue,
            Err(e) => {
                failure = Some(e);
                CallbackProgression::Stop
            }
        }
    };
    let result =
        wait_and_process_until_signal(&waitset, &mut on_wake).context("waiting on the WaitSet")?;
    let c = &w.counts;
    eprintln!(
        "gpsdr nmea-out: exit ({}): poses {}, epochs written {}, dropped {}, bytes from the reader {}",
        match result {
            WaitSetRunResult::TerminationRequest => "SIGTERM",
            WaitSetRunResult::Interrupt => "SIGINT",
            WaitSetRunResult::StopRequest => "error",
            WaitSetRunResult::AllEventsHandled => "done",
        },
        c.poses,
        c.epochs_written,
        c.epochs_dropped,
        c.bytes_from_reader
    );
    match failure {
        Some(e) => Err(e),
        None => Ok(()),
    }
}
