//! The per-mode replay loop: one run of the core on a drive, its poses sampled
//! against the truth.

use std::path::Path;

use gpsdr_fusion::{AidingMode, Pose};

use super::EvalError;
use crate::eval::{Collector, Sample, Truth};
use crate::{ReplayOptions, ReplaySummary, replay};

/// The modes compared, in the order of every per-mode array (`[aided, conventional]`).
pub const MODES: [AidingMode; 2] = AidingMode::ALL;

/// The modes' names in text, the table's `mode` column and the plots' legends.
pub const MODE_NAMES: [&str; 2] = [MODES[0].name(), MODES[1].name()];

/// One run against the truth: the evaluation samples (at most one per 0.1 s) and the
/// replay's summary.
pub struct AgainstTruth {
    pub samples: Vec<Sample>,
    pub summary: ReplaySummary,
}

/// Replays `dir` with `opts`, collecting evaluation samples against `truth`; every
/// pose is also handed to `also` (a tracer, a track for the plots).
pub fn replay_against_truth(
    dir: &Path,
    truth: &Truth,
    opts: &ReplayOptions,
    mut also: impl FnMut(&Pose),
) -> Result<AgainstTruth, EvalError> {
    let mut c = Collector::new(truth);
    let summary = replay(dir, opts, |p| {
        c.push(p);
        also(p);
    })
    .map_err(|source| EvalError::Replay {
        dir: dir.to_path_buf(),
        source: Box::new(source),
    })?;
    Ok(AgainstTruth {
        samples: c.samples,
        summary,
    })
}
