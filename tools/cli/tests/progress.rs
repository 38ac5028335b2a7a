//! Progress on long work (issue 29): a bar redrawn in place when standard error is a
//! terminal (here a pseudo-terminal), plain lines when it is a pipe; standard output
//! carries the same bytes either way.

use std::fs::File;
use std::io::Read;
use std::os::fd::{AsRawFd, FromRawFd, OwnedFd};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

/// The bar's redraw: back to the line's start, erase it.
const REDRAW: &str = "\r\x1b[2K";

/// A pseudo-terminal: (master, slave), both closed on exec.
fn pty() -> (OwnedFd, OwnedFd) {
    let (mut master, mut slave) = (-1, -1);
    // SAFETY: openpty writes two fresh descriptors to the two ints; name, termios and
    // window size may be null.
    let rc = unsafe {
        libc::openpty(
            &mut master,
            &mut slave,
            std::ptr::null_mut(),
            std::ptr::null(),
            std::ptr::null(),
        )
    };
    assert_eq!(rc, 0, "openpty: {}", std::io::Error::last_os_error());
    // SAFETY: both were just opened and are owned by nothing else.
    let (master, slave) = unsafe { (OwnedFd::from_raw_fd(master), OwnedFd::from_raw_fd(slave)) };
    for fd in [&master, &slave] {
        // SAFETY: setting a flag on a descriptor this function owns. Without it a child
        // another test spawns meanwhile could keep the terminal open.
        assert_eq!(
            unsafe { libc::fcntl(fd.as_raw_fd(), libc::F_SETFD, libc::FD_CLOEXEC) },
            0
        );
    }
    (master, slave)
}

/// Runs `gpsdr ARGS` with standard error on a pseudo-terminal (standard output a pipe):
/// what it wrote on each.
fn on_a_terminal(args: &[&str]) -> (Output, String) {
    run_on_a_terminal(args, false)
}

/// `gpsdr ARGS` with standard error and, if `stdout_too`, standard output on a
/// pseudo-terminal: the output (standard output's if on a pipe), and what the terminal got.
fn run_on_a_terminal(args: &[&str], stdout_too: bool) -> (Output, String) {
    let (master, slave) = pty();
    let child = {
        let mut c = Command::new(env!("CARGO_BIN_EXE_gpsdr"));
        let out = if stdout_too {
            Stdio::from(slave.try_clone().unwrap())
        } else {
            Stdio::piped()
        };
        c.args(args).stdout(out).stderr(slave);
        c.spawn().unwrap()
        // The Command and with it this process's copy of the slave are dropped here, so
        // the master reads EIO once the child has exited.
    };
    let reader = std::thread::spawn(move || {
        let mut m = File::from(master);
        let mut got = Vec::new();
        let mut buf = [0u8; 4096];
        loop {
            match m.read(&mut buf) {
                Ok(0) | Err(_) => break,
                Ok(n) => got.extend_from_slice(&buf[..n]),
            }
        }
        String::from_utf8_lossy(&got).into_owned()
    });
    let out = child.wait_with_output().unwrap();
    (out, reader.join().unwrap())
}

/// Runs `gpsdr ARGS` with standard output and error on pipes.
fn on_a_pipe(args: &[&str]) -> (Output, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_gpsdr"))
        .args(args)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    (out, err)
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gpsdr-cli-progress-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// `gpsdr sim --scenario demo` (341 s of drive, above the 300 s a replay needs to show
/// progress) into `dir`.
fn sim_args(dir: &Path) -> Vec<&str> {
    vec!["sim", "--scenario", "demo", "--out", dir.to_str().unwrap()]
}

fn assert_plain(err: &str) {
    assert!(
        !err.contains('\x1b') && !err.contains('\r'),
        "no escape sequence on a pipe: {err:?}"
    );
}

#[test]
fn gpsdr_sim_draws_a_bar_on_a_terminal() {
    let dir = temp("sim-tty");
    let (out, err) = on_a_terminal(&sim_args(&dir));
    assert!(out.status.success(), "{err}");
    assert!(
        err.starts_with(&format!("{REDRAW}gpsdr sim [>{}] 0/2", " ".repeat(23))),
        "the empty bar first: {err:?}"
    );
    assert!(
        err.contains(&format!("{REDRAW}gpsdr sim [{}>", "=".repeat(12)))
            && err.contains("1/2")
            && err.contains("writing 341 s of drive to"),
        "half the bar while writing: {err:?}"
    );
    assert!(
        err.ends_with(REDRAW),
        "the bar is erased at the end: {err:?}"
    );
    assert!(!err.contains('\n'), "nothing but the bar: {err:?}");
    let files = String::from_utf8(out.stdout).unwrap();
    assert!(files.lines().any(|l| l.ends_with("can.log")), "{files}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn gpsdr_sim_prints_a_line_per_stage_on_a_pipe() {
    let dir = temp("sim-pipe");
    let (out, err) = on_a_pipe(&sim_args(&dir));
    assert!(out.status.success(), "{err}");
    assert_plain(&err);
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 2, "{err}");
    assert!(
        lines[0].starts_with("gpsdr sim: simulating demo (seed 1) (1 of 2, "),
        "{err}"
    );
    assert!(
        lines[1].starts_with(&format!(
            "gpsdr sim: writing 341 s of drive to {} (2 of 2, ",
            dir.display()
        )),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn gpsdr_replay_of_a_long_drive_draws_a_bar_on_a_terminal_and_lines_on_a_pipe() {
    let dir = temp("replay");
    let (sim, err) = on_a_pipe(&sim_args(&dir));
    assert!(sim.status.success(), "{err}");
    let d = dir.to_str().unwrap();

    let (tty, err) = on_a_terminal(&["replay", d]);
    assert!(tty.status.success(), "{err}");
    assert!(
        err.starts_with(&format!("{REDRAW}gpsdr replay [>")),
        "the bar from the first pose: {err:?}"
    );
    // Redrawn at each percent: every step of the bar is drawn, up to nearly full.
    for filled in [1, 12, 23] {
        let bar = format!("{REDRAW}gpsdr replay [{}>", "=".repeat(filled));
        assert!(err.contains(&bar), "{bar:?} in {err:?}");
    }
    assert!(err.contains("/341 s of drive"), "{err:?}");
    let redraws = err.matches(REDRAW).count();
    assert!((90..=110).contains(&redraws), "{redraws} redraws");
    // The bar is erased, then the summary as on a pipe.
    let (bar, summary) = err.rsplit_once(REDRAW).unwrap();
    assert!(!bar.contains('\n'), "the bar stays on one line: {bar:?}");
    assert!(
        summary.starts_with("gpsdr replay: 34118 poses over 342.0 s;") && summary.ends_with("\r\n"),
        "{summary:?}"
    );

    let (pipe, err) = on_a_pipe(&["replay", d]);
    assert!(pipe.status.success(), "{err}");
    assert_plain(&err);
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(
        lines.len(),
        10,
        "a line at each tenth, then the summary: {err}"
    );
    for (i, l) in lines[..9].iter().enumerate() {
        let pct = format!("gpsdr replay: {} % (", 10 * (i + 1));
        assert!(
            l.starts_with(&pct) && l.contains(" of 341 s of drive, "),
            "{l}"
        );
    }
    assert!(lines[9].starts_with("gpsdr replay: 34118 poses"), "{err}");

    // Standard output: the poses only, the same bytes either way.
    assert!(pipe.stdout.starts_with(b"t_s,"));
    assert_eq!(tty.stdout.len(), pipe.stdout.len());
    assert!(tty.stdout == pipe.stdout, "the poses differ");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn gpsdr_replay_printing_its_poses_on_the_terminal_keeps_the_lines() {
    let dir = temp("replay-both");
    let (sim, err) = on_a_pipe(&sim_args(&dir));
    assert!(sim.status.success(), "{err}");
    // The poses would tear a bar on the same terminal.
    let (out, term) = run_on_a_terminal(&["replay", dir.to_str().unwrap()], true);
    assert!(out.status.success(), "{term}");
    assert!(!term.contains(REDRAW), "no bar");
    assert!(term.starts_with("t_s,"), "{}", &term[..200.min(term.len())]);
    for pct in (10..=90).step_by(10) {
        let line = format!("\r\ngpsdr replay: {pct} % (");
        assert_eq!(term.matches(&line).count(), 1, "{line:?}");
    }
    let _ = std::fs::remove_dir_all(dir);
}

/// A `gpsdrd --record` folder of `secs` seconds of gyro at 100 Hz (a pose each).
fn recording(dir: &Path, secs: i64) {
    use gpsdr_daemon::merge::Input;
    use gpsdr_daemon::record::{Recorder, RecordingMeta};
    use gpsdr_ipc_types::GyroSampleV1;
    let meta = RecordingMeta::new(
        "car",
        "abc",
        gpsdr_fusion::AidingMode::MotionAided,
        0.01,
        None,
        0.42,
        &Default::default(),
    );
    let mut rec = Recorder::create(dir, &meta, None).unwrap();
    for i in 0..secs * 100 {
        let mut g = GyroSampleV1::default();
        g.header.t_valid_ns = 5_000_000_000 + i * 10_000_000;
        g.header.t_receive_ns = g.header.t_valid_ns;
        g.header.seq = i as u64;
        g.valid_mask = gpsdr_ipc_types::gyro::gyro_valid::YAW_RATE;
        rec.write(&Input::Gyro(g)).unwrap();
    }
    rec.flush().unwrap();
}

#[test]
fn gpsdr_replay_of_a_recording_counts_the_drive_time() {
    let dir = temp("recording");
    recording(&dir, 400);
    let d = dir.to_str().unwrap();
    // Its length is not known ahead: a marker moving along the bar, the drive time so far.
    let (tty, err) = on_a_terminal(&["replay", d]);
    assert!(tty.status.success(), "{err}");
    for marker in ["[<=>", "[ <=>", "[  <=>"] {
        assert!(
            err.contains(&format!("{REDRAW}gpsdr replay {marker}")),
            "{marker}: {err:?}"
        );
    }
    assert!(
        err.contains("] 390 s of drive  ") && !err.contains(" left"),
        "{err:?}"
    );
    let summary = err.rsplit_once(REDRAW).unwrap().1;
    assert!(
        summary.starts_with("gpsdr replay: recording of gpsdr"),
        "{summary:?}"
    );
    assert!(summary.contains(" 40000 poses, complete"), "{summary:?}");
    // On a pipe a line each 300 s of drive.
    let (pipe, err) = on_a_pipe(&["replay", d]);
    assert!(pipe.status.success(), "{err}");
    assert_plain(&err);
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 2, "{err}");
    assert!(
        lines[0].starts_with("gpsdr replay: 300 s of drive, 30001 poses ("),
        "{err}"
    );
    assert!(tty.stdout == pipe.stdout, "the poses differ");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn gpsdr_replay_of_a_short_drive_shows_no_progress() {
    let rav4 = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/rav4/drive");
    let (out, err) = on_a_terminal(&["replay", rav4.to_str().unwrap()]);
    assert!(out.status.success(), "{err}");
    assert!(
        err.starts_with("gpsdr replay: 4974 poses over 60.0 s;") && !err.contains('\x1b'),
        "a minute of drive: the summary only: {err:?}"
    );
}
