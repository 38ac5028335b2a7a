//! The flags every gpsdr process (gpsdr-gps, gpsdr-can, gpsdrd) takes.

use std::path::PathBuf;

use gpsdr_ipc_types::BusConfig;

/// The flags every gpsdr process takes (flatten them into its own `Args`).
#[derive(clap::Args, Debug)]
pub struct ProcessArgs {
    /// The TOML configuration (default: built-in defaults; systemd/ has an example with every key).
    #[arg(long, short)]
    pub config: Option<PathBuf>,
    /// Print the effective configuration, every key, and exit.
    #[arg(long)]
    pub print_config: bool,
    /// iceoryx2 file prefix (default $GPSDR_IOX2_PREFIX, else iceoryx2's own).
    #[arg(long)]
    pub iox2_prefix: Option<String>,
    /// iceoryx2 root directory (default $GPSDR_IOX2_ROOT, else /tmp/iceoryx2/).
    #[arg(long)]
    pub iox2_root: Option<String>,
}

impl ProcessArgs {
    /// The bus: the flags, else the environment.
    pub fn bus_config(&self) -> BusConfig {
        BusConfig::from_env_with(self.iox2_prefix.clone(), self.iox2_root.clone())
    }
}
