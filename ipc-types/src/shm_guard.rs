//! Closing a hole iceoryx2 0.10 leaves in `/dev/shm` (docs/SECURITY.md).
//!
//! iceoryx2 keeps one 16-byte global management file per prefix,
//! `/dev/shm/<prefix><hash>_node.<version>.global_mgmt`, created mode 0666 whatever the
//! umask. Any local user can overwrite it, after which no process of that prefix can
//! create a node (`NodeCreationFailure::UnableToGenerateUniqueNodeId`): the whole bus is
//! down. Every other file of the bus is 0600 or in directories 0750.
//!
//! [`Bus::open`](crate::Bus::open) calls [`check_owner`] before it creates its node (a
//! file of another uid there is refused with its path and owner) and [`restrict`] after
//! (mode 0600: only gpsdr's own uid may touch it; iceoryx2 needs no more).

use std::os::unix::fs::{MetadataExt, PermissionsExt};
use std::path::{Path, PathBuf};

const SHM_DIR: &str = "/dev/shm";

#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum ShmGuardError {
    #[error(
        "{path} belongs to uid {owner}, not to this process's uid {ours}: another user created \
         the bus's iceoryx2 management file (a denial of service); remove it as root, and \
         start gpsdr before other users' programs (docs/SECURITY.md)"
    )]
    OwnedByOther {
        path: PathBuf,
        owner: u32,
        ours: u32,
    },
    #[error("{path}: {why}")]
    Io { path: PathBuf, why: String },
}

/// The global management files of `prefix` (iceoryx2's default prefix is `iox2_`).
fn files(dir: &Path, prefix: &str) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    entries
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(prefix) && n.ends_with(".global_mgmt"))
        .map(|n| dir.join(n))
        .collect()
}

fn euid() -> u32 {
    // SAFETY: geteuid has no preconditions and cannot fail.
    unsafe { libc::geteuid() }
}

/// Refuses a management file of `prefix` owned by another uid.
pub fn check_owner(prefix: &str) -> Result<(), ShmGuardError> {
    check_owner_in(Path::new(SHM_DIR), prefix, euid())
}

/// Makes the management files of `prefix` (ours by now) mode 0600; returns how many
/// were changed.
pub fn restrict(prefix: &str) -> Result<usize, ShmGuardError> {
    restrict_in(Path::new(SHM_DIR), prefix, euid())
}

fn check_owner_in(dir: &Path, prefix: &str, ours: u32) -> Result<(), ShmGuardError> {
    for path in files(dir, prefix) {
        if let Ok(m) = std::fs::metadata(&path)
            && m.uid() != ours
        {
            return Err(ShmGuardError::OwnedByOther {
                path,
                owner: m.uid(),
                ours,
            });
        }
    }
    Ok(())
}

fn restrict_in(dir: &Path, prefix: &str, ours: u32) -> Result<usize, ShmGuardError> {
    check_owner_in(dir, prefix, ours)?;
    let mut changed = 0;
    for path in files(dir, prefix) {
        let io = |e: std::io::Error| ShmGuardError::Io {
            path: path.clone(),
            why: e.to_string(),
        };
        let m = std::fs::metadata(&path).map_err(io)?;
        if m.mode() & 0o077 != 0 {
            std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o600)).map_err(io)?;
            changed += 1;
        }
    }
    Ok(changed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_world_writable_management_file_becomes_0600_and_a_foreign_one_is_refused() {
        let dir = std::env::temp_dir().join(format!("gpsdr-shmguard-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("gx_abc_node.0_10_0.global_mgmt");
        std::fs::write(&f, [0u8; 16]).unwrap();
        std::fs::set_permissions(&f, std::fs::Permissions::from_mode(0o666)).unwrap();
        std::fs::write(dir.join("other_abc_node.0_10_0.global_mgmt"), [0u8; 16]).unwrap();
        let me = euid();
        assert_eq!(restrict_in(&dir, "gx_", me), Ok(1));
        assert_eq!(std::fs::metadata(&f).unwrap().mode() & 0o777, 0o600);
        assert_eq!(restrict_in(&dir, "gx_", me), Ok(0), "already 0600");
        let err = check_owner_in(&dir, "gx_", me + 1).unwrap_err();
        assert!(
            matches!(err, ShmGuardError::OwnedByOther { owner, .. } if owner == me),
            "{err}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
