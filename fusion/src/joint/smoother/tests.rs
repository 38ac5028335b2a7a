use super::super::state::{PE, PN};
use super::super::tests::Rng;
use super::super::{GpsErrorModel, JointFilter, JointNoise};
use crate::heading_filter::HeadingNoise;
use crate::units::Enu;

const GPS: GpsErrorModel = GpsErrorModel {
    tau_s: 60.0,
    sigma_m: 2.0,
};

fn noise() -> JointNoise {
    JointNoise {
        heading: HeadingNoise::typical(),
        odo_scale_random_walk_per_rt_s: 0.0,
        position_random_walk_m2_per_m: 0.0,
    }
}

/// A car standing still: its position error has no process noise, so the truth is one
/// constant and a fixed-interval smoother must give every pose the same position (the
/// last filtered one), however the fixes' correlated error moved the filtered ones. This
/// checks the log's bookkeeping exactly: the corrections fed back, the transitions, the
/// GPS error states.
#[test]
fn a_standing_car_is_smoothed_to_one_position() {
    let mut j = JointFilter::new(1.0, 0.0, 0.01, 0.0, 10.0, GPS);
    j.record_for_smoothing();
    let mut rng = Rng(7);
    // The nominal position (east, north) and the truth's.
    let truth = (3.0, -4.0);
    let mut nominal = (0.0, 0.0);
    let mut gm = (0.0, 0.0);
    let mut filtered = Vec::new();
    let mut variances = Vec::new();
    for _ in 0..120 {
        j.dr_step(1.0, 0.0, 0.0, 0.0, 1.0);
        j.propagate(None, 1.0, &noise());
        let fade = (-1.0f64 / 60.0).exp();
        let drive = 2.0 * (1.0 - fade * fade).sqrt();
        gm = (
            gm.0 * fade + rng.gauss(drive),
            gm.1 * fade + rng.gauss(drive),
        );
        let fix = (
            truth.0 + gm.0 + rng.gauss(0.5),
            truth.1 + gm.1 + rng.gauss(0.5),
        );
        let z = Enu::new(nominal.0 - fix.0, nominal.1 - fix.1);
        let (c, _) = j.update_position(z, 0.0, 0.5);
        nominal.0 -= c.d_position.east_m;
        nominal.1 -= c.d_position.north_m;
        j.log_pose();
        filtered.push(nominal);
        variances.push((j.p[(PE, PE)], j.p[(PN, PN)]));
    }
    let end = *filtered.last().unwrap();
    let track = j.take_smoother_log().unwrap().smooth();
    assert_eq!(track.poses.len(), 120);
    let mut moved = 0.0f64;
    for (i, (f, c)) in filtered.iter().zip(&track.poses).enumerate() {
        let s = (f.0 - c.d_position[0], f.1 - c.d_position[1]);
        assert!(
            (s.0 - end.0).abs() < 1e-6 && (s.1 - end.1).abs() < 1e-6,
            "pose {i}: smoothed {s:?}, the end's {end:?}"
        );
        moved = moved.max((f.0 - end.0).hypot(f.1 - end.1));
        // Never more uncertain than the filter was there.
        let (ve, vn) = variances[i];
        assert!(
            c.position_cov_m2[0] <= ve + 1e-9 && c.position_cov_m2[2] <= vn + 1e-9,
            "pose {i}"
        );
    }
    // The filtered positions did move (the test is not trivially true).
    assert!(moved > 0.5, "filtered positions moved {moved} m at most");
}

/// A straight drive east at 10 m/s with a gyro bias of 0.02 deg/s nobody knows and a
/// 1 deg heading error at the start, fixes every second but for an 80 s cut: the causal
/// dead reckoning leaves the cut metres off (the heading drifts 1.6 deg inside it);
/// smoothed (the fixes after the cut teach the bias and the heading it had inside), the
/// largest error inside the cut is a small part of that.
#[test]
fn a_cut_between_fixes_is_smoothed_from_both_ends() {
    let mut j = JointFilter::new(3.0, 0.0, 0.05, 0.0, 10.0, GPS);
    j.record_for_smoothing();
    let mut rng = Rng(11);
    let dt = 0.1;
    let speed = 10.0;
    let bias_true = 0.02;
    let mut bias = 0.0;
    let mut heading: f64 = 89.0;
    let mut nominal = (0.0, 0.0);
    let mut causal = Vec::new();
    let in_cut = |t: f64| (15.0..95.0).contains(&t);
    for step in 1..=1500 {
        let t = step as f64 * dt;
        let d = speed * dt;
        let v = bias_true - bias;
        let turn = -v * dt;
        let h_mid = heading + 0.5 * turn;
        let (s, c) = h_mid.to_radians().sin_cos();
        nominal = (nominal.0 + d * s, nominal.1 + d * c);
        heading += turn;
        j.dr_step(dt, v, d, h_mid, 1.0);
        if step % 10 == 0 {
            j.propagate(None, 1.0, &noise());
            if !in_cut(t) {
                let fix = (speed * t + rng.gauss(0.5), rng.gauss(0.5));
                let z = Enu::new(nominal.0 - fix.0, nominal.1 - fix.1);
                let (c, _) = j.update_position(z, heading, 0.5);
                nominal.0 -= c.d_position.east_m;
                nominal.1 -= c.d_position.north_m;
                heading += c.heading.d_theta_deg;
                bias -= c.heading.d_vbias;
            }
        }
        j.log_pose();
        causal.push((t, nominal));
    }
    let track = j.take_smoother_log().unwrap().smooth();
    let err = |t: f64, p: (f64, f64)| (p.0 - speed * t).hypot(p.1);
    let causal_end = causal
        .iter()
        .rfind(|(t, _)| in_cut(*t))
        .map(|&(t, p)| err(t, p))
        .unwrap();
    let smoothed_max = causal
        .iter()
        .zip(&track.poses)
        .filter(|((t, _), _)| in_cut(*t))
        .map(|(&(t, p), c)| err(t, (p.0 - c.d_position[0], p.1 - c.d_position[1])))
        .fold(0.0f64, f64::max);
    assert!(
        causal_end > 5.0,
        "the cut's causal end error {causal_end} m"
    );
    assert!(
        smoothed_max < causal_end / 3.0,
        "smoothed max {smoothed_max} m inside the cut, causal end {causal_end} m"
    );
}
