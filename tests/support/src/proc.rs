//! A process with its log.

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{Receiver, channel};
use std::time::{Duration, Instant};

/// A running process and its standard error, line by line (a thread echoes each line
/// to ours, prefixed with the process's name, and passes it on).
pub struct Proc {
    pub name: String,
    pub child: Child,
    pub log: Receiver<String>,
    /// How long [`Proc::wait_log`] waits for a line ([`Proc::WAIT`] unless set).
    pub wait: Duration,
}

impl Proc {
    /// The default wait for a log line.
    pub const WAIT: Duration = Duration::from_secs(120);

    /// Spawns `cmd` (standard input closed, standard error read by a thread).
    pub fn spawn(name: &str, cmd: &mut Command) -> Proc {
        let mut child = cmd
            .stdin(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("starting {name} ({cmd:?}): {e}"));
        let (tx, rx) = channel();
        let err = BufReader::new(child.stderr.take().unwrap());
        let tag = name.to_owned();
        std::thread::spawn(move || {
            for l in err.lines().map_while(Result::ok) {
                eprintln!("[{tag}] {l}");
                if tx.send(l).is_err() {
                    break;
                }
            }
        });
        Proc {
            name: name.to_owned(),
            child,
            log: rx,
            wait: Self::WAIT,
        }
    }

    /// The same, waiting at most `wait` for a log line.
    pub fn waiting(mut self, wait: Duration) -> Proc {
        self.wait = wait;
        self
    }

    /// Log lines until one contains `what` (at most [`Proc::wait`]); that line.
    pub fn wait_log(&self, what: &str) -> String {
        let end = Instant::now() + self.wait;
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

    /// Waits for the process to end by itself: the log line containing `what`, then
    /// asserts a clean exit.
    pub fn finish(mut self, what: &str) -> String {
        let line = self.wait_log(what);
        self.assert_clean_exit();
        line
    }

    /// SIGTERM; the log line containing `what`; asserts a clean exit.
    pub fn terminate(mut self, what: &str) -> String {
        signal(self.child.id(), "TERM");
        let line = self.wait_log(what);
        self.assert_clean_exit();
        line
    }

    /// SIGTERM; asserts a clean exit.
    pub fn stop(mut self) {
        signal(self.child.id(), "TERM");
        self.assert_clean_exit();
    }

    fn assert_clean_exit(&mut self) {
        let st = self.child.wait().unwrap();
        assert!(st.success(), "{} exited with {st}", self.name);
    }
}

/// Sends `sig` (`TERM`, `INT`, `KILL`, ...) to `pid` with kill(1); asserts it was sent.
pub fn signal(pid: u32, sig: &str) {
    let st = Command::new("kill")
        .arg(format!("-{sig}"))
        .arg(pid.to_string())
        .status()
        .unwrap();
    assert!(st.success(), "kill -{sig} {pid}");
}
