//! A WaitSet loop that ends on SIGINT or SIGTERM, not on every interrupted wait.
//!
//! iceoryx2's `WaitSetRunResult::Interrupt` is any `EINTR` of the wait, not only SIGINT:
//! a process stopped and continued (SIGSTOP and SIGCONT, a shell's Ctrl-Z and `fg`, the
//! cgroup freezer) gets one too. gpsdrd, `gpsdr sub` and `gpsdr nmea-out` took it for
//! SIGINT and ended there (found by the soak, docs/RELIABILITY.md, issue 30). Here an
//! interrupt ends the loop only when iceoryx2's signal handler saw SIGINT or SIGTERM;
//! otherwise the wait resumes.

use iceoryx2::prelude::*;
use iceoryx2::waitset::{WaitSetRunError, WaitSetRunResult};
use iceoryx2_bb_posix::signal::{NonFatalFetchableSignal, SignalHandler};

/// What a wait's result means for a loop that runs until SIGINT or SIGTERM: `None` to
/// wait again (an interrupt by another signal), else the result, an interrupt named by
/// its signal (SIGTERM as [`WaitSetRunResult::TerminationRequest`]).
pub fn resolve(r: WaitSetRunResult) -> Option<WaitSetRunResult> {
    if r != WaitSetRunResult::Interrupt {
        return Some(r);
    }
    match SignalHandler::last_signal() {
        Some(NonFatalFetchableSignal::Interrupt) => Some(WaitSetRunResult::Interrupt),
        Some(NonFatalFetchableSignal::Terminate) => Some(WaitSetRunResult::TerminationRequest),
        _ => None,
    }
}

/// `WaitSet::wait_and_process` until SIGINT, SIGTERM or the callback's stop.
pub fn wait_and_process_until_signal<S: Service>(
    waitset: &WaitSet<S>,
    mut on_wake: impl FnMut(WaitSetAttachmentId<S>) -> CallbackProgression,
) -> Result<WaitSetRunResult, WaitSetRunError> {
    loop {
        if let Some(r) = resolve(waitset.wait_and_process(&mut on_wake)?) {
            return Ok(r);
        }
    }
}
