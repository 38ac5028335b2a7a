//! # gpsdr-process: what every gpsdr process shares
//!
//! `gpsdrd`, `gpsdr-gps` and `gpsdr-can` are thin binaries over their libraries; the
//! plumbing around them is written once here:
//!
//! - [`ProcessArgs`]: the flags every process takes (`--config`, `--print-config`,
//!   `--iox2-prefix`, `--iox2-root`), flattened into its own arguments;
//! - [`init_logging`]: plain text to standard error at `RUST_LOG`'s level;
//! - [`load_config`]: the TOML file read as a trusted file (size and permission checks,
//!   `gpsdr_decode::trusted_file`), or the built-in defaults without one;
//! - [`Notifier`]: systemd's notify protocol (`READY=1`, `STOPPING=1`, `WATCHDOG=1`).

pub mod args;
pub mod config;
pub mod logging;
pub mod notify;

pub use args::ProcessArgs;
pub use config::{ConfigFile, LoadConfigError, load_config};
pub use logging::init_logging;
pub use notify::Notifier;
