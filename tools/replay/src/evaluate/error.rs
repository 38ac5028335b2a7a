//! Why an evaluation or its report failed.

use std::path::PathBuf;

use thiserror::Error;

/// Why [`super::eval_drive`], a demo run or the report page failed (the decoding
/// errors boxed: they are large, and rare).
#[derive(Debug, Error)]
pub enum EvalError {
    #[error("opening {}", dir.display())]
    Open {
        dir: PathBuf,
        #[source]
        source: Box<gpsdr_decode::drive_folder::DriveError>,
    },
    /// Reading truth.csv.
    #[error(transparent)]
    Truth(Box<gpsdr_decode::drive_folder::DriveError>),
    #[error("{}: no truth.csv, nothing to evaluate against", dir.display())]
    NoTruth { dir: PathBuf },
    #[error("replaying {}", dir.display())]
    Replay {
        dir: PathBuf,
        #[source]
        source: Box<crate::ReplayError>,
    },
    #[error("the outage lies outside the drive's truth: choose another --outage")]
    OutageOutsideTruth,
    #[error("plotting {name}: {message}")]
    Plot { name: String, message: String },
    #[error("{what} {}", path.display())]
    Io {
        what: &'static str,
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

impl EvalError {
    /// A failed plot `name` (plotters' errors are boxed and not `Send`: kept as text).
    pub fn plot(name: impl Into<String>, e: impl std::fmt::Display) -> Self {
        EvalError::Plot {
            name: name.into(),
            message: e.to_string(),
        }
    }

    pub(crate) fn io(
        what: &'static str,
        path: &std::path::Path,
    ) -> impl FnOnce(std::io::Error) -> Self {
        let path = path.to_path_buf();
        move |source| EvalError::Io { what, path, source }
    }
}
