//! Geodesy checked against an independent oracle (GeographicLib's geodesics, through
//! geographiclib-rs) and against GeographicLib's published CartConvert examples.

#![allow(clippy::disallowed_macros)] // tests print their figures

use super::*;
use geographiclib_rs::{DirectGeodesic, Geodesic};

/// `CartConvert` man page example: `echo 33.3 44.4 6000 | CartConvert`.
#[test]
fn geodetic_to_ecef_matches_geographiclib_cartconvert_example() {
    let e = geodetic_to_ecef(Geodetic::new(33.3, 44.4, 6000.0));
    assert!((e.x_m - 3_816_209.60).abs() < 0.01, "x {}", e.x_m);
    assert!((e.y_m - 3_737_108.55).abs() < 0.01, "y {}", e.y_m);
    assert!((e.z_m - 3_485_109.57).abs() < 0.01, "z {}", e.z_m);
}

/// `CartConvert` man page example: `echo 33.3 44.4 6000 | CartConvert -l 33 44 20`.
#[test]
fn local_enu_matches_geographiclib_cartconvert_example() {
    let frame = LocalFrame::new(Geodetic::new(33.0, 44.0, 20.0));
    let (enu, up) = frame.geodetic_to_enu(Geodetic::new(33.3, 44.4, 6000.0));
    assert!((enu.east_m - 37_288.97).abs() < 0.01, "e {}", enu.east_m);
    assert!((enu.north_m - 33_374.29).abs() < 0.01, "n {}", enu.north_m);
    assert!((up - 5_783.64).abs() < 0.01, "u {up}");
}

#[test]
fn ecef_round_trip_is_sub_millimetre_everywhere() {
    for lat in (-90..=90).step_by(5) {
        for lon in (-180..180).step_by(30) {
            for h in [-1_000.0, 0.0, 350.0, 12_000.0, 400_000.0] {
                let p = Geodetic::new(lat as f64, lon as f64, h);
                let q = ecef_to_geodetic(geodetic_to_ecef(p));
                let d = geodetic_to_ecef(q);
                let e = geodetic_to_ecef(p);
                let err =
                    ((d.x_m - e.x_m).powi(2) + (d.y_m - e.y_m).powi(2) + (d.z_m - e.z_m).powi(2))
                        .sqrt();
                assert!(err < 1e-4, "{p:?} -> {q:?}: {err} m");
                assert!((q.h_m - h).abs() < 1e-4, "{p:?}: h {}", q.h_m);
            }
        }
    }
}

#[test]
fn enu_round_trip() {
    let frame = LocalFrame::new(Geodetic::new(37.4, 127.1, 50.0));
    let p = frame.enu_to_geodetic(Enu::new(1234.5, -987.6), 12.0);
    let (enu, up) = frame.geodetic_to_enu(p);
    assert!((enu.east_m - 1234.5).abs() < 1e-6 && (enu.north_m + 987.6).abs() < 1e-6);
    assert!((up - 12.0).abs() < 1e-6);
}

/// Drive a geodesic (a car going straight: zero yaw rate) with perfect sensors and
/// compare the dead-reckoned end point and heading with GeographicLib's direct solution.
fn drive_geodesic(
    lat_deg: f64,
    lon_deg: f64,
    azi_deg: f64,
    dist_m: f64,
    step_m: f64,
) -> (f64, f64) {
    let geod = Geodesic::wgs84();
    let (lat2, lon2, azi2): (f64, f64, f64) = geod.direct(lat_deg, lon_deg, azi_deg, dist_m);
    let mut track = GeoTrack::new(Geodetic::new(lat_deg, lon_deg, 0.0), azi_deg);
    let steps = (dist_m / step_m).floor() as usize;
    for _ in 0..steps {
        track.advance(step_m, 0.0);
    }
    track.advance(dist_m - steps as f64 * step_m, 0.0);
    let err_m = enu_offset(Geodetic::new(lat2, lon2, 0.0), track.position).norm_m();
    let err_deg = crate::units::heading_diff_deg(track.heading_deg, azi2).abs();
    println!(
        "geodesic from {lat_deg},{lon_deg} az {azi_deg}, {dist_m} m in {step_m} m steps: {err_m:.2e} m, {err_deg:.2e} deg"
    );
    (err_m, err_deg)
}

#[test]
fn two_hundred_km_east_at_45n_ends_within_1m_and_0_01deg() {
    let (err_m, err_deg) = drive_geodesic(45.0, 7.0, 90.0, 200_000.0, 10.0);
    assert!(err_m < 1.0, "position error {err_m} m");
    assert!(err_deg < 0.01, "heading error {err_deg} deg");
}

#[test]
fn two_hundred_km_north_at_45n_ends_within_1m_and_0_01deg() {
    let (err_m, err_deg) = drive_geodesic(45.0, 7.0, 0.0, 200_000.0, 10.0);
    assert!(err_m < 1.0, "position error {err_m} m");
    assert!(err_deg < 0.01, "heading error {err_deg} deg");
}

#[test]
fn two_hundred_km_north_east_with_coarse_steps() {
    // 1 s steps at 30 m/s: the filter's own rate at motorway speed.
    let (err_m, err_deg) = drive_geodesic(45.0, 7.0, 45.0, 200_000.0, 30.0);
    assert!(err_m < 1.0, "position error {err_m} m");
    assert!(err_deg < 0.01, "heading error {err_deg} deg");
}

/// A polygon of geodesic legs with turns between them: the gyro reports each turn as
/// the azimuth change at the vertex.
#[test]
fn legs_with_turns_follow_the_oracle() {
    let geod = Geodesic::wgs84();
    let legs = [
        (90.0, 60_000.0),
        (180.0, 40_000.0),
        (300.0, 80_000.0),
        (20.0, 50_000.0),
    ];
    let (mut lat, mut lon) = (37.5, 127.0);
    let mut track = GeoTrack::new(Geodetic::new(lat, lon, 0.0), legs[0].0);
    let mut azi_end_prev = legs[0].0;
    for (azi, dist) in legs {
        track.advance(0.0, crate::units::heading_diff_deg(azi, azi_end_prev));
        let (lat2, lon2, azi2): (f64, f64, f64) = geod.direct(lat, lon, azi, dist);
        for _ in 0..(dist / 10.0) as usize {
            track.advance(10.0, 0.0);
        }
        let err_m = enu_offset(Geodetic::new(lat2, lon2, 0.0), track.position).norm_m();
        assert!(err_m < 1.0, "leg {azi}: {err_m} m");
        (lat, lon, azi_end_prev) = (lat2, lon2, azi2);
    }
}

/// Why a flat plane is not enough: 50 km east at 37 N, north there is 0.34 deg away
/// from north at the anchor.
#[test]
fn meridian_convergence_50km_east_at_37n() {
    let mut track = GeoTrack::new(Geodetic::new(37.0, 127.0, 0.0), 90.0);
    for _ in 0..5_000 {
        track.advance(10.0, 0.0);
    }
    let convergence = track.heading_deg - 90.0;
    assert!((convergence - 0.338).abs() < 0.005, "{convergence}");
}

#[test]
fn radii_at_equator_and_pole() {
    assert!((prime_vertical_radius_m(0.0) - WGS84_A_M).abs() < 1e-6);
    assert!((meridian_radius_m(0.0) - 6_335_439.327).abs() < 1e-2);
    assert!((meridian_radius_m(90.0) - prime_vertical_radius_m(90.0)).abs() < 1e-6);
}

#[test]
fn reversing_moves_backwards() {
    let mut t = GeoTrack::new(Geodetic::new(10.0, 10.0, 0.0), 0.0);
    t.advance(-100.0, 0.0);
    assert!(t.position.lat_deg < 10.0);
    assert_eq!(t.heading_deg, 0.0);
}

#[test]
fn longitude_wraps_at_the_antimeridian() {
    let mut t = GeoTrack::new(Geodetic::new(0.0, 179.9999, 0.0), 90.0);
    t.advance(100.0, 0.0);
    assert!(t.position.lon_deg < -179.99, "{}", t.position.lon_deg);
    assert!((wrap_lon_deg(180.0) + 180.0).abs() < 1e-12);
}

/// The step as it was written first: every sine, cosine, tangent and `powf(1.5)`
/// computed directly at the latitude and heading it is needed at.
fn advance_direct(t: &mut GeoTrack, distance_m: f64, turn_deg: f64) {
    let increments = |t: &GeoTrack, heading_deg: f64| {
        let d = Enu::along_heading(heading_deg, distance_m);
        let h = t.position.h_m;
        let r_m = |lat: f64| {
            let s = lat.to_radians().sin();
            WGS84_A_M * (1.0 - WGS84_E2) / (1.0 - WGS84_E2 * s * s).powf(1.5)
        };
        let lat0 = t.position.lat_deg;
        let lat_mid = lat0 + 0.5 * (d.north_m / (r_m(lat0) + h)).to_degrees();
        let m = r_m(lat_mid) + h;
        let n = prime_vertical_radius_m(lat_mid) + h;
        let lat_rad = lat_mid.to_radians();
        let dlat = (d.north_m / m).to_degrees();
        let dlon = (d.east_m / (n * lat_rad.cos())).to_degrees();
        ((dlat, dlon), (d.east_m * lat_rad.tan() / n).to_degrees())
    };
    let h_turned = t.heading_deg + 0.5 * turn_deg;
    let (_, conv0) = increments(t, h_turned);
    let (d, conv) = increments(t, h_turned + 0.5 * conv0);
    t.position.lat_deg += d.0;
    t.position.lon_deg = wrap_lon_deg(t.position.lon_deg + d.1);
    t.heading_deg = wrap_deg_360(t.heading_deg + turn_deg + conv);
}

/// The step's cheap forms (x sqrt(x) for the power, the midpoint's sine and cosine by
/// series from the start's, the tangent as sine over cosine) against the direct ones:
/// 100 km of town driving at three latitudes, 100 steps a second, never a micrometre
/// apart.
#[test]
fn the_cheap_step_follows_the_direct_one_to_a_micrometre_over_100_km() {
    for lat in [-33.9, 37.5, 69.6] {
        let start = GeoTrack::new(Geodetic::new(lat, 179.99, 40.0), 10.0);
        let (mut cheap, mut direct) = (start, start);
        let mut max_m: f64 = 0.0;
        let mut max_deg: f64 = 0.0;
        for k in 0..1_000_000u32 {
            // 0.1 m steps; turns of up to 20 deg/s, a corner every few seconds, stops.
            let phase = (k / 300) % 7;
            let dist = if phase == 6 { 0.0 } else { 0.1 };
            let turn = match phase {
                2 => 0.2,
                4 => -0.15,
                _ => 0.0,
            };
            cheap.advance(dist, turn);
            advance_direct(&mut direct, dist, turn);
            if k % 1000 == 0 {
                max_m = max_m.max(enu_offset(direct.position, cheap.position).norm_m());
                max_deg = max_deg.max(
                    crate::units::heading_diff_deg(cheap.heading_deg, direct.heading_deg).abs(),
                );
            }
        }
        println!("lat {lat}: cheap vs direct step: {max_m:.2e} m, {max_deg:.2e} deg");
        assert!(max_m < 1e-6, "lat {lat}: {max_m} m apart");
        assert!(max_deg < 1e-9, "lat {lat}: {max_deg} deg apart");
    }
}

#[test]
fn nearby_latitude_terms_match_direct_ones_to_an_ulp_or_two() {
    for lat0 in [-60.0, -0.3, 0.0, 12.5, 37.5, 45.0, 80.0] {
        let base = LatTerms::new(lat0);
        for i in -100..=100 {
            let lat = lat0 + (i as f64 / 100.0) * NEAR_LAT_RAD.to_degrees();
            let (near, direct) = (base.near(lat), LatTerms::new(lat));
            assert!(
                (near.sin - direct.sin).abs() <= 4.0 * f64::EPSILON,
                "sin {lat}"
            );
            assert!(
                (near.cos - direct.cos).abs() <= 4.0 * f64::EPSILON,
                "cos {lat}"
            );
            let (m, n) = near.radii_m();
            let rel = |a: f64, b: f64| ((a - b) / b).abs();
            let m_pow = {
                let s = lat.to_radians().sin();
                WGS84_A_M * (1.0 - WGS84_E2) / (1.0 - WGS84_E2 * s * s).powf(1.5)
            };
            assert!(rel(m, m_pow) < 8.0 * f64::EPSILON, "M {lat}");
            assert!(
                rel(n, prime_vertical_radius_m(lat)) < 8.0 * f64::EPSILON,
                "N {lat}"
            );
        }
        // Farther away the terms are computed anew.
        let far = base.near(lat0 + 1.0);
        assert_eq!(far.sin.to_bits(), LatTerms::new(lat0 + 1.0).sin.to_bits());
    }
}

/// The short cut inside [-180, 180) gives the bits `rem_euclid` gave.
#[test]
fn lon_wrapping_bit_for_bit_as_rem_euclid() {
    let mut v = vec![
        0.0,
        -0.0,
        180.0,
        -180.0,
        360.0,
        f64::MIN_POSITIVE,
        1e-300,
        720.5,
    ];
    v.extend((-2_000..2_000).map(|i| i as f64 * 0.371_3));
    for d in v {
        let lon = crate::geodesy::wrap_lon_deg(d);
        let lon_slow = (d + 180.0).rem_euclid(360.0) - 180.0;
        assert_eq!(lon.to_bits(), lon_slow.to_bits(), "lon {d:e}");
    }
}
