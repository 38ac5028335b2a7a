//! The fixed-interval smoother on a drive folder (`gpsdr replay --smooth`, `gpsdr eval
//! --smooth`): the joint filter runs forwards once, logging what it did
//! ([`gpsdr_fusion::joint::smoother`]); the log is smoothed backwards; the drive runs
//! forwards again (it is deterministic, so the poses are the same ones) and every pose
//! is corrected as it comes. Only the log and one correction per pose are held, never
//! the poses: memory grows with the drive's length by about 50 MB per hour
//! (docs/PERFORMANCE.md).

use std::path::Path;
use std::time::Instant;

use gpsdr_fusion::Pose;
use gpsdr_fusion::config::Estimator;

use crate::replay::{Smoothing, replay_with};
use crate::{ReplayError, ReplayOptions, ReplaySummary};

/// What the smoother cost.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SmoothStats {
    /// The log's and the corrections' bytes at their largest.
    pub bytes: usize,
    /// Wall time of the forward pass, the backward pass and the corrected pass, s.
    pub forward_s: f64,
    pub backward_s: f64,
    pub corrected_s: f64,
}

/// Replays `dir` with the joint estimator (whatever `opts.estimator` says), smoothed:
/// `on_pose` sees every pose once, corrected by the whole drive.
pub fn replay_smoothed(
    dir: &Path,
    opts: &ReplayOptions,
    on_pose: impl FnMut(&Pose),
) -> Result<(ReplaySummary, SmoothStats), ReplayError> {
    let opts = ReplayOptions {
        estimator: Estimator::Joint,
        ..opts.clone()
    };
    let t = Instant::now();
    let (_, log) = replay_with(dir, &opts, Smoothing::Record, |_| {})?;
    let log = log.ok_or(ReplayError::SmoothingNeedsJoint)?;
    let forward_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let track = log.smooth();
    let backward_s = t.elapsed().as_secs_f64();
    let bytes = log.bytes() + track.bytes();
    drop(log);
    let t = Instant::now();
    let (summary, _) = replay_with(dir, &opts, Smoothing::Apply(&track), on_pose)?;
    Ok((
        summary,
        SmoothStats {
            bytes,
            forward_s,
            backward_s,
            corrected_s: t.elapsed().as_secs_f64(),
        },
    ))
}
