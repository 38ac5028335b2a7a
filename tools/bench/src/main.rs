//! `gpsdr-bench`: gpsdr's benchmarks (docs/PERFORMANCE.md has the figures and commands).
//!
//! - `latency`: publisher -> middle -> subscribers at 100 Hz, every part its own process:
//!   the bare iceoryx2 relay (the floor), `gpsdrd`, the same two over Unix sockets, and
//!   the machine's own stalls; interleaved rounds; latency percentiles, lost poses, CPU
//!   and peak RSS of each process from /proc. `--fanout` runs 1, 3 and 8 subscribers.
//! - `replay`: `gpsdr replay` on simulated city drives of 1, 2 and 4 hours.
//! - `city`: writes such a drive folder.
//!
//! The role processes (`gpsdr-bench role ...`) are started by `latency` itself.

mod bytes;
mod can_frames;
mod clock;
mod iox;
mod latency;
mod long_city;
mod procs;
mod procstat;
mod publisher;
mod records;
mod relay_iox;
mod relay_uds;
mod replay_scaling;
mod stall;
mod stats;
mod subscriber;
mod uds;

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};

use crate::latency::{LatencyOptions, RunKind, parse_kind};

/// gpsdr's benchmarks: latency, fan-out, CPU and memory at 100 Hz; replay throughput.
#[derive(Parser, Debug)]
#[command(name = "gpsdr-bench", version)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

const DEFAULT_LAYOUTS: &str = "relay,gpsdrd,uds-relay,uds-gpsdr,stall";
const FANOUT_LAYOUTS: &str =
    "relay:1,uds-relay:1,relay:3,uds-relay:3,relay:8,uds-relay:8,gpsdrd:8,uds-gpsdr:8";

#[derive(Subcommand, Debug)]
enum Cmd {
    /// Latency at 100 Hz: layouts interleaved, each its own processes and bus.
    ///
    /// Layouts (publisher -> middle -> N subscribers, every one a process; `NAME:N` for
    /// N subscribers, default 1): `relay` (a bare iceoryx2 relay, the floor), `gpsdrd` (the
    /// real daemon), `uds-relay` (the bare relay over Unix seqpacket sockets, epoll),
    /// `uds-gpsdr` (gpsdr's merge and core over Unix sockets), `can-gpsdrd` (gpsdrd fed by
    /// `gpsdr-can --replay` and `gpsdr-gps --replay` of the drive at real time from its
    /// start, the binaries next to gpsdrd; no priming), `kernel-gpsdrd` (the same with a
    /// live gpsdr-can reading the drive's frames from a Unix socket, timed from the
    /// frames' kernel receive stamps), `stall` (a spinning thread
    /// measuring the machine's own stalls, alone). The publisher sends a simulated city
    /// drive (seed 1; `--car`) at real time after priming the core with its first seconds.
    /// Prints Markdown tables: per run, pooled, ratios, stalls, CPU and RSS, targets.
    Latency {
        /// Comma-separated layouts, run in this order every round.
        #[arg(long, default_value = DEFAULT_LAYOUTS)]
        layouts: String,
        /// The fan-out set instead: relay and uds-relay with 1, 3 and 8 subscribers, gpsdrd and uds-gpsdr with 8.
        #[arg(long, conflicts_with = "layouts")]
        fanout: bool,
        /// Rounds (every layout once per round).
        #[arg(long, default_value_t = 2)]
        repeats: usize,
        /// Measurement window of each run, seconds of real time.
        #[arg(long, default_value_t = 30.0)]
        duration_s: f64,
        /// Real time before the window opens, seconds.
        #[arg(long, default_value_t = 1.0)]
        warmup_s: f64,
        /// Seconds of the drive's start published fast, so the window sees a moving car.
        #[arg(long, default_value_t = 25.0)]
        prime_s: f64,
        /// Times real time for the primed start.
        #[arg(long, default_value_t = 20.0)]
        prime_speed: f64,
        /// gpsdrd's CPU with no input is watched this long after each run, seconds.
        #[arg(long, default_value_t = 2.0)]
        idle_s: f64,
        /// A drive folder to publish (default: a simulated city drive of the length needed).
        #[arg(long)]
        drive: Option<PathBuf>,
        /// The simulated drive's car: hyundai (ESP12 yaw rate at 100 Hz, wheel pulses at
        /// 50 Hz) or toyota (the RAV4's bus: KINEMATICS yaw rate at 83 Hz, wheel speeds).
        #[arg(long, default_value = "hyundai", value_parser = ["hyundai", "toyota"])]
        car: String,
        /// The gpsdrd binary (default: next to this one).
        #[arg(long)]
        gpsdrd: Option<PathBuf>,
        /// Working folder (default: a new one under /tmp, removed afterwards).
        #[arg(long)]
        work: Option<PathBuf>,
        /// Keep the working folder (role logs and records).
        #[arg(long)]
        keep: bool,
        /// Also write the report to this file.
        #[arg(long)]
        report: Option<PathBuf>,
        /// A quick run (about 30 s) that only checks that every layout works: 3 s windows after 5 s
        /// of the drive at 5x, one round, gpsdrd also with 3 subscribers; no pass mark on the figures.
        #[arg(long)]
        smoke: bool,
    },
    /// `gpsdr replay` end to end on simulated city drives of the given lengths.
    Replay {
        /// Drive lengths, hours, comma-separated.
        #[arg(long, default_value = "1,2,4")]
        hours: String,
        /// Timed replays of each drive (after one untimed pass that counts the poses).
        #[arg(long, default_value_t = 3)]
        repeats: usize,
        /// The gpsdr binary (default: next to this one).
        #[arg(long)]
        gpsdr: Option<PathBuf>,
        /// Working folder (default: a new one under /tmp, removed afterwards).
        #[arg(long)]
        work: Option<PathBuf>,
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// Write a simulated city drive of any length (the city scenario driven again and again).
    City {
        #[arg(long)]
        seconds: f64,
        #[arg(long)]
        out: PathBuf,
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// A process of a latency layout (started by `latency`).
    #[command(hide = true)]
    Role {
        #[command(subcommand)]
        role: Role,
    },
}

#[derive(clap::Args, Debug, Clone)]
struct Endpoint {
    /// The relay's Unix socket (Unix-socket layouts).
    #[arg(long)]
    socket: Option<PathBuf>,
    /// iceoryx2 prefix and root (iceoryx2 layouts).
    #[arg(long)]
    iox2_prefix: Option<String>,
    #[arg(long)]
    iox2_root: Option<String>,
}

impl Endpoint {
    fn iox(&self) -> Option<(&str, &str)> {
        Some((self.iox2_prefix.as_deref()?, self.iox2_root.as_deref()?))
    }
}

#[derive(Subcommand, Debug)]
enum Role {
    Pub {
        #[command(flatten)]
        at: Endpoint,
        #[arg(long)]
        drive: PathBuf,
        #[arg(long)]
        prime_s: f64,
        #[arg(long)]
        prime_speed: f64,
        #[arg(long)]
        warmup_s: f64,
        #[arg(long)]
        duration_s: f64,
        #[arg(long)]
        out: PathBuf,
    },
    Sub {
        #[command(flatten)]
        at: Endpoint,
        #[arg(long, default_value = "bench-sub")]
        name: String,
        #[arg(long)]
        capacity: usize,
        #[arg(long)]
        out: PathBuf,
        /// Measure from the pose's receive time (the gyro frame's kernel stamp) instead
        /// of the gyro sample's publish time.
        #[arg(long)]
        from_receive: bool,
    },
    RelayIox {
        #[command(flatten)]
        at: Endpoint,
    },
    /// The drive's can.log as `struct can_frame` datagrams to gpsdr-can's Unix socket.
    CanFrames {
        #[arg(long)]
        socket: PathBuf,
        #[arg(long)]
        drive: PathBuf,
        /// Seconds of the log to send, from its start.
        #[arg(long)]
        for_s: f64,
    },
    RelayUds {
        #[arg(long)]
        socket: PathBuf,
        /// Run gpsdr's merge and core with this mapping (else the bare relay).
        #[arg(long)]
        mapping: Option<PathBuf>,
    },
}

fn next_to_me(name: &str) -> Result<PathBuf> {
    let me = std::env::current_exe().context("finding this program")?;
    let p = me.with_file_name(name);
    if !p.is_file() {
        bail!(
            "{} not found next to {}: build it with the same profile (e.g. cargo build --release -p gpsdr-daemon -p gpsdr-cli), or pass its path",
            name,
            me.display()
        );
    }
    Ok(p)
}

/// A working folder: the given one, or a new one under /tmp (removed by the guard).
struct Work {
    path: PathBuf,
    remove: bool,
}

impl Work {
    fn new(given: Option<PathBuf>, keep: bool) -> Result<Work> {
        let (path, fresh) = match given {
            Some(p) => (p, false),
            None => (
                std::env::temp_dir().join(format!("gpsdr-bench-{}", std::process::id())),
                true,
            ),
        };
        std::fs::create_dir_all(&path).with_context(|| format!("{}", path.display()))?;
        Ok(Work {
            path,
            remove: fresh && !keep,
        })
    }
}

impl Drop for Work {
    fn drop(&mut self) {
        if self.remove {
            let _ = std::fs::remove_dir_all(&self.path);
        } else {
            eprintln!("gpsdr-bench: kept {}", self.path.display());
        }
    }
}

fn write_report(text: &str, file: Option<&Path>) -> Result<()> {
    print!("{text}");
    if let Some(f) = file {
        std::fs::write(f, text).with_context(|| format!("{}", f.display()))?;
    }
    Ok(())
}

fn main() -> Result<()> {
    match Cli::parse().cmd {
        Cmd::Latency {
            layouts,
            fanout,
            mut repeats,
            mut duration_s,
            mut warmup_s,
            mut prime_s,
            mut prime_speed,
            mut idle_s,
            drive,
            car,
            gpsdrd,
            work,
            keep,
            report,
            smoke,
        } => {
            let mut list = if fanout {
                FANOUT_LAYOUTS.to_owned()
            } else {
                layouts
            };
            if smoke {
                duration_s = 3.0;
                repeats = 1;
                idle_s = 0.5;
                prime_s = 5.0;
                prime_speed = 5.0;
                warmup_s = 0.5;
                list = format!("{DEFAULT_LAYOUTS},gpsdrd:3");
            }
            if !(duration_s > 0.0 && prime_speed > 0.0 && prime_s >= 0.0 && warmup_s >= 0.0) {
                bail!(
                    "--duration-s and --prime-speed must be positive, --prime-s and --warmup-s not negative"
                );
            }
            if repeats == 0 {
                bail!("--repeats must be at least 1");
            }
            let kinds: Vec<RunKind> = list
                .split(',')
                .map(|s| parse_kind(s.trim()))
                .collect::<Result<_>>()?;
            let work = Work::new(work, keep)?;
            let exe = std::env::current_exe()?;
            let gpsdrd = match gpsdrd {
                Some(p) => p,
                None => next_to_me("gpsdrd")?,
            };
            let drive = match drive {
                Some(d) => d,
                None => {
                    let d = work.path.join("drive");
                    let secs = prime_s + warmup_s + duration_s + 10.0;
                    eprintln!("gpsdr-bench: simulating {secs:.0} s of city driving");
                    let car = if car == "toyota" {
                        gpsdr_sim::Car::Toyota
                    } else {
                        gpsdr_sim::Car::Hyundai
                    };
                    long_city::write(secs, 1, car, &d)?;
                    d
                }
            };
            let o = LatencyOptions {
                kinds,
                repeats,
                duration_s,
                warmup_s,
                prime_s,
                prime_speed,
                idle_s,
                drive,
                exe,
                gpsdrd,
                work: work.path.clone(),
            };
            eprintln!(
                "gpsdr-bench: {} run(s) of {duration_s} s; load average {}",
                o.kinds.len() * repeats,
                procstat::loadavg()
            );
            let results = latency::run_all(&o)?;
            write_report(&latency::report(&o, &results), report.as_deref())?;
            if smoke {
                println!(
                    "smoke: every layout ran and delivered poses (no pass mark on the figures)"
                );
            }
            Ok(())
        }
        Cmd::Replay {
            hours,
            repeats,
            gpsdr,
            work,
            seed,
        } => {
            let hours: Vec<f64> = hours
                .split(',')
                .map(|h| {
                    h.trim()
                        .parse::<f64>()
                        .with_context(|| format!("--hours {h:?}"))
                })
                .collect::<Result<_>>()?;
            if hours.iter().any(|&h| h.is_nan() || h <= 0.0) || repeats == 0 {
                bail!("--hours must be positive and --repeats at least 1");
            }
            let work = Work::new(work, false)?;
            let o = replay_scaling::ReplayOptions {
                exe: std::env::current_exe()?,
                hours,
                repeats,
                gpsdr: match gpsdr {
                    Some(p) => p,
                    None => next_to_me("gpsdr")?,
                },
                work: work.path.clone(),
                seed,
            };
            eprintln!("gpsdr-bench: load average {}", procstat::loadavg());
            let r = replay_scaling::run(&o)?;
            write_report(&replay_scaling::report(&r), None)?;
            eprintln!("gpsdr-bench: load average {}", procstat::loadavg());
            Ok(())
        }
        Cmd::City { seconds, out, seed } => {
            let d = long_city::write(seconds, seed, gpsdr_sim::Car::Toyota, &out)?;
            println!(
                "{}: {:.0} s of city driving, {} yaw-rate samples",
                out.display(),
                d.duration_s,
                d.yaw_rate_samples
            );
            Ok(())
        }
        Cmd::Role { role } => run_role(role),
    }
}

fn run_role(role: Role) -> Result<()> {
    match role {
        Role::Pub {
            at,
            drive,
            prime_s,
            prime_speed,
            warmup_s,
            duration_s,
            out,
        } => {
            let sink = match (&at.socket, at.iox()) {
                (Some(s), _) => publisher::Sink::uds(s)?,
                (None, Some((p, r))) => publisher::Sink::iox(p, r)?,
                (None, None) => bail!("--socket or --iox2-prefix and --iox2-root"),
            };
            let o = publisher::PubOptions {
                drive,
                prime_s,
                prime_speed,
                warmup_s,
                duration_s,
                tail_s: 0.5,
                out,
            };
            publisher::run(sink, &o)
        }
        Role::Sub {
            at,
            name,
            capacity,
            out,
            from_receive,
        } => match (&at.socket, at.iox()) {
            (Some(s), _) => subscriber::run_uds(s, capacity, &out),
            (None, Some((p, r))) => subscriber::run_iox(p, r, &name, capacity, &out, from_receive),
            (None, None) => bail!("--socket or --iox2-prefix and --iox2-root"),
        },
        Role::RelayIox { at } => {
            let (p, r) = at.iox().context("--iox2-prefix and --iox2-root")?;
            relay_iox::run(p, r)
        }
        Role::RelayUds { socket, mapping } => relay_uds::run(&socket, mapping.as_deref()),
        Role::CanFrames {
            socket,
            drive,
            for_s,
        } => can_frames::run(&socket, &drive, for_s),
    }
}
