//! `gpsdr sim`: the whole command as a library call, so the CLI stays thin.

use std::path::PathBuf;

use crate::drive::{Car, SimError, SimOptions, simulate};
use crate::output::{WriteError, write_folder};
use crate::scenario::{UnknownScenario, by_name};
use crate::sensor_class::SensorClass;
use crate::table::{SensorTable, TableError};

/// `gpsdr sim --scenario NAME --seed N --out DIR [--car hyundai|toyota]
/// [--sensors CLASS] [--tilted] [--from S] [--duration S]`, already parsed.
#[derive(Clone, Debug, PartialEq)]
pub struct SimArgs {
    pub scenario: String,
    pub seed: u64,
    pub out: PathBuf,
    pub car: Car,
    pub sensors: SensorClass,
    pub tilted: bool,
    pub from_s: Option<f64>,
    pub duration_s: Option<f64>,
}

#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Scenario(#[from] UnknownScenario),
    #[error(transparent)]
    Table(#[from] TableError),
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error(transparent)]
    Write(#[from] WriteError),
}

/// Where [`run_with`] is, for the caller's progress display (the library prints nothing).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stage {
    /// The truth and the sensor models are being computed.
    Simulating,
    /// The drive is simulated, `drive_s` seconds of it; its files are being written.
    Writing { drive_s: f64 },
}

/// Simulate and write the drive folder; returns the files written.
pub fn run(args: &SimArgs) -> Result<Vec<PathBuf>, RunError> {
    run_with(args, |_| {})
}

/// [`run`], telling `stage` as each [`Stage`] begins.
pub fn run_with(args: &SimArgs, mut stage: impl FnMut(Stage)) -> Result<Vec<PathBuf>, RunError> {
    let scenario = by_name(&args.scenario)?;
    let table = SensorTable::committed()?;
    let opt = SimOptions {
        seed: args.seed,
        car: args.car,
        sensors: args.sensors,
        tilted: args.tilted,
        from_s: args.from_s,
        duration_s: args.duration_s,
    };
    stage(Stage::Simulating);
    let drive = simulate(&scenario, &table, opt)?;
    let (from, to) = drive.window_s();
    stage(Stage::Writing { drive_s: to - from });
    Ok(write_folder(&drive, &table, &args.out)?)
}
