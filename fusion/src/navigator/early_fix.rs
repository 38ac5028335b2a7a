//! A fix valid after the newest gyro sample: held until the gyro passes its time.
//!
//! In a file replay a fix is fed after the CAN samples up to its receive time, which is
//! its time of validity plus the receiver's latency, so the history always covers it.
//! Live, the daemon's merger feeds a fix without waiting for a CAN reader that has
//! fallen behind by more than that reader's deadline (a busy head unit starving one
//! process, or two log replays paced from different starts). Fed at once, such a fix met
//! a history clamped to its newest sample: its window closed at a time the gyro had not
//! reached, and its speed update divided the odometer's count up to the newest sample by
//! the whole time between fixes, reading the odometer scale short by the lead. Two
//! replays of the simulated demo drive at 5 times real time, started one after the
//! other (gpsdr-can's stream behind by under 1 s of drive time), learnt a scale of 0.470
//! m a pulse for replay's 0.414 and drove 74 m from replay's track at p99
//! (docs/RELIABILITY.md, item 5). Held until the gyro has
//! passed the fix's receive time, it is used where a replay in receive order uses it:
//! before the first CAN sample valid after that time.
//!
//! Held only while the gyro is alive: a fix more than [`super::gps_updates::MAX_FIX_LEAD`]
//! ahead of the newest gyro sample is used at once, as before (the gyro is silent and
//! the pose bridges it, [`Navigator::pose_without_gyro`]). At most one fix is held: a
//! newer one releases it first, so a stalled gyro delays GPS by at most one fix.

use super::gps_updates::MAX_FIX_LEAD;
use super::*;

impl Navigator {
    /// Whether `fix` is to wait for the gyro (see the module's documentation).
    pub(super) fn holds_for_gyro(&self, fix: &GpsFix) -> bool {
        self.last_gyro
            .is_some_and(|(t, _)| fix.t_valid > t && fix.t_valid - t <= MAX_FIX_LEAD)
    }

    /// A fix arrived: a held one goes first; this one is held or used.
    pub(super) fn take_fix(&mut self, fix: GpsFix) {
        if let Some(held) = self.held_fix.take() {
            self.use_fix(held);
        }
        if self.holds_for_gyro(&fix) {
            self.faults.fixes_held += 1;
            self.held_fix = Some(fix);
        } else {
            self.use_fix(fix);
        }
    }

    /// A CAN sample valid at `t` is about to be used: a held fix received before it goes
    /// first, as a replay in receive order feeds it (CAN before GPS at the same time).
    pub(super) fn release_fix_received_before(&mut self, t: MonoTime) {
        self.release_held_if(|f| f.t_receive.max(f.t_valid) < t);
    }

    /// The pose bridging a silent gyro has reached `t`: a fix held for it is used.
    pub(super) fn release_held_fix(&mut self, t: MonoTime) {
        self.release_held_if(|f| f.t_valid <= t);
    }

    fn release_held_if(&mut self, ready: impl Fn(&GpsFix) -> bool) {
        if let Some(fix) = self.held_fix.take_if(|f| ready(f)) {
            self.use_fix(fix);
        }
    }
}
