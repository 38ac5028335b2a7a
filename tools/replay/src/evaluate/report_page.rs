//! The evaluation's report, `DIR/index.html` and its plots, built drive by drive.

use std::path::{Path, PathBuf};

use super::distribution::distribution_section;
use super::drive_section::drive_section;
use super::html::{rows_html, write_eval_page};
use super::{DriveEval, EvalError, Row, Window};

/// A report being written: each drive's plots as it is evaluated, the page at the end.
pub struct ReportWriter {
    out: PathBuf,
    drives: usize,
    sections: String,
}

impl ReportWriter {
    /// Creates the folder `out`.
    pub fn create(out: &Path) -> Result<Self, EvalError> {
        std::fs::create_dir_all(out).map_err(EvalError::io("creating", out))?;
        Ok(ReportWriter {
            out: out.to_path_buf(),
            drives: 0,
            sections: String::new(),
        })
    }

    /// Writes the next drive's plots (`d0-track.svg`, `d1-...`) and keeps its section.
    pub fn add_drive(&mut self, e: &DriveEval) -> Result<(), EvalError> {
        let prefix = format!("d{}-", self.drives);
        self.sections
            .push_str(&drive_section(e, &self.out, &prefix)?);
        self.drives += 1;
        Ok(())
    }

    /// Writes the distributions over all `windows` and the page, titled `title`, with
    /// the percentile table `rows`; returns the page's path.
    pub fn finish(
        self,
        title: &str,
        rows: &[Row],
        windows: &[&Window],
    ) -> Result<PathBuf, EvalError> {
        let table = rows_html(rows) + &distribution_section(windows, &self.out)?;
        write_eval_page(&self.out, title, &table, &self.sections)
    }
}
