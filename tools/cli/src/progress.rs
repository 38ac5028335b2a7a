//! Progress on long work (sweeps, calibration, simulation, long replays): a bar redrawn in
//! place when standard error is a terminal, plain lines otherwise (logs, CI, pipes).

use std::io::{IsTerminal, Write};
use std::time::Instant;

/// Whether to draw a bar: standard error is a terminal, and the work does not also print
/// to standard output on a terminal (which would tear the bar; the lines are kept then).
fn draws_a_bar(prints: bool) -> bool {
    std::io::stderr().is_terminal() && !(prints && std::io::stdout().is_terminal())
}

/// Draws `line` over the bar's line.
fn redraw(line: &str) {
    let mut e = std::io::stderr().lock();
    let _ = write!(e, "\r\x1b[2K{line}");
    let _ = e.flush();
}

/// The progress of `total` steps of `what`, started at `started`.
pub struct Progress {
    what: &'static str,
    total: usize,
    started: Instant,
    tty: bool,
}

impl Progress {
    /// `prints`: the work also prints to standard output between steps; where that is
    /// the same terminal a bar would be torn by it, so the lines are kept.
    pub fn new(what: &'static str, total: usize, started: Instant, prints: bool) -> Self {
        Progress {
            what,
            total,
            started,
            tty: draws_a_bar(prints),
        }
    }

    /// Step `done + 1` of the total begins, on `item`.
    pub fn step(&self, done: usize, item: &str) {
        let secs = self.started.elapsed().as_secs_f64();
        if self.tty {
            let count = format!("{done}/{}", self.total);
            let frac = done as f64 / self.total.max(1) as f64;
            redraw(&bar_line(self.what, Done::Part(frac), &count, secs, item));
        } else {
            eprintln!(
                "{}: {item} ({} of {}, {secs:.0} s so far)",
                self.what,
                done + 1,
                self.total
            );
        }
    }

    /// The work is done: the bar's line is ended (nothing without a terminal).
    pub fn finish(&self) {
        if self.tty {
            eprintln!(
                "\r\x1b[2K{}: {} done in {:.0} s",
                self.what,
                self.total,
                self.started.elapsed().as_secs_f64()
            );
        }
    }

    /// The work ended (done or failed) and says so itself: the bar is erased.
    pub fn clear(&self) {
        if self.tty {
            redraw("");
        }
    }
}

/// A drive shorter than this (seconds of drive) replays too quickly to show progress.
pub const LONG_DRIVE_S: f64 = 300.0;

/// Progress through a drive by its time (`gpsdr replay`), `total_s` seconds of it when
/// known. On a terminal a bar redrawn at each percent (a counter of the drive time when
/// the total is unknown); otherwise a line at each tenth (each [`LONG_DRIVE_S`] of drive
/// when unknown). Nothing for a drive shorter than [`LONG_DRIVE_S`]. Dropping it erases
/// the bar, so an error is printed on a clean line.
pub struct DriveProgress {
    what: &'static str,
    total_s: Option<f64>,
    started: Instant,
    tty: bool,
    on: bool,
    /// The bar is on the screen.
    drawn: bool,
    /// Redraws so far (the counter's marker moves with them).
    draws: usize,
    /// The next redraw or line at this much drive time.
    next_s: f64,
}

impl DriveProgress {
    /// `prints`: as [`Progress::new`]'s (the poses go to standard output).
    pub fn new(what: &'static str, total_s: Option<f64>, prints: bool) -> Self {
        DriveProgress {
            what,
            total_s,
            started: Instant::now(),
            tty: draws_a_bar(prints),
            on: total_s.is_none_or(|t| t >= LONG_DRIVE_S),
            drawn: false,
            draws: 0,
            next_s: 0.0,
        }
    }

    /// Drive time between two redraws (terminal) or two lines.
    fn every_s(&self) -> f64 {
        match (self.total_s, self.tty) {
            (Some(t), true) => t / 100.0,
            (Some(t), false) => t / 10.0,
            (None, true) => 10.0,
            (None, false) => LONG_DRIVE_S,
        }
    }

    /// The work has reached `drive_s` seconds into the drive, `poses` poses written.
    pub fn at(&mut self, drive_s: f64, poses: u64) {
        if !self.on || drive_s < self.next_s {
            return;
        }
        let every = self.every_s();
        self.next_s = ((drive_s / every).floor() + 1.0) * every;
        let secs = self.started.elapsed().as_secs_f64();
        if self.tty {
            let (done, count) = match self.total_s {
                Some(t) => (
                    Done::Part(drive_s / t),
                    format!("{:.0}/{t:.0} s of drive", drive_s.min(t)),
                ),
                None => (
                    Done::Unknown(self.draws),
                    format!("{drive_s:.0} s of drive"),
                ),
            };
            let poses = format!("{poses} poses");
            redraw(&bar_line(self.what, done, &count, secs, &poses));
            self.drawn = true;
            self.draws += 1;
        } else if drive_s > 0.0 {
            match self.total_s {
                Some(t) => eprintln!(
                    "{}: {:.0} % ({drive_s:.0} of {t:.0} s of drive, {secs:.0} s so far)",
                    self.what,
                    (drive_s / t * 100.0).min(100.0)
                ),
                None => eprintln!(
                    "{}: {drive_s:.0} s of drive, {poses} poses ({secs:.0} s so far)",
                    self.what
                ),
            }
        }
    }

    /// Erases the bar (before the command's own summary line).
    pub fn clear(&mut self) {
        if std::mem::take(&mut self.drawn) {
            redraw("");
        }
    }
}

impl Drop for DriveProgress {
    fn drop(&mut self) {
        self.clear();
    }
}

const WIDTH: usize = 24;

/// How much of the work is done: a fraction, or unknown (the `n`th redraw).
#[derive(Clone, Copy)]
enum Done {
    Part(f64),
    Unknown(usize),
}

/// `[=====>      ]`, or with the total unknown `[   <=>      ]`, the marker moving with
/// the redraws.
fn bar(done: Done) -> String {
    match done {
        Done::Part(f) => {
            // The small term keeps 1/3 of 24 at 8 where the float gives 7.999...
            let filled = ((f.clamp(0.0, 1.0) * WIDTH as f64 + 1e-9).floor() as usize).min(WIDTH);
            let mut bar = "=".repeat(filled);
            if filled < WIDTH {
                bar.push('>');
                bar.push_str(&" ".repeat(WIDTH - filled - 1));
            }
            format!("[{bar}]")
        }
        Done::Unknown(n) => {
            let span = WIDTH - 3;
            let i = n % (2 * span);
            let at = if i <= span { i } else { 2 * span - i };
            format!("[{}<=>{}]", " ".repeat(at), " ".repeat(span - at))
        }
    }
}

/// `what [=====>     ] 3/10  12 s, about 28 s left  item`: `done` of the work (`count`
/// says how much) in `secs` seconds; the time left from the pace so far, when known.
fn bar_line(what: &str, done: Done, count: &str, secs: f64, item: &str) -> String {
    let left = match done {
        Done::Part(f) if f > 0.0 => format!(", about {:.0} s left", secs / f * (1.0 - f.min(1.0))),
        _ => String::new(),
    };
    format!("{what} {} {count}  {secs:.0} s{left}  {item}", bar(done))
}

#[cfg(test)]
mod tests {
    use super::{Done, WIDTH, bar, bar_line};

    fn steps(what: &str, done: usize, total: usize, secs: f64, item: &str) -> String {
        let frac = Done::Part(done as f64 / total as f64);
        bar_line(what, frac, &format!("{done}/{total}"), secs, item)
    }

    #[test]
    fn the_bar_fills_with_the_steps_and_says_the_time_left() {
        let l = steps("gpsdr eval", 0, 10, 0.0, "a");
        assert_eq!(l, format!("gpsdr eval [>{}] 0/10  0 s  a", " ".repeat(23)));
        let l = steps("gpsdr eval", 5, 10, 30.0, "b");
        assert!(
            l.contains(&format!("[{}>", "=".repeat(12)))
                && l.contains("5/10  30 s, about 30 s left  b"),
            "{l}"
        );
        let l = steps("gpsdr eval", 10, 10, 60.0, "c");
        assert!(
            l.contains(&format!("[{}]", "=".repeat(24))) && l.contains("about 0 s left"),
            "{l}"
        );
        for total in 1..40 {
            for done in 0..=total {
                let l = steps("x", done, total, 1.0, "");
                assert_eq!(l.matches('=').count(), done * WIDTH / total, "{l}");
            }
        }
    }

    #[test]
    fn the_bar_follows_a_fraction_and_without_one_a_moving_marker() {
        let l = bar_line(
            "gpsdr replay",
            Done::Part(0.25),
            "85/342 s",
            1.0,
            "8500 poses",
        );
        assert_eq!(
            l,
            format!(
                "gpsdr replay [======>{}] 85/342 s  1 s, about 3 s left  8500 poses",
                " ".repeat(17)
            )
        );
        let l = bar_line("gpsdr replay", Done::Unknown(2), "85 s", 1.0, "8500 poses");
        assert_eq!(
            l,
            format!(
                "gpsdr replay [  <=>{}] 85 s  1 s  8500 poses",
                " ".repeat(19)
            )
        );
        for n in 0..100 {
            let b = bar(Done::Unknown(n));
            assert_eq!(b.len(), WIDTH + 2, "{n}: {b:?}");
            assert!(b.contains("<=>"), "{n}: {b:?}");
        }
        // Back and forth: the marker reaches the end, then turns.
        assert!(bar(Done::Unknown(WIDTH - 3)).ends_with("<=>]"));
        assert_eq!(bar(Done::Unknown(WIDTH - 2)), bar(Done::Unknown(WIDTH - 4)));
    }
}
