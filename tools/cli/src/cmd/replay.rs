//! `gpsdr replay`: run the core on a drive folder and write its poses.

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::{Args, ValueEnum};
use gpsdr_fusion::AidingMode;
use gpsdr_replay::pose_out::{CSV_HEADER, PoseRow, write_csv_row, write_json_row};
use gpsdr_replay::smooth::replay_smoothed;
use gpsdr_replay::{Outage, ReplayOptions, replay};

/// Run the core on a drive folder and write one pose per gyro sample (CSV or JSON).
///
/// Run gpsdr's core on a recorded or simulated drive folder (can.log, gps.tnmea or
/// gps.nmea, mapping.toml; docs/FORMATS.md), through the same decoder as the live
/// sensors, inputs in receive order. Writes one pose per gyro sample. Deterministic:
/// the same folder gives the same bytes.
///
/// On a `gpsdrd --record` folder (recording.toml, inputs.bin) it feeds the recorded
/// inputs to the core as the daemon did and writes the daemon's poses again, bit for
/// bit, in `gpsdr sub`'s columns (every field but the publish time).
#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// The drive folder, or a `gpsdrd --record` folder
    pub dir: PathBuf,
    /// Use this mapping.toml instead of the folder's
    #[arg(long, value_name = "FILE")]
    pub mapping: Option<PathBuf>,
    /// Heading-filter design: the paper's motion-aided (figure 10) or conventional (figure 9)
    #[arg(long, value_enum, default_value_t = ModeArg::MotionAided)]
    pub mode: ModeArg,
    /// The filters behind the classifier: the paper's cascade, or one joint filter
    /// (docs/fusion.md, "The joint estimator"); a `gpsdrd --record` folder replays with
    /// the estimator it was recorded with [default: cascade; joint with --smooth]
    #[arg(long, value_name = "NAME", value_parser = parse_estimator)]
    pub estimator: Option<gpsdr_fusion::Estimator>,
    /// Smooth the poses with the whole drive: the joint filter forwards, its
    /// fixed-interval smoother backwards, every pose corrected (position, heading,
    /// calibration, uncertainty); for map-making and probe data, where the future is
    /// known (docs/fusion.md, "The smoother"). Implies `--estimator joint`; twice the
    /// replay's time
    #[arg(long)]
    pub smooth: bool,
    /// Cut GPS from START to END seconds after the drive's first input (repeatable)
    /// [default: the `outage` zones of the folder's scenario.toml, if any]
    #[arg(long = "outage", value_name = "START:END")]
    pub outages: Vec<Outage>,
    /// Write the poses here [default: standard output]
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Output format
    #[arg(long, value_enum, default_value_t = Format::Csv)]
    pub format: Format,
    /// Metres per wheel pulse assumed at start (pulse-counter cars)
    #[arg(long, default_value_t = 0.4203, value_name = "M")]
    pub metres_per_pulse: f64,
    /// A named configuration of the core instead of its defaults: paper
    #[arg(long, value_name = "NAME",
          value_parser = gpsdr_replay::preset::parse,
          long_help = gpsdr_replay::preset::help())]
    pub preset: Option<gpsdr_replay::Preset>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ModeArg {
    MotionAided,
    Conventional,
}

impl From<ModeArg> for AidingMode {
    fn from(m: ModeArg) -> Self {
        match m {
            ModeArg::MotionAided => AidingMode::MotionAided,
            ModeArg::Conventional => AidingMode::Conventional,
        }
    }
}

/// The estimator `--estimator` names, or the default: the cascade, the joint filter
/// with `--smooth` (the smoother is the joint filter's; smoothing the cascade is an
/// error, said so).
pub fn estimator_for(
    given: Option<gpsdr_fusion::Estimator>,
    smooth: bool,
) -> anyhow::Result<gpsdr_fusion::Estimator> {
    use gpsdr_fusion::Estimator;
    match (given, smooth) {
        (Some(Estimator::Cascade), true) => {
            anyhow::bail!("--smooth smooths the joint filter: leave out `--estimator cascade`")
        }
        (Some(e), _) => Ok(e),
        (None, true) => Ok(Estimator::Joint),
        (None, false) => Ok(Estimator::Cascade),
    }
}

/// `cascade` or `joint` ([`gpsdr_fusion::Estimator::name`]).
pub fn parse_estimator(s: &str) -> Result<gpsdr_fusion::Estimator, String> {
    gpsdr_fusion::Estimator::from_name(s)
        .ok_or_else(|| format!("estimator `{s}`: expected `cascade` or `joint`"))
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// A header row, then one row per pose
    Csv,
    /// One JSON object per line
    Json,
}

pub fn options(
    mode: ModeArg,
    outages: &[Outage],
    mapping: Option<PathBuf>,
    metres_per_pulse: f64,
) -> ReplayOptions {
    ReplayOptions {
        mode: mode.into(),
        outages: (!outages.is_empty()).then(|| outages.to_vec()),
        mapping,
        metres_per_pulse,
        ..ReplayOptions::default()
    }
}

pub fn run(a: &ReplayArgs) -> anyhow::Result<()> {
    if gpsdr_daemon::record::Recording::is_recording(&a.dir) {
        if a.smooth {
            anyhow::bail!(
                "{}: --smooth runs on drive folders; a gpsdrd --record folder replays the daemon's own poses",
                a.dir.display()
            );
        }
        return super::replay_recording::run(a);
    }
    let estimator = estimator_for(a.estimator, a.smooth)?;
    let opts = ReplayOptions {
        preset: a.preset,
        estimator,
        ..options(a.mode, &a.outages, a.mapping.clone(), a.metres_per_pulse)
    };
    let mut sink = PoseSink::create(a.out.as_deref())?;
    // The header with the first pose, so a drive that cannot be read writes nothing.
    let mut header = a.format == Format::Csv;
    let mut t0 = None;
    let mut progress =
        crate::progress::DriveProgress::new("gpsdr replay", drive_seconds(&a.dir), a.out.is_none());
    let mut poses = 0;
    let mut on_pose = |p: &gpsdr_fusion::Pose| {
        if std::mem::take(&mut header) {
            sink.write(|w| writeln!(w, "{CSV_HEADER}"));
        }
        let row = PoseRow::new(p, *t0.get_or_insert(p.t));
        poses += 1;
        progress.at(row.t_s, poses);
        sink.write(|w| match a.format {
            Format::Csv => write_csv_row(w, &row),
            Format::Json => write_json_row(w, &row),
        });
    };
    let (summary, smoothed) = if a.smooth {
        replay_smoothed(&a.dir, &opts, &mut on_pose).map(|(s, st)| (s, Some(st)))
    } else {
        replay(&a.dir, &opts, &mut on_pose).map(|s| (s, None))
    }
    .with_context(|| format!("replaying {}", a.dir.display()))?;
    if header {
        sink.write(|w| writeln!(w, "{CSV_HEADER}"));
    }
    if !sink.finish()? {
        return Ok(());
    }
    progress.clear();
    eprintln!(
        "gpsdr replay: {} poses over {:.1} s; {} GPS fixes used, {} cut by {} outage(s); yaw LSB {} deg/s; {} fixes had no time of validity yet",
        summary.poses,
        summary.t_end.secs_since(summary.t0),
        summary.adapter.gps - summary.gps_cut,
        summary.gps_cut,
        summary.outages.len(),
        summary.yaw_lsb_dps,
        summary.adapter.gps_without_time,
    );
    if let Some(st) = smoothed {
        eprintln!(
            "gpsdr replay: smoothed; {:.1} MB held, {:.2} s forwards, {:.2} s backwards, {:.2} s correcting",
            st.bytes as f64 / 1e6,
            st.forward_s,
            st.backward_s,
            st.corrected_s
        );
    }
    Ok(())
}

/// The drive's length from the first and last stamps of its can.log (only the file's
/// head and tail are read; lines parsed as the decoder parses them), for the progress;
/// `None` when they cannot be read.
fn drive_seconds(dir: &Path) -> Option<f64> {
    use gpsdr_decode::candump::parse_line;
    use std::io::{BufRead, BufReader, Read, Seek, SeekFrom};
    let stamp = |l: &[u8]| parse_line(l).ok().flatten().map(|r| r.t.as_secs_f64());
    let mut f = std::fs::File::open(dir.join(gpsdr_decode::drive_folder::CAN_LOG)).ok()?;
    let first = BufReader::new(&f)
        .split(b'\n')
        .take(100)
        .map_while(Result::ok)
        .find_map(|l| stamp(&l))?;
    let len = f.metadata().ok()?.len();
    f.seek(SeekFrom::Start(len.saturating_sub(4096))).ok()?;
    let mut tail = Vec::new();
    f.read_to_end(&mut tail).ok()?;
    // The tail's first line may be cut: read from the end.
    let last = tail.split(|&b| b == b'\n').rev().find_map(stamp)?;
    (last > first).then_some(last - first)
}

/// Where the poses go (a file, or standard output), keeping the first write error.
pub struct PoseSink {
    w: BufWriter<Box<dyn Write>>,
    err: Option<std::io::Error>,
}

impl PoseSink {
    /// Creates the file `out`, or writes to standard output.
    pub fn create(out: Option<&Path>) -> anyhow::Result<Self> {
        let sink: Box<dyn Write> = match out {
            Some(p) => Box::new(
                std::fs::File::create(p).with_context(|| format!("creating {}", p.display()))?,
            ),
            None => Box::new(std::io::stdout().lock()),
        };
        Ok(PoseSink {
            w: BufWriter::new(sink),
            err: None,
        })
    }

    /// Writes with `f`, unless an earlier write failed.
    pub fn write(&mut self, f: impl FnOnce(&mut BufWriter<Box<dyn Write>>) -> std::io::Result<()>) {
        if self.err.is_none() {
            self.err = f(&mut self.w).err();
        }
    }

    /// Flushes; `false` if the reader went away (`gpsdr replay DIR | head` is fine).
    pub fn finish(mut self) -> anyhow::Result<bool> {
        match self.err {
            Some(e) if e.kind() == std::io::ErrorKind::BrokenPipe => return Ok(false),
            Some(e) => return Err(e).context("writing poses"),
            None => {}
        }
        self.w.flush().context("writing poses")?;
        Ok(true)
    }
}
