//! `gpsdr-bench replay`: `gpsdr replay` end to end (decoding, core, CSV out) on simulated
//! city drives of a few hours, generated in a temporary folder and removed after.

use std::fmt::Write as _;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

use crate::stats::median_f;
use anyhow::{Context, Result, bail};

pub struct ReplayOptions {
    /// This program, to simulate each drive in a child process: this one must stay small,
    /// since a spawned child's peak RSS (wait4) starts from its parent's peak.
    pub exe: PathBuf,
    pub hours: Vec<f64>,
    pub repeats: usize,
    pub gpsdr: PathBuf,
    pub work: PathBuf,
    pub seed: u64,
}

pub struct ReplayResult {
    pub hours: f64,
    pub duration_s: f64,
    pub sim_s: f64,
    pub frames: u64,
    pub poses: u64,
    pub walls_s: Vec<f64>,
    pub max_rss_kib: u64,
}

/// Wall time and peak RSS (`wait4`'s rusage) of one `gpsdr replay DIR --out /dev/null`.
fn timed_replay(gpsdr: &Path, dir: &Path) -> Result<(f64, u64)> {
    let t0 = Instant::now();
    let child = Command::new(gpsdr)
        .arg("replay")
        .arg(dir)
        .args(["--out", "/dev/null"])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .spawn()
        .with_context(|| format!("starting {}", gpsdr.display()))?;
    let mut status = 0;
    // SAFETY: rusage is plain data; wait4 reaps our own child and fills both.
    let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
    let rc = unsafe { libc::wait4(child.id() as libc::pid_t, &mut status, 0, &mut ru) };
    let wall = t0.elapsed().as_secs_f64();
    if rc < 0 || !libc::WIFEXITED(status) || libc::WEXITSTATUS(status) != 0 {
        bail!("gpsdr replay {} failed (status {status})", dir.display());
    }
    Ok((wall, ru.ru_maxrss as u64))
}

/// Poses written by `gpsdr replay DIR` (CSV rows), untimed; also warms the page cache.
fn count_poses(gpsdr: &Path, dir: &Path) -> Result<u64> {
    let mut child = Command::new(gpsdr)
        .arg("replay")
        .arg(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .spawn()?;
    let mut out = child.stdout.take().context("stdout")?;
    let mut buf = vec![0u8; 1 << 16];
    let mut lines = 0u64;
    loop {
        let n = out.read(&mut buf)?;
        if n == 0 {
            break;
        }
        lines += buf[..n].iter().filter(|&&b| b == b'\n').count() as u64;
    }
    if !child.wait()?.success() {
        bail!("gpsdr replay {} failed", dir.display());
    }
    Ok(lines.saturating_sub(1))
}

/// Frames in a candump log, streamed (this process must stay small: see `exe`).
fn count_frames(can_log: &Path) -> Result<u64> {
    use std::io::BufRead;
    let f = std::fs::File::open(can_log).with_context(|| format!("{}", can_log.display()))?;
    let mut r = std::io::BufReader::with_capacity(1 << 16, f);
    let mut line = Vec::with_capacity(128);
    let mut n = 0;
    loop {
        line.clear();
        if r.read_until(b'\n', &mut line)? == 0 {
            return Ok(n);
        }
        n += u64::from(line.first() == Some(&b'('));
    }
}

pub fn run(o: &ReplayOptions) -> Result<Vec<ReplayResult>> {
    let mut out = Vec::new();
    for &h in &o.hours {
        let dir = o.work.join(format!("city-{h}h"));
        let t0 = Instant::now();
        let status = Command::new(&o.exe)
            .args([
                "city",
                "--seconds",
                &(h * 3600.0).to_string(),
                "--seed",
                &o.seed.to_string(),
                "--out",
            ])
            .arg(&dir)
            .stdout(Stdio::null())
            .status()?;
        if !status.success() {
            bail!("simulating the {h} h drive failed");
        }
        let sim_s = t0.elapsed().as_secs_f64();
        let drive_s = h * 3600.0;
        let result = (|| -> Result<ReplayResult> {
            let frames = count_frames(&dir.join("can.log"))?;
            let poses = count_poses(&o.gpsdr, &dir)?;
            let mut walls_s = Vec::new();
            let mut max_rss_kib = 0;
            for _ in 0..o.repeats {
                let (w, rss) = timed_replay(&o.gpsdr, &dir)?;
                walls_s.push(w);
                max_rss_kib = max_rss_kib.max(rss);
            }
            Ok(ReplayResult {
                hours: h,
                duration_s: drive_s,
                sim_s,
                frames,
                poses,
                walls_s,
                max_rss_kib,
            })
        })();
        let _ = std::fs::remove_dir_all(&dir);
        let r = result?;
        eprintln!("{} h: {} poses, walls {:?} s", r.hours, r.poses, r.walls_s);
        out.push(r);
    }
    Ok(out)
}

pub fn report(results: &[ReplayResult]) -> String {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "| drive | frames (per s) | poses | sim | replay walls | median | poses/s | x real time | s per drive hour | peak RSS |"
    );
    let _ = writeln!(t, "|---|---|---|---|---|---|---|---|---|---|");
    for r in results {
        let med = median_f(&mut r.walls_s.clone());
        let walls: Vec<String> = r.walls_s.iter().map(|w| format!("{w:.2}")).collect();
        let _ = writeln!(
            t,
            "| {} h ({:.0} s) | {:.2} M ({:.0}) | {:.2} M | {:.1} s | {} s | {:.2} s | {:.2} M | {:.0} x | {:.3} s | {:.1} MiB |",
            r.hours,
            r.duration_s,
            r.frames as f64 / 1e6,
            r.frames as f64 / r.duration_s,
            r.poses as f64 / 1e6,
            r.sim_s,
            walls.join(", "),
            med,
            r.poses as f64 / med / 1e6,
            r.duration_s / med,
            med / (r.duration_s / 3600.0),
            r.max_rss_kib as f64 / 1024.0
        );
    }
    if let Some(first) = results.first() {
        let base = median_f(&mut first.walls_s.clone()) / first.duration_s;
        let ratios: Vec<String> = results
            .iter()
            .map(|r| {
                format!(
                    "{} h {:.2}",
                    r.hours,
                    median_f(&mut r.walls_s.clone()) / r.duration_s / base
                )
            })
            .collect();
        let _ = writeln!(
            t,
            "\nCost per drive second relative to the {} h drive (1.00 = linear): {}",
            first.hours,
            ratios.join(", ")
        );
    }
    t
}
