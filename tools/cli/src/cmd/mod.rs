//! The subcommands, one module each.

pub mod c_header;
pub mod calibrate;
pub mod decode;
pub mod demo;
pub mod demo_live;
pub mod eval;
pub mod nmea_out;
pub mod play_nmea;
pub mod pub_test;
pub mod replay;
pub mod replay_recording;
pub mod services;
pub mod sim;
pub mod sub;
pub mod view;

use clap::{Args, Parser, Subcommand};
use gpsdr_ipc_types::BusConfig;

/// gpsdr: GPS/dead-reckoning car navigation. The demo, the simulator, replay and
/// evaluation of drives, decoding of logs, and tools for the iceoryx2 bus.
#[derive(Debug, Parser)]
#[command(name = "gpsdr", version, propagate_version = true)]
pub struct Cli {
    #[command(flatten)]
    pub bus: BusArgs,
    #[command(subcommand)]
    pub command: Command,
}

/// Where the bus lives; every process of one setup must agree.
#[derive(Debug, Args)]
pub struct BusArgs {
    /// iceoryx2 file prefix [default: $GPSDR_IOX2_PREFIX, else iceoryx2's `iox2_`]
    #[arg(long, global = true, value_name = "PREFIX")]
    pub iox2_prefix: Option<String>,
    /// iceoryx2 root directory [default: $GPSDR_IOX2_ROOT, else /tmp/iceoryx2/]
    #[arg(long, global = true, value_name = "DIR")]
    pub iox2_root: Option<String>,
}

impl BusArgs {
    /// Flags first, then the environment.
    pub fn config(&self) -> BusConfig {
        BusConfig::from_env_with(self.iox2_prefix.clone(), self.iox2_root.clone())
    }
}

#[derive(Debug, Subcommand)]
pub enum Command {
    Sub(sub::SubArgs),
    Services(services::ServicesArgs),
    CHeader(c_header::CHeaderArgs),
    Sim(sim::SimArgs),
    Decode(decode::DecodeArgs),
    Demo(demo::DemoArgs),
    Replay(replay::ReplayArgs),
    Eval(eval::EvalArgs),
    Calibrate(calibrate::CalibrateArgs),
    NmeaOut(nmea_out::NmeaOutArgs),
    PlayNmea(play_nmea::PlayNmeaArgs),
    View(view::ViewArgs),
    #[command(hide = true)]
    PubTest(pub_test::PubTestArgs),
}

pub fn run(cli: Cli) -> anyhow::Result<()> {
    let bus = cli.bus.config();
    match cli.command {
        Command::Sub(a) => sub::run(&bus, &a),
        Command::Services(a) => services::run(&a),
        Command::CHeader(a) => c_header::run(&a),
        Command::Sim(a) => sim::run(&a),
        Command::Decode(a) => decode::run(&a),
        Command::Demo(a) => demo::run(&a),
        Command::Replay(a) => replay::run(&a),
        Command::Eval(a) => eval::run(&a),
        Command::Calibrate(a) => calibrate::run(&a),
        Command::NmeaOut(a) => nmea_out::run(&bus, &a),
        Command::PlayNmea(a) => play_nmea::run(&a),
        Command::View(a) => view::run(&bus, &a),
        Command::PubTest(a) => pub_test::run(&bus, &a),
    }
}
