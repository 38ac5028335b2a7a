//! `gpsdr replay DIR` on a `gpsdrd --record` folder: the daemon's poses again, bit for bit.

use std::io::{BufWriter, Write};

use anyhow::Context;
use gpsdr_daemon::record::Recording;
use gpsdr_ipc_types::layout::Inspect;

use super::replay::{Format, ReplayArgs};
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
    let sink: Box<dyn Write> = match &a.out {
        Some(p) => {
            Box::new(std::fs::File::create(p).with_context(|| format!("creating {}", p.display()))?)
        }
        None => Box::new(std::io::stdout().lock()),
    };
    let mut w = BufWriter::new(sink);
    let mut err: Option<std::io::Error> = None;
    let mut first = true;
    let summary = rec
        .replay(|p| {
            if err.is_some() {
                return;
            }
            let v = p.inspect();
            let r = match a.format {
                Format::Json => writeln!(w, "{}", render::json(&v)),
                Format::Csv => {
                    let head = if first {
                        writeln!(w, "{}", render::csv_header(&v))
                    } else {
                        Ok(())
                    };
                    head.and_then(|()| writeln!(w, "{}", render::csv_row(&v)))
                }
            };
            first = false;
            if let Err(e) = r {
                err = Some(e);
            }
        })
        .with_context(|| format!("replaying {}", a.dir.display()))?;
    match err {
        Some(e) if e.kind() == std::io::ErrorKind::BrokenPipe => return Ok(()),
        Some(e) => return Err(e).context("writing poses"),
        None => {}
    }
    w.flush().context("writing poses")?;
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
