//! `gpsdr-bench latency`: the layouts, run one after another (interleaved, each at least
//! twice), each in its own processes and on its own bus, measured in one window of
//! `duration_s` at real time (100 Hz gyro). See docs/PERFORMANCE.md.
//!
//! A layout is publisher -> middle -> N subscribers, every one a process:
//!
//! | name | transport | middle |
//! |---|---|---|
//! | `relay` | iceoryx2 | the bare relay (`relay_iox`: iceoryx2 only, the floor) |
//! | `gpsdrd` | iceoryx2 | the real `gpsdrd` binary |
//! | `uds-relay` | Unix seqpacket | the bare relay over sockets |
//! | `uds-gpsdr` | Unix seqpacket | gpsdr's merge + core over sockets (`relay_uds`) |
//! | `can-gpsdrd` | iceoryx2 | `gpsdrd`, fed by the real sensor readers: `gpsdr-can --replay` and `gpsdr-gps --replay` at real time instead of the bench's publisher |
//! | `kernel-gpsdrd` | iceoryx2 | `gpsdrd`, fed by a live `gpsdr-can` reading the drive's frames from a Unix socket (`interface = "unix:PATH"`, kernel receive stamps; the bench sends them) and `gpsdr-gps --replay`; latency from the frame's kernel stamp to the pose |
//!
//! and `stall` is the spinning stall meter alone.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{Context, Result, bail};

use crate::clock::{mono_ns, s_to_ns, sleep_until};
use crate::procs::Proc;
use crate::procstat::{self, ProcSample};
use crate::records::{self, Record};
use crate::stall::{self, StallReport};
use crate::stats::{Summary, fmt_ns, median_f, summarize};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Middle {
    Relay,
    Gpsdrd,
    UdsRelay,
    UdsGpsdr,
    /// gpsdrd with `gpsdr-can --replay` and `gpsdr-gps --replay` as the publishers.
    CanGpsdrd,
    /// gpsdrd with a live `gpsdr-can` reading the drive's frames from a Unix socket
    /// (kernel receive stamps) and `gpsdr-gps --replay`; latency from the kernel stamp.
    KernelGpsdrd,
}

impl Middle {
    pub fn name(self) -> &'static str {
        match self {
            Middle::Relay => "relay",
            Middle::Gpsdrd => "gpsdrd",
            Middle::UdsRelay => "uds-relay",
            Middle::UdsGpsdr => "uds-gpsdr",
            Middle::CanGpsdrd => "can-gpsdrd",
            Middle::KernelGpsdrd => "kernel-gpsdrd",
        }
    }

    fn uds(self) -> bool {
        matches!(self, Middle::UdsRelay | Middle::UdsGpsdr)
    }

    fn gpsdrd(self) -> bool {
        matches!(
            self,
            Middle::Gpsdrd | Middle::CanGpsdrd | Middle::KernelGpsdrd
        )
    }

    /// Fed by the real sensor readers (no bench publisher, no per-sample records).
    fn real_readers(self) -> bool {
        matches!(self, Middle::CanGpsdrd | Middle::KernelGpsdrd)
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunKind {
    Layout { middle: Middle, subs: usize },
    Stall,
}

impl RunKind {
    pub fn label(&self) -> String {
        match self {
            RunKind::Layout { middle, subs } => format!("{}:{subs}", middle.name()),
            RunKind::Stall => "stall".into(),
        }
    }
}

/// `relay`, `gpsdrd:8`, `uds-gpsdr:3`, `stall`, ... (subscribers default to 1).
pub fn parse_kind(s: &str) -> Result<RunKind> {
    if s == "stall" {
        return Ok(RunKind::Stall);
    }
    let (name, subs) = match s.split_once(':') {
        Some((n, k)) => (
            n,
            k.parse::<usize>()
                .with_context(|| format!("{s:?}: subscribers must be a number"))?,
        ),
        None => (s, 1),
    };
    let middle = match name {
        "relay" => Middle::Relay,
        "gpsdrd" => Middle::Gpsdrd,
        "uds-relay" => Middle::UdsRelay,
        "uds-gpsdr" => Middle::UdsGpsdr,
        "can-gpsdrd" => Middle::CanGpsdrd,
        "kernel-gpsdrd" => Middle::KernelGpsdrd,
        _ => bail!(
            "unknown layout {name:?}: relay, gpsdrd, uds-relay, uds-gpsdr, can-gpsdrd, kernel-gpsdrd or stall"
        ),
    };
    // The pose service takes 8 subscribers (the table), and the relay's hello queue 16.
    if !(1..=8).contains(&subs) {
        bail!("{s:?}: 1 to 8 subscribers");
    }
    Ok(RunKind::Layout { middle, subs })
}

pub struct LatencyOptions {
    pub kinds: Vec<RunKind>,
    pub repeats: usize,
    pub duration_s: f64,
    pub warmup_s: f64,
    pub prime_s: f64,
    pub prime_speed: f64,
    /// How long gpsdrd's CPU is watched with no input, after the publisher left.
    pub idle_s: f64,
    pub drive: PathBuf,
    pub exe: PathBuf,
    pub gpsdrd: PathBuf,
    pub work: PathBuf,
}

/// One process's share of a run.
#[derive(Clone, Debug)]
pub struct ProcFigures {
    pub role: String,
    pub cpu_share: f64,
    pub cpu_ns: u64,
    pub hwm_kib: u64,
    pub end: ProcSample,
}

#[derive(Clone, Debug)]
pub struct LayoutResult {
    pub kind: RunKind,
    pub round: usize,
    pub load: String,
    /// Gyro publish time to pose arrival, every subscriber pooled, window only.
    pub latency: Vec<i64>,
    /// Per gyro sample, the last of the subscribers to get its pose.
    pub last_of_n: Vec<i64>,
    pub per_sub_p50: Vec<i64>,
    /// The publisher's wake-up lateness against its absolute deadlines (window).
    pub lateness: Vec<i64>,
    /// How long the publisher's send (and notify) call took, per gyro sample (window).
    pub send_call: Vec<i64>,
    pub gyro_published: u64,
    pub gyro_in_window: u64,
    /// Per subscriber: gyro samples published in the window without a pose.
    pub lost: Vec<i64>,
    /// Per subscriber: gyro samples published minus poses received, whole run (the
    /// primed start included).
    pub lost_run: Vec<i64>,
    /// Per subscriber: jumps in the pose sequence numbers.
    pub seq_gaps: Vec<u64>,
    pub procs: Vec<ProcFigures>,
    /// The middle process's CPU share with no input (gpsdrd only).
    pub idle_cpu_share: Option<f64>,
}

pub enum RunResult {
    Layout(Box<LayoutResult>),
    Stall {
        round: usize,
        load: String,
        report: StallReport,
    },
}

fn s(v: impl ToString) -> String {
    v.to_string()
}

fn gpsdrd_config(dir: &Path, drive: &Path) -> Result<PathBuf> {
    let p = dir.join("gpsdrd.toml");
    let text = format!(
        "# gpsdr-bench: live order, no calibration file.\n[vehicle]\nid = \"bench\"\nmapping = {:?}\n\n[calibration]\npath = \"\"\n",
        drive.join("mapping.toml").display().to_string()
    );
    std::fs::write(&p, text)?;
    Ok(p)
}

/// Removes a run's iceoryx2 files (its root directory and its shm segments).
fn remove_bus(prefix: &str, root: &Path) {
    let _ = std::fs::remove_dir_all(root);
    if let Ok(d) = std::fs::read_dir("/dev/shm") {
        for e in d.flatten() {
            if e.file_name().to_string_lossy().starts_with(prefix) {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
}

fn run_layout(
    o: &LatencyOptions,
    k: usize,
    round: usize,
    middle: Middle,
    n_subs: usize,
) -> Result<LayoutResult> {
    let dir = o
        .work
        .join(format!("run-{k:02}-{}-{n_subs}", middle.name()));
    std::fs::create_dir_all(&dir)?;
    let prefix = format!("gb{}r{k}_", std::process::id());
    let root = dir.join("iox2");
    let sock = dir.join("relay.sock");
    let bus_args = vec![
        s("--iox2-prefix"),
        prefix.clone(),
        s("--iox2-root"),
        root.display().to_string(),
    ];
    let result = (|| -> Result<LayoutResult> {
        let role = |r: &str| vec![s("role"), s(r)];
        let mut mid = match middle {
            Middle::Relay => {
                let mut a = role("relay-iox");
                a.extend(bus_args.clone());
                Proc::spawn("relay", &o.exe, &a, &dir)?
            }
            Middle::Gpsdrd | Middle::CanGpsdrd | Middle::KernelGpsdrd => {
                let cfg = gpsdrd_config(&dir, &o.drive)?;
                let mut a = vec![s("-c"), cfg.display().to_string()];
                a.extend(bus_args.clone());
                Proc::spawn("gpsdrd", &o.gpsdrd, &a, &dir)?
            }
            Middle::UdsRelay | Middle::UdsGpsdr => {
                let mut a = role("relay-uds");
                a.extend([s("--socket"), sock.display().to_string()]);
                if middle == Middle::UdsGpsdr {
                    a.extend([
                        s("--mapping"),
                        o.drive.join("mapping.toml").display().to_string(),
                    ]);
                }
                Proc::spawn(middle.name(), &o.exe, &a, &dir)?
            }
        };
        let setup = Duration::from_secs(30);
        if middle.gpsdrd() {
            mid.wait_line("gpsdrd started", true, setup)?;
        } else {
            mid.wait_line("ready", false, setup)?;
        }
        let total_s = o.prime_s + o.warmup_s + o.duration_s + 1.0;
        let capacity = (total_s * 110.0) as usize + 1_000;
        let mut subs = Vec::new();
        for i in 0..n_subs {
            let mut a = role("sub");
            if middle.uds() {
                a.extend([s("--socket"), sock.display().to_string()]);
            } else {
                a.extend(bus_args.clone());
                a.extend([s("--name"), format!("bench-sub-{i}")]);
            }
            if middle == Middle::KernelGpsdrd {
                a.push(s("--from-receive"));
            }
            a.extend([
                s("--capacity"),
                s(capacity),
                s("--out"),
                dir.join(format!("sub-{i}.bin")).display().to_string(),
            ]);
            subs.push(Proc::spawn(&format!("sub-{i}"), &o.exe, &a, &dir)?);
        }
        for p in &mut subs {
            p.wait_line("ready", false, setup)?;
        }
        let (mut publisher, sensors, t_a, t_b) = if middle == Middle::CanGpsdrd {
            let (can, gps, t_a, t_b) = spawn_sensor_replays(o, &dir, &bus_args)?;
            (can, vec![gps], t_a, t_b)
        } else if middle == Middle::KernelGpsdrd {
            let (can, others, t_a, t_b) = spawn_kernel_readers(o, &dir, &bus_args)?;
            (can, others, t_a, t_b)
        } else {
            let mut a = role("pub");
            if middle.uds() {
                a.extend([s("--socket"), sock.display().to_string()]);
            } else {
                a.extend(bus_args.clone());
            }
            a.extend([
                s("--drive"),
                o.drive.display().to_string(),
                s("--prime-s"),
                s(o.prime_s),
                s("--prime-speed"),
                s(o.prime_speed),
                s("--warmup-s"),
                s(o.warmup_s),
                s("--duration-s"),
                s(o.duration_s),
                s("--out"),
                dir.join("pub.bin").display().to_string(),
            ]);
            let mut publisher = Proc::spawn("publisher", &o.exe, &a, &dir)?;
            let line = publisher.wait_line("window ", false, setup)?;
            let w: Vec<i64> = line
                .split_whitespace()
                .skip(1)
                .filter_map(|v| v.parse().ok())
                .collect();
            let [t_a, t_b] = w[..] else {
                bail!("the publisher's window line {line:?}");
            };
            (publisher, Vec::new(), t_a, t_b)
        };
        let pids: Vec<(String, u32)> = std::iter::once((s("publisher"), publisher.pid()))
            .chain(sensors.iter().map(|p| (p.name.clone(), p.pid())))
            .chain(std::iter::once((mid.name.clone(), mid.pid())))
            .chain(subs.iter().map(|p| (p.name.clone(), p.pid())))
            .collect();
        sleep_until(t_a);
        let start: Vec<Option<ProcSample>> =
            pids.iter().map(|(_, p)| procstat::sample(*p)).collect();
        let load = procstat::loadavg();
        sleep_until(t_b);
        let end: Vec<Option<ProcSample>> = pids.iter().map(|(_, p)| procstat::sample(*p)).collect();
        let window_ns = t_b - t_a;
        if middle.real_readers() {
            // The replays would play the whole drive: stop them after the window (the
            // frame sender of kernel-gpsdrd ends by itself just after it).
            sleep_until(t_b + 500_000_000);
            publisher.terminate()?;
            for mut p in sensors {
                if p.name != "can-frames" {
                    p.terminate()?;
                }
                p.wait_ok(Duration::from_secs(30))?;
            }
        }
        publisher.wait_ok(Duration::from_secs(30))?;
        let mut idle_cpu_share = None;
        if middle.gpsdrd() {
            // After the publisher's departure has been handled.
            sleep_until(mono_ns() + 1_000_000_000);
            let idle_ns = s_to_ns(o.idle_s);
            let a0 = procstat::sample(mid.pid());
            let t0 = mono_ns();
            sleep_until(t0 + idle_ns);
            let a1 = procstat::sample(mid.pid());
            let t1 = mono_ns();
            if let (Some(a0), Some(a1)) = (a0, a1) {
                idle_cpu_share = Some((a1.cpu_ns - a0.cpu_ns) as f64 / (t1 - t0) as f64);
            }
            mid.terminate()?;
        }
        mid.wait_ok(Duration::from_secs(20))?;
        for p in &mut subs {
            if p.wait_ok(Duration::from_secs(10)).is_err() {
                p.terminate()?;
                p.wait_ok(Duration::from_secs(10))?;
            }
        }
        let gyro_published = if middle.real_readers() {
            // gpsdr-can's exit line: `replay exit (stopped): frames=.. gyro=N ..`.
            publisher
                .stderr_text()
                .lines()
                .chain(publisher.stdout_text().lines())
                .filter(|l| l.contains("exit"))
                .find_map(|l| l.split_whitespace().find_map(|w| w.strip_prefix("gyro=")))
                .and_then(|v| v.parse::<u64>().ok())
                .context("gpsdr-can's exit line (gyro=)")?
        } else {
            publisher
                .stdout_text()
                .lines()
                .find_map(|l| l.strip_prefix("done gyro="))
                .and_then(|r| r.split_whitespace().next())
                .and_then(|v| v.parse::<u64>().ok())
                .context("the publisher's count")?
        };

        let mut procs = Vec::new();
        for (i, (role, _)) in pids.iter().enumerate() {
            if let (Some(a), Some(b)) = (start[i], end[i]) {
                procs.push(ProcFigures {
                    role: role.clone(),
                    cpu_ns: b.cpu_ns - a.cpu_ns,
                    cpu_share: (b.cpu_ns - a.cpu_ns) as f64 / window_ns as f64,
                    hwm_kib: b.hwm_kib,
                    end: b,
                });
            }
        }
        // gpsdr-can keeps no records: no lateness or send-call figures, and the window's
        // gyro samples are not known one by one (lost: the whole run's count only).
        let pub_log = if middle.real_readers() {
            Vec::new()
        } else {
            records::read(&dir.join("pub.bin"))?
        };
        let lateness: Vec<i64> = pub_log.iter().map(|r| r[1] - r[0]).collect();
        let send_call: Vec<i64> = pub_log.iter().map(|r| r[3] - r[1]).collect();
        let in_window = |r: &Record| (t_a..t_b).contains(&r[0]);
        let mut latency = Vec::new();
        let mut per_sub_p50 = Vec::new();
        let mut lost = Vec::new();
        let mut lost_run = Vec::new();
        let window_gyro: std::collections::BTreeSet<i64> = pub_log.iter().map(|r| r[2]).collect();
        let mut seq_gaps = Vec::new();
        let mut by_gyro: std::collections::BTreeMap<i64, (usize, i64)> = Default::default();
        for i in 0..n_subs {
            let log = records::read(&dir.join(format!("sub-{i}.bin")))?;
            lost_run.push(gyro_published as i64 - log.len() as i64);
            let got: std::collections::BTreeSet<i64> = log.iter().map(|r| r[3]).collect();
            lost.push(if middle.real_readers() {
                gyro_published as i64 - log.len() as i64
            } else {
                window_gyro.difference(&got).count() as i64
            });
            let mut gaps = u64::from(log.first().is_some_and(|r| r[2] != 0));
            gaps += log.windows(2).filter(|w| w[1][2] != w[0][2] + 1).count() as u64;
            seq_gaps.push(gaps);
            let mut mine: Vec<i64> = log
                .iter()
                .filter(|r| in_window(r))
                .map(|r| r[1] - r[0])
                .collect();
            for r in log.iter().filter(|r| in_window(r)) {
                let e = by_gyro.entry(r[3]).or_insert((0, i64::MIN));
                e.0 += 1;
                e.1 = e.1.max(r[1] - r[0]);
            }
            latency.extend_from_slice(&mine);
            per_sub_p50.push(summarize(&mut mine).map_or(0, |s| s.p50));
        }
        let last_of_n = by_gyro
            .values()
            .filter(|(n, _)| *n == n_subs)
            .map(|(_, m)| *m)
            .collect();
        if latency.is_empty() {
            bail!("no pose arrived in the window");
        }
        Ok(LayoutResult {
            kind: RunKind::Layout {
                middle,
                subs: n_subs,
            },
            round,
            load,
            latency,
            last_of_n,
            per_sub_p50,
            gyro_in_window: if middle.real_readers() {
                by_gyro.len() as u64
            } else {
                lateness.len() as u64
            },
            lateness,
            send_call,
            gyro_published,
            lost,
            lost_run,
            seq_gaps,
            procs,
            idle_cpu_share,
        })
    })();
    remove_bus(&prefix, &root);
    result.with_context(|| format!("run {k} ({}:{n_subs})", middle.name()))
}

/// `gpsdr-can --replay` and `gpsdr-gps --replay` of the drive at real time, from its
/// start, on the run's bus (the binaries next to gpsdrd). The window opens after
/// `warmup_s` plus 5 s (start-up and the core's initialisation) and lasts `duration_s`.
fn spawn_sensor_replays(
    o: &LatencyOptions,
    dir: &Path,
    bus_args: &[String],
) -> Result<(Proc, Proc, i64, i64)> {
    let bin = |name: &str| o.gpsdrd.with_file_name(name);
    let can_cfg = dir.join("gpsdr-can.toml");
    std::fs::write(
        &can_cfg,
        format!(
            "[can]\nmapping = {:?}\n",
            o.drive.join("mapping.toml").display().to_string()
        ),
    )?;
    let mut a = vec![s("-c"), can_cfg.display().to_string()];
    a.extend(bus_args.iter().cloned());
    a.extend([
        s("--replay"),
        o.drive.join("can.log").display().to_string(),
        s("--speed"),
        s(1),
    ]);
    let t0 = mono_ns();
    let can = Proc::spawn("gpsdr-can", &bin("gpsdr-can"), &a, dir)?;
    let gps = spawn_gps_replay(o, dir, bus_args)?;
    let t_a = t0 + s_to_ns(o.warmup_s + 5.0);
    Ok((can, gps, t_a, t_a + s_to_ns(o.duration_s)))
}

/// `gpsdr-gps --replay` of the drive's gps.tnmea at real time on the run's bus.
fn spawn_gps_replay(o: &LatencyOptions, dir: &Path, bus_args: &[String]) -> Result<Proc> {
    let mut a: Vec<String> = bus_args.to_vec();
    a.extend([
        s("--replay"),
        o.drive.join("gps.tnmea").display().to_string(),
        s("--speed"),
        s(1),
    ]);
    Proc::spawn("gpsdr-gps", &o.gpsdrd.with_file_name("gpsdr-gps"), &a, dir)
}

/// A live `gpsdr-can` on a Unix socket (`interface = "unix:PATH"`), the bench's frame
/// sender writing the drive's can.log to it at real time from its start, and
/// `gpsdr-gps --replay`; the window as in [`spawn_sensor_replays`].
fn spawn_kernel_readers(
    o: &LatencyOptions,
    dir: &Path,
    bus_args: &[String],
) -> Result<(Proc, Vec<Proc>, i64, i64)> {
    let bin = |name: &str| o.gpsdrd.with_file_name(name);
    let sock = dir.join("can.sock");
    let can_cfg = dir.join("gpsdr-can.toml");
    std::fs::write(
        &can_cfg,
        format!(
            "[can]\ninterface = \"unix:{}\"\nmapping = {:?}\n",
            sock.display(),
            o.drive.join("mapping.toml").display().to_string()
        ),
    )?;
    let mut a = vec![s("-c"), can_cfg.display().to_string()];
    a.extend(bus_args.iter().cloned());
    let t0 = mono_ns();
    let can = Proc::spawn("gpsdr-can", &bin("gpsdr-can"), &a, dir)?;
    let t_a = t0 + s_to_ns(o.warmup_s + 5.0);
    let for_s = o.warmup_s + 5.0 + o.duration_s + 0.5;
    let frames = Proc::spawn(
        "can-frames",
        &o.exe,
        &[
            s("role"),
            s("can-frames"),
            s("--socket"),
            sock.display().to_string(),
            s("--drive"),
            o.drive.display().to_string(),
            s("--for-s"),
            s(for_s),
        ],
        dir,
    )?;
    let gps = spawn_gps_replay(o, dir, bus_args)?;
    Ok((can, vec![frames, gps], t_a, t_a + s_to_ns(o.duration_s)))
}

/// Every kind, `repeats` rounds, in order (so the kinds interleave); prints a line per run.
pub fn run_all(o: &LatencyOptions) -> Result<Vec<RunResult>> {
    let mut out = Vec::new();
    let mut k = 0;
    for round in 0..o.repeats {
        for kind in &o.kinds {
            k += 1;
            let r = match *kind {
                RunKind::Stall => {
                    let load = procstat::loadavg();
                    RunResult::Stall {
                        round,
                        load,
                        report: stall::measure(s_to_ns(o.duration_s)),
                    }
                }
                RunKind::Layout { middle, subs } => {
                    RunResult::Layout(Box::new(run_layout(o, k, round, middle, subs)?))
                }
            };
            eprintln!("{}", one_line(&r));
            out.push(r);
        }
    }
    Ok(out)
}

fn one_line(r: &RunResult) -> String {
    match r {
        RunResult::Stall {
            round,
            report,
            load,
        } => format!(
            "round {round} stall: lost {:.2} %, max {} (load {load})",
            report.lost_fraction() * 100.0,
            fmt_ns(report.max())
        ),
        RunResult::Layout(l) => {
            let s = summarize(&mut l.latency.clone()).unwrap_or_default();
            format!(
                "round {} {}: p50 {} p99 {} max {} lost {:?} (load {})",
                l.round,
                l.kind.label(),
                fmt_ns(s.p50),
                fmt_ns(s.p99),
                fmt_ns(s.max),
                l.lost,
                l.load
            )
        }
    }
}

fn row(s: &Summary) -> String {
    format!(
        "{} | {} | {} | {} | {}",
        fmt_ns(s.p50),
        fmt_ns(s.p90),
        fmt_ns(s.p99),
        fmt_ns(s.p999),
        fmt_ns(s.max)
    )
}

fn layouts(results: &[RunResult]) -> impl Iterator<Item = &LayoutResult> {
    results.iter().filter_map(|r| match r {
        RunResult::Layout(l) => Some(&**l),
        RunResult::Stall { .. } => None,
    })
}

fn pooled(results: &[RunResult], kind: RunKind) -> Option<Summary> {
    let mut all: Vec<i64> = layouts(results)
        .filter(|l| l.kind == kind)
        .flat_map(|l| l.latency.iter().copied())
        .collect();
    summarize(&mut all)
}

fn mib(kib: u64) -> String {
    format!("{:.1}", kib as f64 / 1024.0)
}

/// The report, as Markdown tables.
pub fn report(o: &LatencyOptions, results: &[RunResult]) -> String {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "{} s windows (after {} s of the drive at {}x and {} s of warm-up), {} round(s), load average at each window's start in the run table.\n",
        o.duration_s, o.prime_s, o.prime_speed, o.warmup_s, o.repeats
    );
    let _ = writeln!(
        t,
        "Latency: the gyro sample's publish time to the pose's arrival in the subscriber process, every subscriber pooled (kernel-gpsdrd: from the gyro frame's kernel receive stamp, the pose's receive time).\n"
    );
    let _ = writeln!(
        t,
        "| round | layout | poses in window | p50 | p90 | p99 | p99.9 | max | lost in window (whole run) | p50 per subscriber | publisher late p50 / p99 / max | send call p50 / p99 | load |"
    );
    let _ = writeln!(t, "|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for l in layouts(results) {
        let s = summarize(&mut l.latency.clone()).unwrap_or_default();
        let late = summarize(&mut l.lateness.clone()).unwrap_or_default();
        let send = summarize(&mut l.send_call.clone()).unwrap_or_default();
        let lost: i64 = l.lost.iter().sum();
        let gaps: u64 = l.seq_gaps.iter().sum();
        let _ = writeln!(
            t,
            "| {} | {} | {} | {} | {} ({} of {}){} | {} | {} | {} | {} |",
            l.round,
            l.kind.label(),
            s.n,
            row(&s),
            lost,
            l.lost_run.iter().sum::<i64>(),
            l.gyro_published * l.lost.len() as u64,
            if gaps > 0 {
                format!(" ({gaps} seq gaps)")
            } else {
                String::new()
            },
            l.per_sub_p50
                .iter()
                .map(|&v| fmt_ns(v))
                .collect::<Vec<_>>()
                .join(", "),
            if l.lateness.is_empty() {
                "- (gpsdr-can)".into()
            } else {
                format!(
                    "{} / {} / {}",
                    fmt_ns(late.p50),
                    fmt_ns(late.p99),
                    fmt_ns(late.max)
                )
            },
            if l.send_call.is_empty() {
                "-".into()
            } else {
                format!("{} / {}", fmt_ns(send.p50), fmt_ns(send.p99))
            },
            l.load
        );
    }
    let mut kinds: Vec<RunKind> = Vec::new();
    for l in layouts(results) {
        if !kinds.contains(&l.kind) {
            kinds.push(l.kind);
        }
    }
    let _ = writeln!(t, "\nAll rounds pooled:\n");
    let _ = writeln!(
        t,
        "| layout | runs | poses | p50 | p90 | p99 | p99.9 | max | last of N p50 / p99 | lost |"
    );
    let _ = writeln!(t, "|---|---|---|---|---|---|---|---|---|---|");
    for &k in &kinds {
        let runs: Vec<&LayoutResult> = layouts(results).filter(|l| l.kind == k).collect();
        let Some(s) = pooled(results, k) else {
            continue;
        };
        let mut last: Vec<i64> = runs
            .iter()
            .flat_map(|l| l.last_of_n.iter().copied())
            .collect();
        let last = summarize(&mut last).unwrap_or_default();
        let lost: i64 = runs.iter().flat_map(|l| l.lost.iter()).sum();
        let _ = writeln!(
            t,
            "| {} | {} | {} | {} | {} / {} | {} |",
            k.label(),
            runs.len(),
            s.n,
            row(&s),
            fmt_ns(last.p50),
            fmt_ns(last.p99),
            lost
        );
    }

    // Ratios within each round (the same minutes of the same machine), then pooled.
    let ratio_pairs = [
        (Middle::Gpsdrd, Middle::Relay, "gpsdrd / relay"),
        (Middle::UdsGpsdr, Middle::UdsRelay, "uds-gpsdr / uds-relay"),
        (Middle::Relay, Middle::UdsRelay, "relay / uds-relay"),
        (Middle::Gpsdrd, Middle::UdsGpsdr, "gpsdrd / uds-gpsdr"),
        (Middle::CanGpsdrd, Middle::Gpsdrd, "can-gpsdrd / gpsdrd"),
        (
            Middle::KernelGpsdrd,
            Middle::CanGpsdrd,
            "kernel-gpsdrd / can-gpsdrd",
        ),
    ];
    let mut ratio_text = String::new();
    for subs in [1usize, 3, 8] {
        for (a, b, name) in ratio_pairs {
            let ka = RunKind::Layout { middle: a, subs };
            let kb = RunKind::Layout { middle: b, subs };
            let (Some(pa), Some(pb)) = (pooled(results, ka), pooled(results, kb)) else {
                continue;
            };
            let mut per_round = Vec::new();
            for round in 0..o.repeats {
                let get = |k: RunKind| {
                    layouts(results)
                        .find(|l| l.kind == k && l.round == round)
                        .and_then(|l| summarize(&mut l.latency.clone()))
                };
                if let (Some(x), Some(y)) = (get(ka), get(kb)) {
                    per_round.push(format!(
                        "{:.2} / {:.2}",
                        x.p50 as f64 / y.p50 as f64,
                        x.p90 as f64 / y.p90 as f64
                    ));
                }
            }
            let _ = writeln!(
                ratio_text,
                "| {name} ({subs} sub) | {:.2} | {:.2} | {:.2} | {} |",
                pa.p50 as f64 / pb.p50 as f64,
                pa.p90 as f64 / pb.p90 as f64,
                pa.p99 as f64 / pb.p99 as f64,
                per_round.join("; ")
            );
        }
    }
    if !ratio_text.is_empty() {
        let _ = writeln!(
            t,
            "\nRatios (pooled p50, p90, p99; then p50 / p90 round by round):\n"
        );
        let _ = writeln!(t, "| ratio | p50 | p90 | p99 | per round |");
        let _ = writeln!(t, "|---|---|---|---|---|");
        t.push_str(&ratio_text);
    }

    let stalls: Vec<(usize, &String, &StallReport)> = results
        .iter()
        .filter_map(|r| match r {
            RunResult::Stall {
                round,
                load,
                report,
            } => Some((*round, load, report)),
            RunResult::Layout(_) => None,
        })
        .collect();
    if !stalls.is_empty() {
        let _ = writeln!(
            t,
            "\nThe machine's own stalls (one spinning thread, {} s each; the wait an event at a random instant would see from them):\n",
            o.duration_s
        );
        let _ = writeln!(
            t,
            "| round | time lost | gaps > 1 ms | gaps > 10 ms | max gap | wait p99 | wait p99.9 | load |"
        );
        let _ = writeln!(t, "|---|---|---|---|---|---|---|---|");
        for (round, load, r) in stalls {
            let _ = writeln!(
                t,
                "| {round} | {:.2} % | {} | {} | {} | {} | {} | {load} |",
                r.lost_fraction() * 100.0,
                r.count_over(1_000_000),
                r.count_over(10_000_000),
                fmt_ns(r.max()),
                fmt_ns(r.residual_quantile(0.99)),
                fmt_ns(r.residual_quantile(0.999)),
            );
        }
    }

    let _ = writeln!(
        t,
        "\nCPU (share of one core over the window, and per gyro message) and peak RSS (VmHWM), per process:\n"
    );
    let _ = writeln!(
        t,
        "| round | layout | publisher | middle | subscribers (each, mean) | all, per message | peak RSS MiB pub / middle / sub (max) | middle RSS at end anon / file / shmem MiB | middle idle |"
    );
    let _ = writeln!(t, "|---|---|---|---|---|---|---|---|---|");
    for l in layouts(results) {
        let find = |name: &str| l.procs.iter().find(|p| p.role == name);
        let mid_name = match l.kind {
            RunKind::Layout { middle, .. } if middle.gpsdrd() => "gpsdrd",
            RunKind::Layout { middle, .. } => middle.name(),
            RunKind::Stall => "",
        };
        let subs: Vec<&ProcFigures> = l
            .procs
            .iter()
            .filter(|p| p.role.starts_with("sub-"))
            .collect();
        let sub_share = subs.iter().map(|p| p.cpu_share).sum::<f64>() / subs.len().max(1) as f64;
        let all_ns: u64 = l.procs.iter().map(|p| p.cpu_ns).sum();
        let per_msg = all_ns as f64 / l.gyro_in_window.max(1) as f64;
        let pct = |p: Option<&ProcFigures>| {
            p.map_or("-".into(), |p| format!("{:.2} %", p.cpu_share * 100.0))
        };
        let _ = writeln!(
            t,
            "| {} | {} | {} | {} | {:.2} % | {:.1} us | {} / {} / {} | {} | {} |",
            l.round,
            l.kind.label(),
            pct(find("publisher")),
            pct(find(mid_name)),
            sub_share * 100.0,
            per_msg / 1e3,
            find("publisher").map_or("-".into(), |p| mib(p.hwm_kib)),
            find(mid_name).map_or("-".into(), |p| mib(p.hwm_kib)),
            mib(subs.iter().map(|p| p.hwm_kib).max().unwrap_or(0)),
            find(mid_name).map_or("-".into(), |p| format!(
                "{} / {} / {}",
                mib(p.end.rss_anon_kib),
                mib(p.end.rss_file_kib),
                mib(p.end.rss_shmem_kib)
            )),
            l.idle_cpu_share
                .map_or("-".into(), |x| format!("{:.3} %", x * 100.0)),
        );
    }

    let _ = writeln!(t, "\nTargets (pooled figures of this run):\n");
    let g1 = RunKind::Layout {
        middle: Middle::Gpsdrd,
        subs: 1,
    };
    let r1 = RunKind::Layout {
        middle: Middle::Relay,
        subs: 1,
    };
    if let (Some(g), Some(r)) = (pooled(results, g1), pooled(results, r1)) {
        let verdict = |ok: bool| if ok { "met" } else { "NOT met" };
        let a = g.p50 as f64 / r.p50 as f64;
        let b = g.p90 as f64 / r.p90 as f64;
        let _ = writeln!(
            t,
            "- gpsdrd within 1.5x the bare relay at p50 ({a:.2}x) and p90 ({b:.2}x): {}",
            verdict(a <= 1.5 && b <= 1.5)
        );
        let _ = writeln!(
            t,
            "- gpsdrd p50 <= 0.2 ms ({}): {}",
            fmt_ns(g.p50),
            verdict(g.p50 <= 200_000)
        );
        let _ = writeln!(
            t,
            "- gpsdrd p99 < 15 ms ({}): {}",
            fmt_ns(g.p99),
            verdict(g.p99 < 15_000_000)
        );
    }
    let lost: i64 = layouts(results)
        .flat_map(|l| l.lost.iter())
        .map(|v| v.abs())
        .sum();
    let gaps: u64 = layouts(results).flat_map(|l| l.seq_gaps.iter()).sum();
    let _ = writeln!(
        t,
        "- no pose lost at 100 Hz (every layout, every subscriber, the windows): {} lost, {} pose sequence gaps: {}",
        lost,
        gaps,
        if lost == 0 && gaps == 0 {
            "met"
        } else {
            "NOT met"
        }
    );
    let mut shares = Vec::new();
    let mut rss_max = 0u64;
    for l in layouts(results).filter(|l| l.kind == g1) {
        shares.push(l.procs.iter().map(|p| p.cpu_share).sum::<f64>());
        rss_max = rss_max.max(l.procs.iter().map(|p| p.hwm_kib).max().unwrap_or(0));
    }
    if !shares.is_empty() {
        let m = median_f(&mut shares.clone());
        let _ = writeln!(
            t,
            "- publisher + gpsdrd + subscriber under 2 % of one core (median of runs {:.2} %): {}",
            m * 100.0,
            if m < 0.02 { "met" } else { "NOT met" }
        );
        let _ = writeln!(
            t,
            "- each process under 20 MiB peak RSS (largest {} MiB): {}",
            mib(rss_max),
            if rss_max < 20 * 1024 {
                "met"
            } else {
                "NOT met"
            }
        );
    }
    let idle: Vec<f64> = layouts(results).filter_map(|l| l.idle_cpu_share).collect();
    if !idle.is_empty() {
        let worst = idle.iter().copied().fold(0.0, f64::max);
        let _ = writeln!(
            t,
            "- no busy polling: gpsdrd with no input used at most {:.3} % of a core over {} s: {}",
            worst * 100.0,
            o.idle_s,
            if worst < 0.005 { "met" } else { "NOT met" }
        );
    }
    t
}
