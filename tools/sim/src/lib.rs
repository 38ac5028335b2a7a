//! # gpsdr-sim: the drive simulator
//!
//! Truth on the WGS-84 ellipsoid and sensor models whose every error parameter comes
//! from `tools/sim/sensors.toml` (value and source). Independent of gpsdr-fusion by
//! construction: the truth uses GeographicLib's geodesics ([`geo`]), the error models
//! are written here; only fusion's time type ([`MonoTime`]) is shared.
//!
//! Conventions (as in gpsdr-fusion): heading clockwise from true north (deg), yaw
//! rate counter-clockwise positive (deg/s), speeds in m/s (signed along the car's
//! axis, negative reversing), time of validity on one clock starting at the drive's
//! t = 0.
//!
//! Pipeline: [`scenario::Scenario`] (a script of [`truth::Leg`]s plus GPS zones) ->
//! [`truth::generate`] -> [`drive::simulate`] (the sensor models in [`sensors`]) ->
//! typed samples in memory ([`drive::Drive`]). Which gyro and GPS: the
//! [`SensorClass`] (`hyundai`, the car's own, by default).
#![forbid(unsafe_code)]

pub mod can;
pub mod drive;
pub mod geo;
pub mod nmea;
pub mod output;
pub mod rng;
pub mod run;
pub mod scenario;
pub mod sensor_class;
pub mod sensors;
pub mod table;
pub mod truth;

pub use drive::{Car, Drive, SimError, SimOptions, simulate};
pub use gpsdr_units::MonoTime;
pub use run::{RunError, SimArgs, Stage, run, run_with};
pub use scenario::Scenario;
pub use sensor_class::{SensorClass, UnknownSensorClass};
pub use table::{SensorTable, TableError};
pub use truth::{Leg, Start, Trajectory, TruthError, TruthSample};
