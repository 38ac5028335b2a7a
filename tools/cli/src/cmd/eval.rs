//! `gpsdr eval`: both modes on drives with truth, per-outage errors, percentiles over
//! seeds, and (with --report) an HTML page of plots.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, bail};
use clap::Args;
use gpsdr_replay::Outage;
use gpsdr_replay::evaluate::{ReportWriter, Window, eval_drive_with, json, stop_rows, table, text};

/// Both modes against truth: per-outage errors, percentiles over seeds, HTML report.
///
/// Run both modes (motion-aided and conventional) on drives that have truth
/// (truth.csv) and report, per GPS outage and mode: the horizontal error at the end of
/// the outage, its maximum and RMS, the end error as a percentage of the distance
/// driven in the outage (at least 200 m), and the heading error; plus how often the
/// true error lay within the reported 1-sigma and 3-sigma. With --scenario and
/// --seeds, simulates the scenario for each seed first and reports percentiles.
/// Underground sections also get a loop-closure error (the DR displacement between
/// successive passes of the same place against the truth's).
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// Drive folders with truth.csv
    pub dirs: Vec<PathBuf>,
    /// Simulate this scenario (see `gpsdr sim`) instead of reading folders
    #[arg(long, value_name = "NAME", requires = "seeds")]
    pub scenario: Option<String>,
    /// Seeds to simulate, A..B inclusive (e.g. 1000..1029)
    #[arg(long, value_name = "A..B")]
    pub seeds: Option<SeedRange>,
    /// Simulate with this sensor class: hyundai, phone, phone100, automotive or paper
    #[arg(long, value_name = "CLASS", default_value = "hyundai",
          value_parser = gpsdr_sim::sensor_class::parse,
          long_help = gpsdr_sim::sensor_class::help())]
    pub sensors: gpsdr_sim::SensorClass,
    /// Simulate with the yaw sensor mounted tilted (the table's 20 deg variant)
    #[arg(long)]
    pub tilted: bool,
    /// Simulate with this sensor table instead of the committed tools/sim/sensors.toml
    /// (e.g. a mismatch run with every error magnitude doubled; the filters never read
    /// it)
    #[arg(long, value_name = "FILE")]
    pub sensor_table: Option<PathBuf>,
    /// Where simulated folders go
    #[arg(long, value_name = "DIR", default_value = "target/eval")]
    pub work: PathBuf,
    /// GPS outages, START:END seconds from the drive's start (repeatable)
    /// [default: the `outage` zones of each scenario.toml]. Its tunnels and underground
    /// sections, where the drive itself has no GPS, are always evaluated too.
    #[arg(long = "outage", value_name = "START:END")]
    pub outages: Vec<Outage>,
    /// The filters behind the classifier, for both modes: the paper's cascade, or one
    /// joint filter over position, heading, gyro and odometer calibration and the GPS
    /// error (docs/fusion.md, "The joint estimator"); the naive reference is the same
    /// [default: cascade; joint with --smooth]
    #[arg(long, value_name = "NAME", value_parser = super::replay::parse_estimator)]
    pub estimator: Option<gpsdr_fusion::Estimator>,
    /// Also smooth the motion-aided run with the whole drive (the joint filter's
    /// fixed-interval smoother, docs/fusion.md "The smoother"): each window gets a
    /// `aided smoothed` row beside the causal ones, the table its largest error inside the
    /// window against the causal end error. Implies `--estimator joint`
    #[arg(long)]
    pub smooth: bool,
    /// One JSON object on standard output (schema: docs/FORMATS.md)
    #[arg(long)]
    pub json: bool,
    /// A named configuration of the core instead of its defaults, for both filters and
    /// the naive reference: paper
    #[arg(long, value_name = "NAME",
          value_parser = gpsdr_replay::preset::parse,
          long_help = gpsdr_replay::preset::help())]
    pub preset: Option<gpsdr_replay::Preset>,
    /// Write an HTML page with plots (track, errors, motion class, calibration), the
    /// percentile table and, over several drives, the end error's distribution to
    /// DIR/index.html
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
}

#[derive(Clone, Copy, Debug)]
pub struct SeedRange(pub u64, pub u64);

impl std::str::FromStr for SeedRange {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (a, b) = s
            .split_once("..")
            .ok_or_else(|| format!("seeds `{s}`: expected A..B"))?;
        let n = |x: &str| x.parse::<u64>().map_err(|e| format!("seeds `{s}`: {e}"));
        let (a, b) = (n(a)?, n(b)?);
        if a > b {
            return Err(format!("seeds `{s}`: A must not exceed B"));
        }
        Ok(SeedRange(a, b))
    }
}

/// Simulate one drive folder: the committed table through `gpsdr sim`'s own call, or
/// another table through the same simulate and write steps.
fn simulate(
    name: &str,
    seed: u64,
    sensors: gpsdr_sim::SensorClass,
    tilted: bool,
    table: Option<&gpsdr_sim::SensorTable>,
    out: &Path,
) -> anyhow::Result<()> {
    let Some(table) = table else {
        gpsdr_sim::run(&gpsdr_sim::SimArgs {
            scenario: name.to_string(),
            seed,
            out: out.to_path_buf(),
            car: gpsdr_sim::Car::Hyundai,
            sensors,
            tilted,
            from_s: None,
            duration_s: None,
        })?;
        return Ok(());
    };
    let scenario = gpsdr_sim::scenario::by_name(name)?;
    let opt = gpsdr_sim::SimOptions {
        seed,
        car: gpsdr_sim::Car::Hyundai,
        sensors,
        tilted,
        from_s: None,
        duration_s: None,
    };
    let drive = gpsdr_sim::simulate(&scenario, table, opt)?;
    gpsdr_sim::output::write_folder(&drive, table, out)?;
    Ok(())
}

/// The drive folders to evaluate: those given, then one simulated per seed.
fn drive_dirs(a: &EvalArgs, started: Instant) -> anyhow::Result<Vec<PathBuf>> {
    let mut dirs = a.dirs.clone();
    let sensor_table = match &a.sensor_table {
        Some(f) => {
            let text =
                std::fs::read_to_string(f).with_context(|| format!("reading {}", f.display()))?;
            Some(
                gpsdr_sim::SensorTable::from_toml_str(&text)
                    .with_context(|| format!("sensor table {}", f.display()))?,
            )
        }
        None => None,
    };
    let (Some(name), Some(SeedRange(lo, hi))) = (&a.scenario, a.seeds) else {
        return Ok(dirs);
    };
    let tilt = match (a.tilted, &a.sensor_table) {
        (true, None) => "-tilted".to_string(),
        (t, Some(f)) => format!(
            "{}-{}",
            if t { "-tilted" } else { "" },
            f.file_stem().and_then(|x| x.to_str()).unwrap_or("table")
        ),
        (false, None) => String::new(),
    };
    let progress = crate::progress::Progress::new(
        "gpsdr eval: simulating",
        (hi - lo + 1) as usize,
        started,
        false,
    );
    for seed in lo..=hi {
        let out = a.work.join(format!("{name}{tilt}-{seed}"));
        progress.step((seed - lo) as usize, &format!("{name} seed {seed}"));
        simulate(name, seed, a.sensors, a.tilted, sensor_table.as_ref(), &out)
            .with_context(|| format!("simulating {name} seed {seed}"))?;
        dirs.push(out);
    }
    progress.finish();
    Ok(dirs)
}

pub fn run(a: &EvalArgs) -> anyhow::Result<()> {
    let started = Instant::now();
    let dirs = drive_dirs(a, started)?;
    if dirs.is_empty() {
        bail!("nothing to evaluate: give drive folders, or --scenario NAME --seeds A..B");
    }
    let estimator = super::replay::estimator_for(a.estimator, a.smooth)?;
    let mut report = a.report.as_deref().map(ReportWriter::create).transpose()?;
    let mut evals = Vec::new();
    let progress =
        crate::progress::Progress::new("gpsdr eval", dirs.len(), Instant::now(), !a.json);
    for (i, d) in dirs.iter().enumerate() {
        if dirs.len() > 1 {
            progress.step(i, &d.display().to_string());
        }
        let mut e = eval_drive_with(d, &a.outages, estimator, a.preset, a.smooth)?;
        if !a.json {
            print!("{}", text::drive_text(&e));
        }
        if let Some(r) = &mut report {
            r.add_drive(&e)?;
        }
        e.drop_runs();
        evals.push(e);
    }
    if dirs.len() > 1 {
        progress.finish();
    }
    let windows: Vec<&Window> = evals.iter().flat_map(|e| e.windows.iter()).collect();
    let cons: Vec<_> = evals.iter().map(|e| e.consistency).collect();
    let mut rows = table(&windows, &cons);
    let stops: Vec<_> = evals.iter().map(|e| &e.stop_bias).collect();
    rows.extend(stop_rows(&stops));
    if a.json {
        let out = json::summary(&evals, &windows, &rows);
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else if evals.len() > 1 {
        print!("{}", text::rows_text(&rows));
    }
    if let Some(r) = report {
        let title = match (&a.scenario, a.seeds) {
            (Some(n), Some(SeedRange(lo, hi))) => format!("gpsdr eval: {n}, seeds {lo} to {hi}"),
            _ => "gpsdr eval".to_string(),
        };
        let index = r.finish(&title, &rows, &windows)?;
        eprintln!("gpsdr eval: open {} in a browser", index.display());
    }
    eprintln!(
        "gpsdr eval: {} drives in {:.1} s",
        evals.len(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}
