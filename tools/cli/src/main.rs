//! `gpsdr`: the command-line tool for gpsdr's bus. One module per subcommand in `cmd/`.

mod cmd;
mod nmea;
mod render;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = cmd::Cli::parse();
    match cmd::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("gpsdr: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
