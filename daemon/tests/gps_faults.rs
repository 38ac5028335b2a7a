//! GPS faults through the real processes: the RAV4 minute's u-blox NMEA written to a
//! real pseudo-terminal at the drive's pace, read by `gpsdr-gps`, fused by `gpsdrd`
//! (its default live merge) with the drive's CAN from `gpsdr-can --replay`, the poses
//! and the status read by `gpsdr sub` (`common::live_gps` has the set-up and the time
//! base). Each test splices one kind of fault into the NMEA, prints its figures and
//! asserts them:
//!
//! - a frozen receiver (the same epoch again and again for 8 s, then recovering);
//! - multipath jumps of 50 to 500 m for 1 to 3 fixes, then a persistent shift;
//! - UTC stepping back (an earlier block of epochs sent again) and jumping 1 h ahead.

mod common;

use common::live_gps::{
    DriveRun, Epoch, EpochCtx, Truth, Written, displaced, enu_m, num, run_drive, utc_shifted_hours,
};
use gpsdr_ipc_types::pose::{fusion_mode, pose_flags};

/// The index of the first epoch at or after drive time `t_s`.
fn first_epoch_at(all: &[Epoch], t0_s: f64, t_s: f64) -> usize {
    all.iter().position(|e| e.t_boot_s - t0_s >= t_s).unwrap()
}

/// The stream's figures every test asserts ([`assert_stream`]), as a line to print.
fn stream_line(run: &DriveRun) -> String {
    let f = stream_figures(run);
    format!(
        "stream: {} poses received of {} published for {} gyro samples, largest gap {:.0} ms \
         (data clock), {} with a NaN, {} flagged GPS silent after the first fix; CAN replay {:.0} ms \
         behind its log at start, lag range {:.0}..{:.0} ms; {} epochs written ({} skipped before \
         gpsdr-gps read), {} fixes fed to the core, {} of them matched to their epoch",
        f.got,
        f.poses,
        f.gyro,
        f.gap_s * 1e3,
        f.nulls,
        f.silent,
        run.delta_ns as f64 * 1e-6,
        run.delta_range_ns.0 as f64 * 1e-6,
        run.delta_range_ns.1 as f64 * 1e-6,
        run.written.len(),
        run.skipped_at_start,
        run.fixes().len(),
        run.fixes().iter().filter(|f| f.2.is_some()).count(),
    )
}

struct StreamFigures {
    got: i64,
    poses: i64,
    gyro: i64,
    gap_s: f64,
    nulls: usize,
    silent: usize,
}

fn stream_figures(run: &DriveRun) -> StreamFigures {
    let (gap_s, nulls) = run.stream_figures();
    // A fix arrives every second throughout: the GPS is never silent once it began.
    let first_fix = run.fixes().first().map_or(usize::MAX, |f| f.0);
    let silent = run.poses[first_fix.min(run.poses.len())..]
        .iter()
        .filter(|p| p.flags & pose_flags::GPS_SILENT != 0)
        .count();
    StreamFigures {
        got: run.poses.len() as i64,
        poses: num(&run.daemon_exit, "poses"),
        gyro: num(&run.daemon_exit, "gyro"),
        gap_s,
        nulls,
        silent,
    }
}

/// A pose per gyro sample, none lost by the subscriber, no gap, no NaN, and the GPS
/// never called silent while a fix came every second.
fn assert_stream(run: &DriveRun) {
    let f = stream_figures(run);
    assert_eq!(
        f.poses, f.gyro,
        "one pose per gyro sample: {}",
        run.daemon_exit
    );
    assert!(
        f.got as f64 >= 0.995 * f.poses as f64,
        "the subscriber got {} of {} poses",
        f.got,
        f.poses
    );
    assert!(
        f.gap_s < 0.1,
        "the pose stream paused for {:.3} s of the drive",
        f.gap_s
    );
    assert_eq!(f.nulls, 0, "no NaN in any pose");
    assert_eq!(f.silent, 0, "GPS_SILENT while a fix came every second");
}

type Fix = (f64, u32, u8, Option<Written>, f64);

/// For each fix the core got: (drive time of the fix, flags of the pose after it, mode,
/// the epoch written for it, the pose's step beyond its velocity there, m).
fn fix_flags(run: &DriveRun) -> Vec<Fix> {
    run.fixes()
        .into_iter()
        .map(|(i, t, w)| {
            let p = &run.poses[i];
            (t, p.flags, p.fusion_mode, w.cloned(), run.step_m(i))
        })
        .collect()
}

/// The fixes of the epochs written in drive times [from_s, to_s): (time, flags, mode,
/// step).
fn fixes_in(f: &[Fix], from_s: f64, to_s: f64) -> Vec<(f64, u32, u8, f64)> {
    f.iter()
        .filter(|x| {
            x.3.as_ref()
                .is_some_and(|w| (from_s..to_s).contains(&w.t_s))
        })
        .map(|x| (x.0, x.1, x.2, x.4))
        .collect()
}

/// The largest step of the pose over drive times [from_s, to_s) at the fixes the core
/// accepted (not re-acquisitions), and between fixes (dead reckoning's own: wheel
/// pulses come in whole counts), m.
fn steps(run: &DriveRun, f: &[Fix], from_s: f64, to_s: f64) -> (f64, f64) {
    let accepted = f
        .iter()
        .filter(|x| (from_s..to_s).contains(&x.0))
        .filter(|x| x.1 & (pose_flags::GPS_REJECTED | pose_flags::REACQUIRED) == 0)
        .map(|x| x.4)
        .fold(0.0, f64::max);
    let at_fix: std::collections::HashSet<usize> = run.fixes().iter().map(|x| x.0).collect();
    let between = (1..run.poses.len())
        .filter(|i| !at_fix.contains(i) && (from_s..to_s).contains(&run.t_s(&run.poses[*i])))
        .map(|i| run.step_m(i))
        .fold(0.0, f64::max);
    (accepted, between)
}

/// Largest error against truth over drive times [from_s, to_s), m, and where.
fn max_error(run: &DriveRun, truth: &Truth, from_s: f64, to_s: f64) -> (f64, f64) {
    run.poses
        .iter()
        .filter(|p| (from_s..to_s).contains(&run.t_s(p)))
        .filter_map(|p| Some((run.error_m(truth, p)?, run.t_s(p))))
        .fold((0.0, f64::NAN), |a, b| if b.0 > a.0 { b } else { a })
}

#[test]
fn a_frozen_receiver_is_detected_its_fixes_unused_dead_reckoning_until_it_recovers() {
    let drive = common::rav4();
    let t0 = common::live_gps::can_t0_s(&drive);
    let (freeze_s, thaw_s, end_s) = (12.0, 20.0, 30.0);
    let run = run_drive("gpsfrozen", end_s, |c: &EpochCtx, e| {
        if (freeze_s..thaw_s).contains(&c.t_s) {
            // The receiver repeats its last epoch: same UTC, same position.
            c.all[first_epoch_at(c.all, t0, freeze_s) - 1]
                .bodies
                .clone()
        } else {
            e.bodies.clone()
        }
    });
    let truth = Truth::load(&drive);
    let stream = stream_line(&run);
    let flags = fix_flags(&run);
    let frozen_fixes = fixes_in(&flags, freeze_s, thaw_s);
    let written_frozen = run
        .written
        .iter()
        .filter(|w| (freeze_s..thaw_s).contains(&w.t_s))
        .count();
    let all_flagged = frozen_fixes
        .iter()
        .all(|f| f.1 & pose_flags::GPS_FROZEN != 0);
    // The status through the freeze, from 2 s in (the core's GPS timeout is 1.5 s).
    let during: Vec<_> = run
        .poses
        .iter()
        .filter(|p| (freeze_s + 2.0..thaw_s).contains(&run.t_s(p)))
        .collect();
    let dr_frozen = during
        .iter()
        .filter(|p| {
            p.fusion_mode == fusion_mode::DR_ONLY
                && p.flags & pose_flags::GPS_FROZEN != 0
                && p.flags & pose_flags::GPS_SILENT == 0
        })
        .count();
    // When the mode left GPS+DR after the freeze began.
    let first_frozen_t = frozen_fixes.first().map_or(f64::NAN, |f| f.0);
    let dr_at = run
        .poses
        .iter()
        .find(|p| run.t_s(p) > first_frozen_t && p.fusion_mode == fusion_mode::DR_ONLY)
        .map_or(f64::NAN, |p| run.t_s(p));
    // The last good epoch's receive time (the core's GPS timeout runs from there).
    let last_good_t = run
        .written
        .iter()
        .rfind(|w| w.t_s < freeze_s)
        .map_or(f64::NAN, |w| w.t_s);
    // Recovery: the first fresh fix, then GPS+DR without the frozen flag.
    let thaw_fix_t = flags
        .iter()
        .find(|f| f.3.as_ref().is_some_and(|w| w.t_s >= thaw_s))
        .map_or(f64::NAN, |f| f.0);
    let back_t = run
        .poses
        .iter()
        .find(|p| {
            run.t_s(p) >= thaw_fix_t
                && p.fusion_mode == fusion_mode::GPS_DR
                && p.flags & pose_flags::GPS_FROZEN == 0
        })
        .map_or(f64::NAN, |p| run.t_s(p));
    let (err_frozen, err_frozen_t) = max_error(&run, &truth, freeze_s, thaw_s);
    let (err_after, _) = max_error(&run, &truth, thaw_s + 3.0, end_s);
    let (err_before, _) = max_error(&run, &truth, 8.0, freeze_s);
    // How far the frozen position was from the pose at the end of the freeze.
    let frozen_pos = &run.poses[run
        .poses
        .iter()
        .rposition(|p| run.t_s(p) < first_frozen_t)
        .unwrap()];
    let end_pose = run.poses.iter().rfind(|p| run.t_s(p) < thaw_s).unwrap();
    let (e, n) = enu_m(
        frozen_pos.lat_deg,
        frozen_pos.lon_deg,
        end_pose.lat_deg,
        end_pose.lon_deg,
    );
    let core_frozen = num(&run.daemon_exit, "gps_frozen");
    let utc_steps = num(&run.daemon_exit, "gps_utc_steps");
    println!(
        "FIGURES frozen receiver, {freeze_s}..{thaw_s} s of the drive: {written_frozen} frozen epochs written, \
         {} fixes reached the core ({core_frozen} counted frozen by the core, all flagged GPS_FROZEN: \
         {all_flagged}; {utc_steps} counted as UTC steps); last good epoch received at {last_good_t:.2} s, DR only from {dr_at:.2} s; \
         {dr_frozen} of {} poses from 2 s into the freeze say DR only + GPS_FROZEN (not GPS_SILENT); \
         the pose ran {:.0} m from the frozen position; error against truth: max {err_before:.2} m \
         before, {err_frozen:.2} m during the freeze (at {err_frozen_t:.1} s), {err_after:.2} m from 3 s \
         after; fresh fix at {thaw_fix_t:.2} s, GPS+DR again at {back_t:.2} s ({:.2} s later)\n  {stream}\n  \
         gpsdr-gps: {}",
        frozen_fixes.len(),
        during.len(),
        e.hypot(n),
        back_t - thaw_fix_t,
        run.gps_exit,
    );
    assert_stream(&run);
    assert!(
        written_frozen >= 7,
        "the freeze lasted {written_frozen} epochs"
    );
    assert_eq!(
        frozen_fixes.len(),
        written_frozen,
        "every repeated epoch reached the core as a fix (gpsdr-gps: {})",
        run.gps_exit
    );
    assert_eq!(
        core_frozen as usize, written_frozen,
        "the core counted each frozen fix"
    );
    assert!(all_flagged, "each frozen fix flagged GPS_FROZEN");
    assert_eq!(utc_steps, 0, "a frozen UTC is not a UTC step");
    let odd: Vec<_> = during
        .iter()
        .filter(|p| {
            p.fusion_mode != fusion_mode::DR_ONLY
                || p.flags & pose_flags::GPS_FROZEN == 0
                || p.flags & pose_flags::GPS_SILENT != 0
        })
        .map(|p| (format!("{:.3}", run.t_s(p)), p.fusion_mode, p.flags))
        .take(5)
        .collect();
    assert_eq!(
        dr_frozen,
        during.len(),
        "DR only and GPS_FROZEN through the freeze; not: (t, mode, flags) {odd:?}"
    );
    assert!(
        dr_at - last_good_t <= 2.5,
        "dead reckoning {:.2} s after the last good fix was received",
        dr_at - last_good_t
    );
    assert!(
        e.hypot(n) > 100.0,
        "the car moved away from the frozen position"
    );
    assert!(
        err_frozen < 10.0,
        "the frozen fixes were not used: {err_frozen:.2} m"
    );
    assert!(
        back_t - thaw_fix_t <= 3.0,
        "GPS+DR {:.2} s after the first fresh fix",
        back_t - thaw_fix_t
    );
    assert!(err_after < 5.0, "after recovery {err_after:.2} m");
}

#[test]
fn multipath_jumps_are_gated_and_counted_and_a_persistent_shift_is_reacquired() {
    let drive = common::rav4();
    let t0 = common::live_gps::can_t0_s(&drive);
    // (from drive time, fixes, east m, north m): 50, 100, 300, 500 and 500 m.
    let jumps: [(f64, usize, f64, f64); 5] = [
        (8.0, 1, 0.0, 50.0),
        (12.0, 2, 100.0, 0.0),
        (16.0, 3, -180.0, 240.0),
        (20.0, 1, 500.0, 0.0),
        (24.0, 2, 0.0, -500.0),
    ];
    // From 28 s to the end, every fix 50 m off (a real shift, or a drifted DR).
    let (shift_s, shift_e, shift_n, end_s) = (28.0, 40.0, -30.0, 42.0);
    let starts: Vec<usize> = jumps
        .iter()
        .map(|j| first_epoch_at(&common::live_gps::epochs(&drive), t0, j.0))
        .collect();
    let run = run_drive("gpsmultipath", end_s, |c: &EpochCtx, e| {
        let (de, dn) = if c.t_s >= shift_s {
            (shift_e, shift_n)
        } else {
            jumps
                .iter()
                .zip(&starts)
                .find(|(j, s)| (**s..**s + j.1).contains(&c.k))
                .map_or((0.0, 0.0), |(j, _)| (j.2, j.3))
        };
        e.bodies.iter().map(|b| displaced(b, de, dn)).collect()
    });
    let truth = Truth::load(&drive);
    let stream = stream_line(&run);
    let flags = fix_flags(&run);
    let mut per_jump = Vec::new();
    for (j, &s) in jumps.iter().zip(&starts) {
        let f: Vec<_> = flags
            .iter()
            .filter(|x| x.3.as_ref().is_some_and(|w| (s..s + j.1).contains(&w.k)))
            .collect();
        let rejected = f
            .iter()
            .filter(|x| x.1 & pose_flags::GPS_REJECTED != 0)
            .count();
        let step = f.iter().map(|x| x.4).fold(0.0, f64::max);
        per_jump.push((
            j.2.hypot(j.3),
            j.1,
            f.len(),
            rejected,
            (step * 1e3).round() / 1e3,
        ));
    }
    let (accepted_step, between_step) = steps(&run, &flags, 7.5, shift_s);
    let jump_fixes: usize = jumps.iter().map(|j| j.1).sum();
    let (err_jumps, err_jumps_t) = max_error(&run, &truth, 7.5, shift_s);
    let (jump_m, jump_t) = run.max_jump_m(7.5, shift_s);
    // The shift: rejected until re-acquired, then the pose follows it.
    let shift = fixes_in(&flags, shift_s, end_s);
    let reacq = shift.iter().position(|x| x.1 & pose_flags::REACQUIRED != 0);
    let reacq_t = reacq.map_or(f64::NAN, |i| shift[i].0);
    let first_shift_t = shift.first().map_or(f64::NAN, |x| x.0);
    // After the reset the pose is the shifted position: its offset from truth.
    let last = run.poses.last().unwrap();
    let (lat, lon) = truth.at(run.boot_s(last.t_valid_ns)).unwrap();
    let (oe, on) = enu_m(lat, lon, last.lat_deg, last.lon_deg);
    let off_shift_m = (oe - shift_e).hypot(on - shift_n);
    let (reset_m, reset_t) = run.max_jump_m(shift_s, end_s);
    let rejected = num(&run.daemon_exit, "gps_position_rejected");
    let reacquisitions = num(&run.daemon_exit, "gps_reacquisitions");
    let status_rejected = run.last_status()["gps"]["rejected"].as_i64().unwrap();
    println!(
        "FIGURES multipath: jumps (m, fixes displaced, fixes seen, rejected, pose step at them m): \
         {per_jump:?} (from 7.5 s to {shift_s} s at accepted fixes up to {accepted_step:.3} m, between fixes up \
         to {between_step:.3} m); max pose error \
         against truth {err_jumps:.2} m (at {err_jumps_t:.1} s) from 7.5 s to {shift_s} s, largest pose step \
         beyond its velocity {jump_m:.3} m (at {jump_t:.1} s); \
         persistent {:.0} m shift from {first_shift_t:.2} s: {} fixes rejected first, re-acquired at \
         {reacq_t:.2} s ({:.2} s, fix {} of the shift), reset step {reset_m:.1} m at {reset_t:.1} s, \
         at the end the pose is {off_shift_m:.2} m from truth + shift; gpsdrd counted {rejected} \
         rejected, {reacquisitions} re-acquisition(s), status gps.rejected {status_rejected}\n  {stream}\n  \
         gpsdr-gps: {}",
        shift_e.hypot(shift_n),
        reacq.unwrap_or(0),
        reacq_t - first_shift_t,
        reacq.map_or(0, |i| i + 1),
        run.gps_exit,
    );
    assert_stream(&run);
    for (m, n, seen, rej, step) in &per_jump {
        assert_eq!(seen, n, "the {m} m jump's {n} fixes reached the core");
        assert_eq!(rej, n, "the {m} m jump's fixes were all rejected");
        assert!(*step < 1.0, "the pose stepped {step} m at the {m} m jump");
    }
    assert!(
        err_jumps < 5.0,
        "pose error through the jumps {err_jumps:.2} m"
    );
    assert!(jump_m < 2.0, "the pose stepped {jump_m:.3} m");
    let i = reacq.expect("the persistent shift was re-acquired");
    assert!(
        reacq_t - first_shift_t <= 10.0,
        "re-acquired {:.2} s after the shift began",
        reacq_t - first_shift_t
    );
    assert!(
        shift[..i]
            .iter()
            .all(|x| x.1 & pose_flags::GPS_REJECTED != 0),
        "the shift's fixes before the re-acquisition were rejected"
    );
    assert!(
        off_shift_m < 5.0,
        "the pose took the shift: {off_shift_m:.2} m off"
    );
    assert_eq!(reacquisitions, 1, "one re-acquisition: {}", run.daemon_exit);
    assert_eq!(
        rejected as usize,
        jump_fixes + i + 1,
        "rejected: the jumps' fixes and the shift's until re-acquisition"
    );
    assert_eq!(
        status_rejected, rejected,
        "the status reports the gate's count"
    );
}

#[test]
fn utc_stepping_back_and_jumping_an_hour_is_survived_and_counted() {
    let drive = common::rav4();
    // 12..15 s: the epochs of 7 s earlier sent again (UTC 7 s back, old positions);
    // 20..26 s: UTC an hour ahead (positions right); then right again (an hour back).
    let (old_s, old_to_s, back_by, hour_s, hour_to_s, end_s) = (12.0, 15.0, 7, 20.0, 26.0, 34.0);
    let run = run_drive("gpsutcjump", end_s, |c: &EpochCtx, e| {
        if (old_s..old_to_s).contains(&c.t_s) {
            c.all[c.k - back_by].bodies.clone()
        } else if (hour_s..hour_to_s).contains(&c.t_s) {
            e.bodies.iter().map(|b| utc_shifted_hours(b, 1)).collect()
        } else {
            e.bodies.clone()
        }
    });
    let truth = Truth::load(&drive);
    let stream = stream_line(&run);
    let flags = fix_flags(&run);
    let old = fixes_in(&flags, old_s, old_to_s);
    let old_rejected = old
        .iter()
        .filter(|x| x.1 & pose_flags::GPS_REJECTED != 0)
        .count();
    let old_step = old.iter().map(|x| x.3).fold(0.0, f64::max);
    let (accepted_step, between_step) = steps(&run, &flags, 7.5, end_s);
    let hour = fixes_in(&flags, hour_s, hour_to_s);
    let hour_used = hour
        .iter()
        .filter(|x| x.1 & pose_flags::GPS_REJECTED == 0 && x.2 == fusion_mode::GPS_DR)
        .count();
    let (err, err_t) = max_error(&run, &truth, 8.0, end_s);
    let (jump_m, jump_t) = run.max_jump_m(8.0, end_s);
    // The pose's UTC against its time of validity: where it moved.
    let utc_off = |p: &common::live_gps::PoseRec| (p.utc_ns - p.t_valid_ns) as f64 * 1e-9;
    let base = run
        .poses
        .iter()
        .find(|p| run.t_s(p) > 8.0)
        .map(utc_off)
        .unwrap();
    let (lo, hi) = run
        .poses
        .iter()
        .filter(|p| run.t_s(p) > 8.0)
        .map(|p| utc_off(p) - base)
        .fold((0.0f64, 0.0f64), |a, d| (a.0.min(d), a.1.max(d)));
    let end_off = utc_off(run.poses.last().unwrap()) - base;
    let steps = num(&run.daemon_exit, "gps_utc_steps");
    let fixes = num(&run.gps_exit, "fixes");
    let late = num(&run.gps_exit, "late");
    println!(
        "FIGURES UTC faults: {} epochs of {back_by} s earlier sent again at {old_s}..{old_to_s} s: {} fixes, \
         {old_rejected} rejected, the pose stepped {old_step:.3} m at them (from 7.5 s at accepted fixes \
         up to {accepted_step:.3} m, between fixes up to {between_step:.3} m); UTC +1 h at {hour_s}..{hour_to_s} s: {} fixes, {hour_used} used in \
         GPS+DR; pose UTC moved {lo:+.1} s .. {hi:+.1} s from its start, {end_off:+.3} s at the end; \
         gpsdrd counted {steps} UTC steps; max error against truth {err:.2} m (at {err_t:.1} s), \
         largest pose step beyond its velocity {jump_m:.3} m (at {jump_t:.1} s); gpsdr-gps published \
         {fixes} fixes for {} epochs written ({late} sentences late)\n  {stream}\n  gpsdr-gps: {}",
        old_to_s - old_s,
        old.len(),
        hour.len(),
        run.written.len(),
        run.gps_exit,
    );
    assert_stream(&run);
    assert_eq!(fixes as usize, run.written.len(), "a fix for every epoch");
    assert_eq!(late, 0, "no sentence dropped as late");
    assert_eq!(old.len(), 3, "the repeated block's fixes reached the core");
    assert_eq!(
        old_rejected, 3,
        "the old positions were rejected by the gate"
    );
    assert_eq!(
        hour.len(),
        hour_used,
        "fixes an hour ahead are still used in GPS+DR"
    );
    assert_eq!(
        steps, 4,
        "UTC steps: 7 s back, 7 s ahead, 1 h ahead, 1 h back"
    );
    assert!(hi >= 3599.0, "the pose's UTC followed the receiver's hour");
    assert!(end_off.abs() < 0.5, "and came back: {end_off:.3} s");
    assert!(err < 5.0, "pose error {err:.2} m");
    assert!(
        old_step < 1.0,
        "the pose stepped {old_step:.3} m at the old fixes"
    );
    assert!(jump_m < 2.0, "the pose stepped {jump_m:.3} m");
}
