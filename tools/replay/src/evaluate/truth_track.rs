//! A drive's truth, opened for evaluation: the rows, interpolated ([`Truth`]), and the
//! origin of the plots' east/north grid.

use std::path::{Path, PathBuf};

use gpsdr_decode::drive_folder::DriveFolder;
use gpsdr_fusion::geodesy::Geodetic;

use super::EvalError;
use crate::eval::{Truth, geo};

/// A drive folder and its truth.
pub struct DriveTruth {
    pub dir: PathBuf,
    pub folder: DriveFolder,
    pub truth: Truth,
    /// The first truth row (height 0): "0 m" of the plots (0, 0 without rows).
    pub origin: Geodetic,
    /// Every truth position, in time order (heights 0), kept every `every_s` seconds.
    pub track: Vec<Geodetic>,
}

impl DriveTruth {
    /// Opens `dir` and reads its truth.csv ([`EvalError::NoTruth`] without one); the
    /// track keeps a truth row when at least `every_s` has passed since the last kept
    /// (0: every row).
    pub fn open(dir: &Path, every_s: f64) -> Result<Self, EvalError> {
        let folder = DriveFolder::open(dir).map_err(|source| EvalError::Open {
            dir: dir.to_path_buf(),
            source: Box::new(source),
        })?;
        let Some(rows) = folder.truth().map_err(|e| EvalError::Truth(Box::new(e)))? else {
            return Err(EvalError::NoTruth {
                dir: dir.to_path_buf(),
            });
        };
        let origin = rows.first().map_or(
            Geodetic {
                lat_deg: 0.0,
                lon_deg: 0.0,
                h_m: 0.0,
            },
            geo,
        );
        let mut last = f64::NEG_INFINITY;
        let track = rows
            .iter()
            .filter(|r| {
                let keep = every_s <= 0.0 || r.t_s - last >= every_s - 1e-9;
                if keep {
                    last = r.t_s;
                }
                keep
            })
            .map(geo)
            .collect();
        Ok(DriveTruth {
            dir: dir.to_path_buf(),
            folder,
            truth: Truth::new(rows),
            origin,
            track,
        })
    }
}
