//! Reading a file gpsdr's processes trust (configuration, car mapping, DBC,
//! calibration): refused when it is larger than it can sensibly be, or writable by every
//! user (then any local program could steer the daemon). docs/SECURITY.md, "Loaders".

use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};

/// Most bytes of a TOML configuration, a mapping or a calibration file.
pub const MAX_CONFIG_BYTES: u64 = 256 * 1024;
/// Most bytes of a DBC file (opendbc's largest are a few hundred KiB).
pub const MAX_DBC_BYTES: u64 = 8 * 1024 * 1024;

#[derive(Debug, thiserror::Error)]
pub enum TrustedFileError {
    #[error("reading {path}: {source}")]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path} is {len} bytes; at most {max} are accepted for this kind of file")]
    TooLarge { path: PathBuf, len: u64, max: u64 },
    #[error(
        "{path} is writable by every user (mode {mode:04o}), so any local program could change \
         what gpsdr does; refusing it (chmod o-w {path})"
    )]
    WorldWritable { path: PathBuf, mode: u32 },
}

impl TrustedFileError {
    /// Whether the file is simply not there.
    pub fn is_not_found(&self) -> bool {
        matches!(self, TrustedFileError::Read { source, .. } if source.kind() == std::io::ErrorKind::NotFound)
    }
}

/// The file's text, after the size and permission checks (following symlinks).
pub fn read_to_string(path: &Path, max_bytes: u64) -> Result<String, TrustedFileError> {
    let err = |source| TrustedFileError::Read {
        path: path.into(),
        source,
    };
    let meta = std::fs::metadata(path).map_err(err)?;
    let mode = meta.permissions().mode();
    if mode & 0o002 != 0 {
        return Err(TrustedFileError::WorldWritable {
            path: path.into(),
            mode: mode & 0o7777,
        });
    }
    if meta.len() > max_bytes {
        return Err(TrustedFileError::TooLarge {
            path: path.into(),
            len: meta.len(),
            max: max_bytes,
        });
    }
    let bytes = std::fs::read(path).map_err(err)?;
    // A file that grew between the check and the read is still held to the limit.
    if bytes.len() as u64 > max_bytes {
        return Err(TrustedFileError::TooLarge {
            path: path.into(),
            len: bytes.len() as u64,
            max: max_bytes,
        });
    }
    String::from_utf8(bytes)
        .map_err(|e| err(std::io::Error::new(std::io::ErrorKind::InvalidData, e)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn too_large_and_world_writable_files_are_refused_by_name() {
        let dir = std::env::temp_dir().join(format!("gpsdr-trusted-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let ok = dir.join("ok.toml");
        std::fs::write(&ok, "a = 1\n").unwrap();
        std::fs::set_permissions(&ok, std::fs::Permissions::from_mode(0o644)).unwrap();
        assert_eq!(read_to_string(&ok, 100).unwrap(), "a = 1\n");
        let e = read_to_string(&ok, 3).unwrap_err();
        assert!(
            matches!(e, TrustedFileError::TooLarge { len: 6, max: 3, .. }),
            "{e}"
        );
        std::fs::set_permissions(&ok, std::fs::Permissions::from_mode(0o666)).unwrap();
        let e = read_to_string(&ok, 100).unwrap_err();
        assert!(
            e.to_string().contains("writable by every user (mode 0666)"),
            "{e}"
        );
        let e = read_to_string(&dir.join("missing"), 100).unwrap_err();
        assert!(e.is_not_found());
        std::fs::write(dir.join("bin"), [0xff, 0xfe]).unwrap();
        assert!(read_to_string(&dir.join("bin"), 100).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
