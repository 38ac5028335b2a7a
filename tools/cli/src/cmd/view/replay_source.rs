//! The replay source: a drive folder through `gpsdr replay`'s code path (the decoder
//! and the core), or a `gpsdrd --record` folder through the daemon's feeder, paced on
//! the drive's clock, into the hub.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::Context;
use gpsdr_daemon::convert::{InputAges, pose_message};
use gpsdr_daemon::record::Recording;
use gpsdr_decode::drive_folder::DriveFolder;
use gpsdr_ipc_types::{GyroSampleV1, PoseV1};
use gpsdr_replay::{Outage, ReplayOptions, replay};
use serde_json::{Value, json};

use super::hub::Hub;
use crate::cmd::replay::{ModeArg, options};

pub struct ReplaySource {
    pub dir: PathBuf,
    /// Times real time; 0: as fast as the core runs.
    pub speed: f64,
    pub outages: Vec<Outage>,
}

/// Sleeps until a pose's time of validity is due on the wall clock.
struct Pacer {
    speed: f64,
    start: Instant,
    t0_ns: Option<i64>,
}

impl Pacer {
    fn wait(&mut self, t_ns: i64) {
        if self.speed <= 0.0 {
            return;
        }
        let t0 = *self.t0_ns.get_or_insert(t_ns);
        let drive_s = (t_ns - t0).max(0) as f64 * 1e-9;
        let due = self.start + Duration::from_secs_f64(drive_s / self.speed);
        let now = Instant::now();
        if due > now {
            std::thread::sleep(due - now);
        }
    }
}

impl ReplaySource {
    pub fn is_recording(&self) -> bool {
        Recording::is_recording(&self.dir)
    }

    /// What the page shows as the source.
    pub fn describe(&self) -> Value {
        json!({
            "kind": if self.is_recording() { "recording" } else { "drive folder" },
            "dir": self.dir.display().to_string(),
            "speed": self.speed,
        })
    }

    /// Checks what can be checked before serving (the replay starts only with the first
    /// browser): the folder opens as one of the two kinds.
    pub fn check(&self) -> anyhow::Result<()> {
        let d = &self.dir;
        if !d.is_dir() {
            anyhow::bail!("{}: not a folder", d.display());
        }
        if !self.is_recording() {
            DriveFolder::open(d).with_context(|| format!("opening {}", d.display()))?;
            return Ok(());
        }
        if !self.outages.is_empty() {
            anyhow::bail!(
                "{} is a gpsdrd recording: it replays what the daemon's core was fed, so \
                 --outage does not apply",
                d.display()
            );
        }
        Recording::open(d).with_context(|| format!("opening {}", d.display()))?;
        Ok(())
    }

    /// Waits for the first browser, then plays the folder into the hub; returns the
    /// number of poses.
    pub fn run(&self, hub: &Hub) -> anyhow::Result<u64> {
        while !hub.has_had_client() {
            std::thread::sleep(Duration::from_millis(50));
        }
        let start = Instant::now();
        let mut pacer = Pacer {
            speed: self.speed,
            start,
            t0_ns: None,
        };
        let mut offer = |p: &PoseV1| {
            pacer.wait(p.header.t_valid_ns);
            hub.offer_pose(p);
        };
        let poses = if self.is_recording() {
            play_recording(&self.dir, &mut offer)?
        } else {
            let mpp = ReplayOptions::default().metres_per_pulse;
            let opts = options(ModeArg::MotionAided, &self.outages, None, mpp);
            // The drive folder has no daemon: no input ages, no silent-sensor flags.
            let (gyro, ages) = (GyroSampleV1::default(), InputAges::default());
            replay(&self.dir, &opts, |p| offer(&pose_message(p, &gyro, &ages)))
                .with_context(|| format!("replaying {}", self.dir.display()))?
                .poses
        };
        let wall_s = start.elapsed().as_secs_f64();
        hub.offer_end(json!({ "poses": poses, "wall_s": wall_s }));
        eprintln!(
            "gpsdr view: replay done, {poses} poses in {wall_s:.1} s; serving until SIGINT or SIGTERM"
        );
        Ok(poses)
    }

    /// [`Self::run`] on a thread of its own.
    pub fn spawn(
        self,
        hub: Arc<Hub>,
    ) -> anyhow::Result<std::thread::JoinHandle<anyhow::Result<u64>>> {
        std::thread::Builder::new()
            .name("view-replay".into())
            .spawn(move || self.run(&hub))
            .context("starting the replay thread")
    }
}

fn play_recording(dir: &Path, offer: &mut impl FnMut(&PoseV1)) -> anyhow::Result<u64> {
    let rec = Recording::open(dir).with_context(|| format!("opening {}", dir.display()))?;
    let summary = rec
        .replay(offer)
        .with_context(|| format!("replaying {}", dir.display()))?;
    Ok(summary.poses)
}
