//! `gpsdr replay DIR` on a `gpsdrd --record` folder: the daemon's poses again, bit for bit.

use std::io::Write;

use anyhow::Context;
use gpsdr_daemon::record::Recording;
use gpsdr_ipc_types::layout::Inspect;

use super::replay::{Format, PoseSink, ReplayArgs};
use crate::render;

pub fn run(a: &ReplayArgs) -> anyhow::Result<()> {
    if !a.outages.is_empty() || a.mapping.is_some() {
        anyhow::bail!(
            "{} is a gpsdrd recording: it replays exactly what the daemon's core was fed, \
             so --outage and --mapping do not apply",
            a.dir.display()
        );
    }
    let rec = Recording::open(&a.dir).with_context(|| format!("opening {}", a.dir.display()))?;
    let mut sink = PoseSink::create(a.out.as_deref())?;
    let mut first = true;
    // A recording's length is not known before it is read: a counter of the drive time.
    let mut progress = crate::progress::DriveProgress::new("gpsdr replay", None, a.out.is_none());
    let (mut t0, mut poses) = (None, 0);
    let summary = rec
        .replay(|p| {
            let t = p.header.t_valid_ns;
            poses += 1;
            progress.at(t.saturating_sub(*t0.get_or_insert(t)) as f64 * 1e-9, poses);
            let v = p.inspect();
            sink.write(|w| match a.format {
                Format::Json => writeln!(w, "{}", render::json(&v)),
                Format::Csv if first => {
                    writeln!(w, "{}\n{}", render::csv_header(&v), render::csv_row(&v))
                }
                Format::Csv => writeln!(w, "{}", render::csv_row(&v)),
            });
            first = false;
        })
        .with_context(|| format!("replaying {}", a.dir.display()))?;
    if !sink.finish()? {
        return Ok(());
    }
    progress.clear();
    eprintln!(
        "gpsdr replay: recording of gpsdr {} ({}, {}): {} inputs, {} poses, {}",
        rec.meta.gpsdr_version,
        rec.meta.vehicle_id,
        if rec.warm_start.is_some() {
            "warm start"
        } else {
            "cold start"
        },
        summary.inputs,
        summary.poses,
        if summary.torn_tail_bytes > 0 {
            format!(
                "the last record was cut short ({} bytes, the daemon was killed mid-write)",
                summary.torn_tail_bytes
            )
        } else {
            "complete".to_owned()
        }
    );
    Ok(())
}
