//! Shared by gpsdr-can's process tests: the binary, the test data, and the process with
//! its log read line by line.
#![allow(dead_code)]

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{Receiver, channel};
use std::time::{Duration, Instant};

use gpsdr_ipc_types::BusConfig;

/// How long a log line may take to come.
pub const WAIT: Duration = Duration::from_secs(120);

/// `gpsdr-can`: nextest's path (an archive replayed in the VM), else cargo's.
pub fn bin() -> PathBuf {
    for k in ["NEXTEST_BIN_EXE_gpsdr-can", "NEXTEST_BIN_EXE_gpsdr_can"] {
        if let Ok(p) = std::env::var(k) {
            return p.into();
        }
    }
    env!("CARGO_BIN_EXE_gpsdr-can").into()
}

/// A path under the workspace's `tests/data/`.
pub fn data(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data")
        .join(rel)
}

/// The first `n` 0x024 (KINEMATICS, yaw rate) frames on the RAV4 log's can0: their data.
pub fn yaw_frames(n: usize) -> Vec<[u8; 8]> {
    std::fs::read_to_string(data("rav4/raw_can.candump.log"))
        .unwrap()
        .lines()
        .filter_map(|l| {
            let mut w = l.split_whitespace().skip(1);
            (w.next()? == "can0").then_some(())?;
            w.next()?.strip_prefix("024#").map(str::to_owned)
        })
        .take(n)
        .map(|hex| {
            let mut b = [0u8; 8];
            for (i, out) in b.iter_mut().enumerate() {
                *out = u8::from_str_radix(&hex[2 * i..2 * i + 2], 16).unwrap();
            }
            b
        })
        .collect()
}

/// A classic `struct can_frame`: id (little-endian u32), length, 3 bytes of padding, data.
pub fn can_frame(id: u32, data: &[u8; 8]) -> [u8; 16] {
    let mut f = [0u8; 16];
    f[..4].copy_from_slice(&id.to_le_bytes());
    f[4] = 8;
    f[8..].copy_from_slice(data);
    f
}

/// Removes the shared-memory files a test's bus (iceoryx2 `prefix`) left in /dev/shm.
pub fn remove_shm(prefix: &str) {
    for e in std::fs::read_dir("/dev/shm")
        .into_iter()
        .flatten()
        .flatten()
    {
        if e.file_name().to_string_lossy().starts_with(prefix) {
            std::fs::remove_file(e.path()).ok();
        }
    }
}

/// The number after `key=` in a `key=value` log line.
pub fn field(line: &str, key: &str) -> u64 {
    line.split_whitespace()
        .find_map(|w| w.strip_prefix(&format!("{key}=")))
        .unwrap_or_else(|| panic!("no {key} in {line}"))
        .parse()
        .unwrap()
}

/// A running process and its standard error, line by line (echoed to ours, each line
/// prefixed with its name).
pub struct Proc {
    pub name: &'static str,
    pub child: Child,
    pub log: Receiver<String>,
}

/// `gpsdr-can ARGS` on `bus`.
pub fn spawn(bus: &BusConfig, args: &[&str]) -> Proc {
    Proc::spawn("gpsdr-can", bus, &bin(), args)
}

impl Proc {
    /// `exe ARGS` on `bus`, its standard error read by a thread.
    pub fn spawn(name: &'static str, bus: &BusConfig, exe: &Path, args: &[&str]) -> Proc {
        let mut child = Command::new(exe)
            .args(args)
            .env("GPSDR_IOX2_PREFIX", bus.prefix.as_ref().unwrap())
            .env("GPSDR_IOX2_ROOT", bus.root.as_ref().unwrap())
            .stdin(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("starting {}: {e}", exe.display()));
        let (tx, rx) = channel();
        let err = BufReader::new(child.stderr.take().unwrap());
        std::thread::spawn(move || {
            for l in err.lines().map_while(Result::ok) {
                eprintln!("[{name}] {l}");
                if tx.send(l).is_err() {
                    break;
                }
            }
        });
        Proc {
            name,
            child,
            log: rx,
        }
    }

    /// Log lines until one contains `what` (at most [`WAIT`]); that line.
    pub fn wait_log(&self, what: &str) -> String {
        let end = Instant::now() + WAIT;
        loop {
            match self
                .log
                .recv_timeout(end.saturating_duration_since(Instant::now()))
            {
                Ok(l) if l.contains(what) => return l,
                Ok(_) => {}
                Err(e) => panic!("{}: no log line with {what:?} ({e})", self.name),
            }
        }
    }

    /// SIGTERM; the log line containing `what`; asserts a clean exit.
    pub fn terminate(mut self, what: &str) -> String {
        let st = Command::new("kill")
            .args(["-TERM", &self.child.id().to_string()])
            .status()
            .unwrap();
        assert!(st.success());
        let line = self.wait_log(what);
        let st = self.child.wait().unwrap();
        assert!(st.success(), "{} exited with {st}", self.name);
        line
    }
}
