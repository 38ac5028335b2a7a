//! `gpsdr-gps.toml`: read once, raw (every key optional) then validated.

use std::path::PathBuf;
use std::time::Duration;

use serde::Deserialize;

/// The file as written: every key optional, unknown keys refused.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawConfig {
    #[serde(default)]
    pub serial: RawSerial,
    #[serde(default)]
    pub epoch: RawEpoch,
    #[serde(default)]
    pub fix: RawFix,
    #[serde(default)]
    pub status: RawStatus,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSerial {
    pub device: Option<PathBuf>,
    pub baud: Option<RawBaud>,
    pub baud_probe_ms: Option<u64>,
    pub read_timeout_ms: Option<u64>,
    pub reopen_backoff_min_ms: Option<u64>,
    pub reopen_backoff_max_ms: Option<u64>,
}

/// `baud = 9600` or `baud = "auto"`.
#[derive(Debug, Deserialize)]
#[serde(untagged)]
pub enum RawBaud {
    Rate(u32),
    Word(String),
}

/// The serial line's rate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Baud {
    Fixed(u32),
    /// Tried in turn ([`AUTO_BAUDS`]), each for `baud_probe`, until checksummed NMEA
    /// lines come: the first rate that gives [`PROBE_VALID_LINES`] of them is kept.
    Auto,
}

impl core::fmt::Display for Baud {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Baud::Fixed(b) => write!(f, "{b}"),
            Baud::Auto => f.write_str("\"auto\""),
        }
    }
}

/// The rates `baud = "auto"` tries, in this order (the common GPS receiver rates).
pub const AUTO_BAUDS: [u32; 4] = [4800, 9600, 38400, 115200];

/// Checksummed lines a probed rate must give to be kept.
pub const PROBE_VALID_LINES: u32 = 2;

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawEpoch {
    pub silence_timeout_ms: Option<u64>,
    pub cycles_to_learn: Option<u32>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawFix {
    pub latency_ms: Option<u64>,
    pub source_instance: Option<u16>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawStatus {
    pub interval_s: Option<u64>,
}

/// The validated configuration the program runs with.
#[derive(Clone, Debug, PartialEq)]
pub struct Config {
    /// The receiver's device: best a stable udev symlink (`/dev/gps0`), followed on every open.
    pub device: PathBuf,
    pub baud: Baud,
    /// With `baud = "auto"`: how long each rate is listened to.
    pub baud_probe: Duration,
    /// One read waits at most this long; it also bounds the reaction to SIGTERM.
    pub read_timeout: Duration,
    /// First wait before reopening a vanished device; doubled on each failure...
    pub reopen_backoff_min: Duration,
    /// ...up to this.
    pub reopen_backoff_max: Duration,
    /// An epoch ends after this much silence (unless its last sentence is known).
    pub silence_timeout: Duration,
    pub cycles_to_learn: u32,
    /// The receiver's output latency: `t_valid = t_receive - latency`.
    pub latency: Duration,
    pub source_instance: u16,
    /// Counters are logged this often (0: only at exit).
    pub status_interval: Duration,
}

/// The receiver's output latency by default, ms: that of `gpsdr_decode`'s drive folders
/// ([`gpsdr_decode::gps_time::DEFAULT_LATENCY_SOURCE`]), so a live fix, a replayed log and
/// `gpsdr replay` put the same time of validity on the same epoch.
pub const DEFAULT_LATENCY_MS: u64 = 200;

/// Baud rates a serial GPS receiver uses.
pub const BAUDS: [u32; 8] = [1200, 2400, 4800, 9600, 19200, 38400, 57600, 115200];

impl Config {
    pub fn from_toml(text: &str) -> anyhow::Result<Config> {
        let raw: RawConfig = toml::from_str(text)?;
        Config::validate(raw)
    }

    pub fn validate(raw: RawConfig) -> anyhow::Result<Config> {
        let ms = Duration::from_millis;
        let c = Config {
            device: raw
                .serial
                .device
                .unwrap_or_else(|| PathBuf::from("/dev/gps0")),
            baud: match raw.serial.baud {
                None => Baud::Fixed(9600),
                Some(RawBaud::Rate(b)) => Baud::Fixed(b),
                Some(RawBaud::Word(w)) if w == "auto" => Baud::Auto,
                Some(RawBaud::Word(w)) => {
                    anyhow::bail!("serial.baud = {w:?}: a rate (one of {BAUDS:?}) or \"auto\"")
                }
            },
            baud_probe: ms(raw.serial.baud_probe_ms.unwrap_or(1500)),
            read_timeout: ms(raw.serial.read_timeout_ms.unwrap_or(100)),
            reopen_backoff_min: ms(raw.serial.reopen_backoff_min_ms.unwrap_or(250)),
            reopen_backoff_max: ms(raw.serial.reopen_backoff_max_ms.unwrap_or(5000)),
            silence_timeout: ms(raw.epoch.silence_timeout_ms.unwrap_or(300)),
            cycles_to_learn: raw.epoch.cycles_to_learn.unwrap_or(2),
            latency: ms(raw.fix.latency_ms.unwrap_or(DEFAULT_LATENCY_MS)),
            source_instance: raw.fix.source_instance.unwrap_or(0),
            status_interval: Duration::from_secs(raw.status.interval_s.unwrap_or(10)),
        };
        if let Baud::Fixed(b) = c.baud {
            anyhow::ensure!(
                BAUDS.contains(&b),
                "serial.baud = {b} is not one of {BAUDS:?} (or \"auto\")"
            );
        }
        anyhow::ensure!(
            (200..=10_000).contains(&c.baud_probe.as_millis()),
            "serial.baud_probe_ms must be 200..=10000"
        );
        anyhow::ensure!(
            (10..=1000).contains(&c.read_timeout.as_millis()),
            "serial.read_timeout_ms must be 10..=1000 (0 would spin)"
        );
        anyhow::ensure!(
            !c.reopen_backoff_min.is_zero() && c.reopen_backoff_min <= c.reopen_backoff_max,
            "serial.reopen_backoff_min_ms must be > 0 and <= reopen_backoff_max_ms"
        );
        anyhow::ensure!(
            (50..=5000).contains(&c.silence_timeout.as_millis()),
            "epoch.silence_timeout_ms must be 50..=5000"
        );
        anyhow::ensure!(
            (1..=10).contains(&c.cycles_to_learn),
            "epoch.cycles_to_learn must be 1..=10"
        );
        anyhow::ensure!(
            c.latency <= Duration::from_secs(2),
            "fix.latency_ms must be <= 2000"
        );
        anyhow::ensure!(!c.device.as_os_str().is_empty(), "serial.device is empty");
        Ok(c)
    }

    /// The configuration as TOML, every key written (`--print-config`; the example file).
    pub fn to_toml(&self) -> String {
        format!(
            "# gpsdr-gps configuration. Every key is optional; shown are the defaults.\n\
             \n\
             [serial]\n\
             # The receiver; best a stable udev symlink, followed again on every reopen.\n\
             device = {device:?}\n\
             # One of {bauds:?},\n\
             # or \"auto\": {auto:?} are tried in turn, each for baud_probe_ms,\n\
             # until {probe_lines} checksummed NMEA lines come (a wrong rate's garbage is counted).\n\
             baud = {baud}\n\
             baud_probe_ms = {probe}\n\
             # A read waits at most this long (10..=1000): also the reaction time to SIGTERM.\n\
             read_timeout_ms = {rt}\n\
             # A vanished device is reopened after this wait, doubled per failure up to the max.\n\
             reopen_backoff_min_ms = {bmin}\n\
             reopen_backoff_max_ms = {bmax}\n\
             \n\
             [epoch]\n\
             # An epoch ends after this much silence, unless its last sentence is learnt.\n\
             silence_timeout_ms = {sil}\n\
             # Cycles ending on the same sentence before it is trusted as the cycle's end.\n\
             cycles_to_learn = {learn}\n\
             \n\
             [fix]\n\
             # The receiver's output latency: t_valid = t_receive - latency (live), and the\n\
             # latency of the UTC -> log-clock mapping in --replay (as `gpsdr replay`'s).\n\
             # The default is the u-blox M8's median on the comma2k19 RAV4 minute.\n\
             latency_ms = {lat}\n\
             # header.source_instance of every fix (a second receiver would be 1).\n\
             source_instance = {inst}\n\
             \n\
             [status]\n\
             # Counters are logged this often (0: only at exit).\n\
             interval_s = {status}\n",
            device = self.device.display().to_string(),
            bauds = BAUDS,
            baud = self.baud,
            auto = AUTO_BAUDS,
            probe_lines = PROBE_VALID_LINES,
            probe = self.baud_probe.as_millis(),
            rt = self.read_timeout.as_millis(),
            bmin = self.reopen_backoff_min.as_millis(),
            bmax = self.reopen_backoff_max.as_millis(),
            sil = self.silence_timeout.as_millis(),
            learn = self.cycles_to_learn,
            lat = self.latency.as_millis(),
            inst = self.source_instance,
            status = self.status_interval.as_secs(),
        )
    }
}

impl gpsdr_process::ConfigFile for Config {
    type Error = anyhow::Error;
    /// No key holds a path: `base` is not used.
    fn from_toml(text: &str, _base: &std::path::Path) -> anyhow::Result<Config> {
        Config::from_toml(text)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_example_file_is_the_defaults_printed() {
        let defaults = Config::from_toml("").unwrap();
        let example = include_str!("../../../systemd/gpsdr-gps.toml");
        assert_eq!(
            defaults.to_toml(),
            example,
            "regenerate: gpsdr-gps --print-config"
        );
        assert_eq!(Config::from_toml(example).unwrap(), defaults);
    }

    #[test]
    fn the_default_latency_is_the_drive_folders() {
        let drive = gpsdr_decode::gps_time::ValidityConfig::default().latency;
        assert_eq!(drive.span().as_ns(), DEFAULT_LATENCY_MS as i64 * 1_000_000);
    }

    #[test]
    fn printed_config_reads_back_equal() {
        let c = Config::from_toml(
            "[serial]\ndevice = \"/dev/ttyUSB3\"\nbaud = 4800\nread_timeout_ms = 50\n[fix]\nlatency_ms = 80\n",
        )
        .unwrap();
        assert_eq!(c.baud, Baud::Fixed(4800));
        let auto = Config::from_toml("[serial]\nbaud = \"auto\"\nbaud_probe_ms = 800\n").unwrap();
        assert_eq!(
            (auto.baud, auto.baud_probe),
            (Baud::Auto, Duration::from_millis(800))
        );
        assert_eq!(Config::from_toml(&auto.to_toml()).unwrap(), auto);
        assert_eq!(c.latency, Duration::from_millis(80));
        assert_eq!(Config::from_toml(&c.to_toml()).unwrap(), c);
    }

    #[test]
    fn bad_values_and_unknown_keys_are_refused() {
        for bad in [
            "[serial]\nbaud = 4801\n",
            "[serial]\nbaud = \"fast\"\n",
            "[serial]\nbaud = \"auto\"\nbaud_probe_ms = 10\n",
            "[serial]\nread_timeout_ms = 0\n",
            "[serial]\nreopen_backoff_min_ms = 9000\n",
            "[serial]\nspeed = 4800\n",
            "[epoch]\nsilence_timeout_ms = 10\n",
            "[fix]\nlatency = 3\n",
            "baud = 4800\n",
        ] {
            assert!(Config::from_toml(bad).is_err(), "accepted: {bad}");
        }
    }
}
