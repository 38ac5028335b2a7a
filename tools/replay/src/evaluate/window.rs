//! One evaluated window without GPS, in both modes: its kind, its errors, and the
//! calibration at its ends.

use serde::Serialize;

use crate::eval::{LoopClosure, OutageReport, TruthCalibration};

/// What kind of window a GPS gap is. The names (`outage`, `tunnel`, `underground`) are
/// the ones of scenario.toml's zones, and what the text, the JSON, the CSV and the
/// report's file names show; the order (by name) is the table's.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum WindowKind {
    /// A software cut (`--outage`, or a scenario's `outage` zone).
    Outage,
    /// A tunnel of the drive: the receiver itself has no fix.
    Tunnel,
    /// An underground section (a car park): no fix, and loops to close.
    Underground,
}

impl WindowKind {
    pub const fn as_str(self) -> &'static str {
        match self {
            WindowKind::Outage => "outage",
            WindowKind::Tunnel => "tunnel",
            WindowKind::Underground => "underground",
        }
    }

    /// The kind of a scenario zone named `name`; `None` for a zone that is no window.
    pub fn from_zone(name: &str) -> Option<Self> {
        match name {
            "outage" => Some(WindowKind::Outage),
            "tunnel" => Some(WindowKind::Tunnel),
            "underground" => Some(WindowKind::Underground),
            _ => None,
        }
    }
}

impl std::fmt::Display for WindowKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.as_str())
    }
}

/// One evaluated window in every mode (the committed JSON schema, docs/FORMATS.md).
#[derive(Clone, Debug, Serialize)]
pub struct Window {
    pub kind: WindowKind,
    pub motion_aided: OutageReport,
    pub conventional: OutageReport,
    /// The naive reference ([`super::EvalMode::Naive`]).
    pub naive: OutageReport,
    /// Motion-aided, smoothed by the fixed-interval smoother (`--smooth`): the same
    /// window of the same run, corrected by the whole drive.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub smoothed: Option<OutageReport>,
    /// Underground sections: loop closure per mode.
    pub loop_closure: Option<[Option<LoopClosure>; 3]>,
    /// The calibration at the window's start, per mode, and the truth's.
    pub at_entry: [TruthCalibration; 3],
    pub truth_at_entry: TruthCalibration,
    /// The same at the window's end.
    pub at_exit: [TruthCalibration; 3],
    pub truth_at_exit: TruthCalibration,
}

impl Window {
    /// The window's figures in mode `m` (0 motion-aided, 1 conventional, 2 naive, as
    /// [`super::MODES`]).
    pub fn report(&self, m: usize) -> &OutageReport {
        match m {
            0 => &self.motion_aided,
            1 => &self.conventional,
            _ => &self.naive,
        }
    }
}

/// The kinds of the windows, each once, sorted.
pub fn window_kinds(windows: &[&Window]) -> Vec<WindowKind> {
    let mut kinds: Vec<WindowKind> = windows.iter().map(|w| w.kind).collect();
    kinds.sort_unstable();
    kinds.dedup();
    kinds
}
