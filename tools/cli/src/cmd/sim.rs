//! `gpsdr sim`: simulate a drive and write its folder (the work is in gpsdr-sim).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use clap::{Args, ValueEnum};

/// Simulate a drive folder (truth, CAN log, NMEA) from the sourced sensor table.
///
/// Simulate a drive (truth and sourced sensor errors, tools/sim/sensors.toml) and write
/// its drive folder. Same seed, same files.
#[derive(Debug, Args)]
pub struct SimArgs {
    /// straight, turn, garage, city, highway, demo, paper-straight or paper-turn
    #[arg(long)]
    pub scenario: String,
    /// Seed of every sensor error
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The drive folder to write
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// The car's CAN layout and sensors
    #[arg(long, value_enum, default_value_t = CarArg::Hyundai)]
    pub car: CarArg,
    /// The sensor class: hyundai, phone, phone100, automotive or paper
    #[arg(long, value_name = "CLASS", default_value = "hyundai",
          value_parser = gpsdr_sim::sensor_class::parse,
          long_help = gpsdr_sim::sensor_class::help())]
    pub sensors: gpsdr_sim::SensorClass,
    /// Mount the yaw sensor tilted (the table's 20 deg variant)
    #[arg(long)]
    pub tilted: bool,
    /// Keep the drive from this second on
    #[arg(long, value_name = "S")]
    pub from: Option<f64>,
    /// Keep this many seconds
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum CarArg {
    Hyundai,
    Toyota,
}

pub fn run(a: &SimArgs) -> anyhow::Result<()> {
    let args = gpsdr_sim::SimArgs {
        scenario: a.scenario.clone(),
        seed: a.seed,
        out: a.out.clone(),
        car: match a.car {
            CarArg::Hyundai => gpsdr_sim::Car::Hyundai,
            CarArg::Toyota => gpsdr_sim::Car::Toyota,
        },
        sensors: a.sensors,
        tilted: a.tilted,
        from_s: a.from,
        duration_s: a.duration,
    };
    // Standard output gets the files' names only once the work is done.
    let progress = crate::progress::Progress::new("gpsdr sim", 2, Instant::now(), false);
    let files = gpsdr_sim::run_with(&args, |stage| match stage {
        gpsdr_sim::Stage::Simulating => {
            progress.step(0, &format!("simulating {} (seed {})", a.scenario, a.seed))
        }
        gpsdr_sim::Stage::Writing { drive_s } => progress.step(
            1,
            &format!("writing {drive_s:.0} s of drive to {}", a.out.display()),
        ),
    });
    progress.clear();
    let files = files.with_context(|| format!("gpsdr sim --scenario {}", a.scenario))?;
    for f in files {
        println!("{}", f.display());
    }
    Ok(())
}
