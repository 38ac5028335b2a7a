//! A process's configuration file: read once as a trusted file, then parsed and
//! validated by the process's own configuration type ([`ConfigFile`]).

use std::error::Error;
use std::path::{Path, PathBuf};

use gpsdr_decode::trusted_file::{self, TrustedFileError};

/// Where relative paths in the built-in defaults start (no file given).
pub const DEFAULT_CONFIG_DIR: &str = "/etc/gpsdr";

/// A process's validated configuration, made from its TOML text.
pub trait ConfigFile: Sized {
    /// Why a text is refused (its message names the key).
    type Error: Into<Box<dyn Error + Send + Sync>>;
    /// Parses and validates `text`; `base` is the directory relative paths start from.
    fn from_toml(text: &str, base: &Path) -> Result<Self, Self::Error>;
}

/// Why [`load_config`] failed.
#[derive(Debug, thiserror::Error)]
pub enum LoadConfigError {
    /// The file could not be read, or is not to be trusted (too large, world-writable).
    #[error(transparent)]
    Read(#[from] TrustedFileError),
    /// The file was read; what it says is refused (the cause says why).
    #[error("{}", path.display())]
    Invalid {
        path: PathBuf,
        #[source]
        source: Box<dyn Error + Send + Sync>,
    },
    /// The built-in defaults are refused: a bug.
    #[error(transparent)]
    Defaults(Box<dyn Error + Send + Sync>),
}

/// Reads the config file `path` (relative paths in it start from its directory), or
/// the built-in defaults without one.
pub fn load_config<C: ConfigFile>(path: Option<&Path>) -> Result<C, LoadConfigError> {
    match path {
        Some(p) => {
            let text = trusted_file::read_to_string(p, trusted_file::MAX_CONFIG_BYTES)?;
            let base = p.parent().unwrap_or(Path::new("."));
            C::from_toml(&text, base).map_err(|e| LoadConfigError::Invalid {
                path: p.to_owned(),
                source: e.into(),
            })
        }
        None => C::from_toml("", Path::new(DEFAULT_CONFIG_DIR))
            .map_err(|e| LoadConfigError::Defaults(e.into())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A config that is one relative path, refused when empty.
    #[derive(Debug, PartialEq)]
    struct Named(PathBuf);

    #[derive(Debug, thiserror::Error)]
    #[error("name is empty")]
    struct Empty;

    impl ConfigFile for Named {
        type Error = Empty;
        fn from_toml(text: &str, base: &Path) -> Result<Self, Empty> {
            let name = text.trim();
            let name = if text.is_empty() { "default" } else { name };
            if name.is_empty() {
                return Err(Empty);
            }
            Ok(Named(base.join(name)))
        }
    }

    #[test]
    fn a_file_is_read_relative_to_its_directory_and_refusals_name_it() {
        let dir = std::env::temp_dir().join(format!("gpsdr-process-cfg-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("x.toml");
        assert_eq!(
            load_config::<Named>(None).unwrap(),
            Named(Path::new(DEFAULT_CONFIG_DIR).join("default"))
        );
        std::fs::write(&file, "car").unwrap();
        assert_eq!(
            load_config::<Named>(Some(&file)).unwrap(),
            Named(dir.join("car"))
        );
        std::fs::write(&file, " ").unwrap();
        let e = load_config::<Named>(Some(&file)).unwrap_err();
        assert_eq!(e.to_string(), file.display().to_string());
        assert_eq!(e.source().unwrap().to_string(), "name is empty");
        let e = load_config::<Named>(Some(&dir.join("missing.toml"))).unwrap_err();
        assert!(
            matches!(&e, LoadConfigError::Read(r) if r.is_not_found()),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
