//! Shared by gpsdr-can's process tests: the binary, the test data, and the process with
//! its log read line by line.
#![allow(dead_code)]

use std::io::{BufRead, BufReader};
use std::path::PathBuf;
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

/// The number after `key=` in a `key=value` log line.
pub fn field(line: &str, key: &str) -> u64 {
    line.split_whitespace()
        .find_map(|w| w.strip_prefix(&format!("{key}=")))
        .unwrap_or_else(|| panic!("no {key} in {line}"))
        .parse()
        .unwrap()
}

/// A running gpsdr-can and its standard error, line by line (echoed to ours).
pub struct Proc {
    pub child: Child,
    pub log: Receiver<String>,
}

/// `gpsdr-can ARGS` on `bus`.
pub fn spawn(bus: &BusConfig, args: &[&str]) -> Proc {
    let mut child = Command::new(bin())
        .args(args)
        .env("GPSDR_IOX2_PREFIX", bus.prefix.as_ref().unwrap())
        .env("GPSDR_IOX2_ROOT", bus.root.as_ref().unwrap())
        .stdin(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (tx, rx) = channel();
    let err = BufReader::new(child.stderr.take().unwrap());
    std::thread::spawn(move || {
        for l in err.lines().map_while(Result::ok) {
            eprintln!("[gpsdr-can] {l}");
            if tx.send(l).is_err() {
                break;
            }
        }
    });
    Proc { child, log: rx }
}

impl Proc {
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
                Err(e) => panic!("no log line with {what:?} ({e})"),
            }
        }
    }
}
