//! `gpsdr-bench replay`: `gpsdr replay` end to end (decoding, core, CSV out) on simulated
//! city drives of a few hours, generated in a temporary folder and removed after.

use std::fmt::Write as _;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use gpsdr_sim::Car;

use crate::long_city;
use crate::stats::median_f;

pub struct ReplayOptions {
    pub hours: Vec<f64>,
    pub repeats: usize,
    pub gpsdr: PathBuf,
    pub work: PathBuf,
    pub seed: u64,
    pub car: Car,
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

fn count_frames(can_log: &Path) -> Result<u64> {
    let text = std::fs::read(can_log).with_context(|| format!("{}", can_log.display()))?;
    Ok(text
        .split(|&b| b == b'\n')
        .filter(|l| l.first() == Some(&b'('))
        .count() as u64)
}

pub fn run(o: &ReplayOptions) -> Result<Vec<ReplayResult>> {
    let mut out = Vec::new();
    for &h in &o.hours {
        let dir = o.work.join(format!("city-{h}h"));
        let t0 = Instant::now();
        let drive = long_city::write(h * 3600.0, o.seed, o.car, &dir)?;
        let sim_s = t0.elapsed().as_secs_f64();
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
                duration_s: drive.duration_s,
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
