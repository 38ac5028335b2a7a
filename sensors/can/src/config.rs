//! `gpsdr-can.toml`: read once, raw (every key optional) then validated.

use std::path::{Path, PathBuf};
use std::time::Duration;

use serde::Deserialize;

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawConfig {
    #[serde(default)]
    pub can: RawCan,
    #[serde(default)]
    pub samples: RawSamples,
    #[serde(default)]
    pub status: RawStatus,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCan {
    pub interface: Option<String>,
    pub mapping: Option<PathBuf>,
    pub rcvbuf_bytes: Option<u32>,
    pub read_timeout_ms: Option<u64>,
    pub reopen_backoff_min_ms: Option<u64>,
    pub reopen_backoff_max_ms: Option<u64>,
    pub max_stamp_age_ms: Option<u64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSamples {
    pub latency_ms: Option<u64>,
    pub source_instance: Option<u16>,
    pub gear_hold_ms: Option<u64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawStatus {
    pub interval_s: Option<u64>,
}

/// `can.interface = "unix:PATH"`: frames as `struct can_frame` datagrams on a Unix
/// socket that gpsdr-can binds at PATH (see [`Config::interface`]).
pub const UNIX_PREFIX: &str = "unix:";

/// The validated configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct Config {
    /// A SocketCAN interface (`can0`), or `unix:PATH`: a Unix datagram socket bound at
    /// PATH that carries the same 16-byte `struct can_frame`s, with the kernel's receive
    /// stamps (for benchmarks and tests on a machine without SocketCAN; no kernel
    /// filters, no drop counter).
    pub interface: String,
    /// The car's `mapping.toml` (a relative path is relative to the config file).
    pub mapping: PathBuf,
    /// Socket receive buffer asked for (SO_RCVBUFFORCE as root, else SO_RCVBUF).
    pub rcvbuf_bytes: u32,
    /// Unused since the loop sleeps until a frame or a stop request (wake.rs); still
    /// read and checked so that files written for older versions load.
    pub read_timeout: Duration,
    pub reopen_backoff_min: Duration,
    pub reopen_backoff_max: Duration,
    /// A kernel stamp further than this from "now" is taken to be across a clock step,
    /// and the frame is stamped with the read time instead.
    pub max_stamp_age: Duration,
    /// Bus-to-socket latency of the signals: `t_valid = t_receive - latency`.
    pub latency: Duration,
    pub source_instance: u16,
    /// A gear older than this is no longer put into wheel samples.
    pub gear_hold: Duration,
    pub status_interval: Duration,
}

impl Config {
    /// Parses and validates; `base` is the directory relative paths start from.
    pub fn from_toml(text: &str, base: &Path) -> anyhow::Result<Config> {
        let raw: RawConfig = toml::from_str(text)?;
        Config::validate(raw, base)
    }

    pub fn validate(raw: RawConfig, base: &Path) -> anyhow::Result<Config> {
        let ms = Duration::from_millis;
        let mapping = raw
            .can
            .mapping
            .unwrap_or_else(|| PathBuf::from("/etc/gpsdr/car.mapping.toml"));
        let c = Config {
            interface: raw.can.interface.unwrap_or_else(|| "can0".into()),
            mapping: if mapping.is_relative() {
                base.join(mapping)
            } else {
                mapping
            },
            rcvbuf_bytes: raw.can.rcvbuf_bytes.unwrap_or(1 << 20),
            read_timeout: ms(raw.can.read_timeout_ms.unwrap_or(100)),
            reopen_backoff_min: ms(raw.can.reopen_backoff_min_ms.unwrap_or(250)),
            reopen_backoff_max: ms(raw.can.reopen_backoff_max_ms.unwrap_or(5000)),
            max_stamp_age: ms(raw.can.max_stamp_age_ms.unwrap_or(1000)),
            latency: ms(raw.samples.latency_ms.unwrap_or(0)),
            source_instance: raw.samples.source_instance.unwrap_or(0),
            gear_hold: raw.samples.gear_hold_ms.map_or(DEFAULT_GEAR_HOLD, ms),
            status_interval: Duration::from_secs(raw.status.interval_s.unwrap_or(10)),
        };
        match c.interface.strip_prefix(UNIX_PREFIX) {
            Some(path) => anyhow::ensure!(
                !path.is_empty() && path.len() <= 107,
                "can.interface \"unix:PATH\" needs a socket path of 1 to 107 bytes"
            ),
            None => anyhow::ensure!(
                !c.interface.is_empty() && c.interface.len() <= 15,
                "can.interface must be 1 to 15 characters (or \"unix:PATH\")"
            ),
        }
        anyhow::ensure!(
            (4096..=64 << 20).contains(&c.rcvbuf_bytes),
            "can.rcvbuf_bytes must be 4096..=67108864"
        );
        anyhow::ensure!(
            (10..=1000).contains(&c.read_timeout.as_millis()),
            "can.read_timeout_ms must be 10..=1000"
        );
        anyhow::ensure!(
            !c.reopen_backoff_min.is_zero() && c.reopen_backoff_min <= c.reopen_backoff_max,
            "can.reopen_backoff_min_ms must be > 0 and <= reopen_backoff_max_ms"
        );
        anyhow::ensure!(
            (10..=60_000).contains(&c.max_stamp_age.as_millis()),
            "can.max_stamp_age_ms must be 10..=60000"
        );
        anyhow::ensure!(
            c.latency <= Duration::from_secs(1),
            "samples.latency_ms must be <= 1000"
        );
        Ok(c)
    }

    pub fn to_toml(&self) -> String {
        format!(
            "# gpsdr-can configuration. Every key is optional; shown are the defaults.\n\
             \n\
             [can]\n\
             # The SocketCAN interface; reopened with back-off when it goes away. For\n\
             # benchmarks on a machine without SocketCAN, \"unix:PATH\" reads struct\n\
             # can_frame datagrams from a Unix socket bound at PATH (kernel-stamped too).\n\
             interface = {iface:?}\n\
             # The car's mapping (see docs/FORMATS.md); relative to this file if relative.\n\
             mapping = {mapping:?}\n\
             # Socket receive buffer (about 1 KiB of it per frame): bursts must fit.\n\
             rcvbuf_bytes = {rcvbuf}\n\
             # Unused (10..=1000, kept so older files load): the reader sleeps until a frame,\n\
             # SIGTERM or its next status line or watchdog ping.\n\
             read_timeout_ms = {rt}\n\
             reopen_backoff_min_ms = {bmin}\n\
             reopen_backoff_max_ms = {bmax}\n\
             # A kernel stamp (CLOCK_REALTIME) further than this from the read time is across a\n\
             # clock step: the frame then gets the read time.\n\
             max_stamp_age_ms = {age}\n\
             \n\
             [samples]\n\
             # Sensor-to-socket latency: t_valid = t_receive - latency.\n\
             latency_ms = {lat}\n\
             source_instance = {inst}\n\
             # A gear (direction) older than this is not put into wheel samples.\n\
             gear_hold_ms = {gear}\n\
             \n\
             [status]\n\
             # Counters are logged this often (0: only at exit).\n\
             interval_s = {status}\n",
            iface = self.interface,
            mapping = self.mapping.display().to_string(),
            rcvbuf = self.rcvbuf_bytes,
            rt = self.read_timeout.as_millis(),
            bmin = self.reopen_backoff_min.as_millis(),
            bmax = self.reopen_backoff_max.as_millis(),
            age = self.max_stamp_age.as_millis(),
            lat = self.latency.as_millis(),
            inst = self.source_instance,
            gear = self.gear_hold.as_millis(),
            status = self.status_interval.as_secs(),
        )
    }
}

impl gpsdr_process::ConfigFile for Config {
    type Error = anyhow::Error;
    fn from_toml(text: &str, base: &Path) -> anyhow::Result<Config> {
        Config::from_toml(text, base)
    }
}

/// The direction hold's default, the one every path uses (`gpsdr_decode::travel`).
const DEFAULT_GEAR_HOLD: Duration =
    Duration::from_nanos(gpsdr_decode::travel::DEFAULT_GEAR_HOLD.as_ns() as u64);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_example_file_is_the_defaults_printed() {
        let base = Path::new("/etc/gpsdr");
        let defaults = Config::from_toml("", base).unwrap();
        let example = include_str!("../../../systemd/gpsdr-can.toml");
        assert_eq!(
            defaults.to_toml(),
            example,
            "regenerate: gpsdr-can --print-config"
        );
        assert_eq!(Config::from_toml(example, base).unwrap(), defaults);
    }

    #[test]
    fn relative_mapping_is_relative_to_the_config_file() {
        let c = Config::from_toml(
            "[can]\ninterface = \"vcan0\"\nmapping = \"cars/rav4.toml\"\n",
            Path::new("/srv/gpsdr"),
        )
        .unwrap();
        assert_eq!(c.mapping, Path::new("/srv/gpsdr/cars/rav4.toml"));
        assert_eq!(Config::from_toml(&c.to_toml(), Path::new("/x")).unwrap(), c);
    }

    #[test]
    fn bad_values_and_unknown_keys_are_refused() {
        for bad in [
            "[can]\ninterface = \"a_very_long_interface_name\"\n",
            "[can]\nrcvbuf_bytes = 10\n",
            "[can]\nread_timeout_ms = 0\n",
            "[can]\nbitrate = 500000\n",
            "[samples]\nlatency_ms = 5000\n",
            "interface = \"can0\"\n",
        ] {
            assert!(
                Config::from_toml(bad, Path::new("/")).is_err(),
                "accepted: {bad}"
            );
        }
    }
}
