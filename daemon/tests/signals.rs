//! gpsdrd ends on SIGINT and SIGTERM only: stopped and continued (SIGSTOP and SIGCONT, a
//! shell's Ctrl-Z and `fg`, the cgroup freezer) it runs on. iceoryx2 reports the wait's
//! EINTR after a SIGCONT as `Interrupt`, which gpsdrd took for SIGINT: it ended, with
//! its exit save, whenever it was continued (found by the soak, docs/RELIABILITY.md).

mod common;

use std::path::Path;
use std::time::Duration;

use gpsdr_test_support::{Proc, TestBus, signal};

#[test]
fn a_stopped_and_continued_gpsdrd_runs_on_until_sigterm() {
    let bus = TestBus::new("sigcont");
    let cfg = common::procs::gpsdrd_config(&bus, &common::rav4());
    let mut daemon = Proc::spawn(
        "gpsdrd",
        bus.cmd(Path::new(env!("CARGO_BIN_EXE_gpsdrd")))
            .arg("--config")
            .arg(&cfg),
    );
    daemon.wait_log("gpsdrd started");
    for _ in 0..3 {
        signal(daemon.child.id(), "STOP");
        std::thread::sleep(Duration::from_millis(300));
        signal(daemon.child.id(), "CONT");
        std::thread::sleep(Duration::from_millis(300));
        assert!(
            daemon.child.try_wait().unwrap().is_none(),
            "gpsdrd ended when continued"
        );
    }
    daemon.terminate("exit on SIGTERM");
}
