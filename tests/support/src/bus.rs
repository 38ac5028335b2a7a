//! One test's private bus.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};

/// One test's bus: its own iceoryx2 prefix and root, and a scratch folder. The folder,
/// the root (inside it) and the prefix's files in `/dev/shm` are removed on drop.
///
/// The prefix holds the process id and a counter, so two buses are never the same, in
/// one process (tests run as threads) or across processes (nextest).
pub struct TestBus {
    /// iceoryx2's file name prefix (`GPSDR_IOX2_PREFIX`).
    pub prefix: String,
    /// iceoryx2's root directory (`GPSDR_IOX2_ROOT`), with a trailing `/`.
    pub root: String,
    /// The scratch folder (config files, logs, drives), made empty on creation.
    pub dir: PathBuf,
}

static BUSES: AtomicUsize = AtomicUsize::new(0);

impl TestBus {
    /// A new bus for the test `name` (its letters and digits, at most 12, go into the prefix).
    pub fn new(name: &str) -> TestBus {
        let pid = std::process::id();
        let n = BUSES.fetch_add(1, Ordering::Relaxed);
        let tag: String = name
            .chars()
            .filter(char::is_ascii_alphanumeric)
            .take(12)
            .collect();
        let dir = std::env::temp_dir().join(format!("gpsdr-test-{tag}-{pid}-{n}"));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        TestBus {
            prefix: format!("gpsdrt{pid}x{n}{tag}_"),
            root: format!("{}/", dir.join("iox2").display()),
            dir,
        }
    }

    /// `exe` on this bus, standard input closed.
    pub fn cmd(&self, exe: impl AsRef<Path>) -> Command {
        let mut c = Command::new(exe.as_ref());
        self.env(&mut c).stdin(Stdio::null());
        c
    }

    /// Puts `cmd` on this bus (its environment).
    pub fn env<'a>(&self, cmd: &'a mut Command) -> &'a mut Command {
        cmd.env("GPSDR_IOX2_PREFIX", &self.prefix)
            .env("GPSDR_IOX2_ROOT", &self.root)
    }

    /// Writes `text` to `file` in the scratch folder; its path.
    pub fn write(&self, file: &str, text: &str) -> PathBuf {
        let p = self.dir.join(file);
        std::fs::write(&p, text).unwrap();
        p
    }

    /// The bus's files in `/dev/shm`.
    pub fn shm_files(&self) -> Vec<PathBuf> {
        std::fs::read_dir("/dev/shm")
            .into_iter()
            .flatten()
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().starts_with(&self.prefix))
            .map(|e| e.path())
            .collect()
    }

    /// The bus as gpsdr-ipc-types opens it in this process.
    #[cfg(feature = "ipc")]
    pub fn bus_config(&self) -> gpsdr_ipc_types::BusConfig {
        gpsdr_ipc_types::BusConfig {
            prefix: Some(self.prefix.clone()),
            root: Some(self.root.clone()),
        }
    }
}

impl Drop for TestBus {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
        for f in self.shm_files() {
            let _ = std::fs::remove_file(f);
        }
    }
}
