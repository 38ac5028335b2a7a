//! WGS-84 geodesy: geodetic <-> ECEF <-> local ENU, and dead-reckoning increments
//! that stay right over long drives.
//!
//! Dead reckoning never accumulates position in a flat plane: a plane anchored at
//! the first fix is 0.35 deg off true north 50 km east of it at 37 deg N, which is
//! 0.6 % of distance as cross-track error. Instead [`GeoTrack`] integrates geodetic
//! increments (latitude from the north displacement over the meridian radius,
//! longitude from the east displacement over the prime-vertical radius times
//! cos(latitude)), and turns the heading by the meridian convergence as it goes
//! (a car driving straight follows a geodesic, whose azimuth to true north changes).

use crate::units::{Enu, wrap_deg_360};

/// WGS-84 semi-major axis, metres.
pub const WGS84_A_M: f64 = 6_378_137.0;
/// WGS-84 flattening.
pub const WGS84_F: f64 = 1.0 / 298.257_223_563;
/// First eccentricity squared.
pub const WGS84_E2: f64 = WGS84_F * (2.0 - WGS84_F);

/// A geodetic position on WGS-84: latitude and longitude in degrees (north and east
/// positive), height above the ellipsoid in metres.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Geodetic {
    pub lat_deg: f64,
    pub lon_deg: f64,
    pub h_m: f64,
}

/// Earth-centred, earth-fixed Cartesian coordinates, metres.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Ecef {
    pub x_m: f64,
    pub y_m: f64,
    pub z_m: f64,
}

impl Geodetic {
    pub fn new(lat_deg: f64, lon_deg: f64, h_m: f64) -> Self {
        Geodetic {
            lat_deg,
            lon_deg,
            h_m,
        }
    }
}

/// Radius of curvature in the meridian (north-south), metres.
pub fn meridian_radius_m(lat_deg: f64) -> f64 {
    let s = lat_deg.to_radians().sin();
    meridian_radius_from_sin_m(s)
}

/// Radius of curvature in the prime vertical (east-west), metres.
pub fn prime_vertical_radius_m(lat_deg: f64) -> f64 {
    let s = lat_deg.to_radians().sin();
    WGS84_A_M / (1.0 - WGS84_E2 * s * s).sqrt()
}

/// `a (1 - e^2) / (1 - e^2 sin^2)^1.5`, the power as `x sqrt(x)`: within an ulp or two
/// of `powf(1.5)` and several times cheaper.
fn meridian_radius_from_sin_m(sin_lat: f64) -> f64 {
    let x = 1.0 - WGS84_E2 * sin_lat * sin_lat;
    WGS84_A_M * (1.0 - WGS84_E2) / (x * x.sqrt())
}

/// How far [`LatTerms::near`] carries a latitude's sine and cosine by series instead of
/// computing them anew, radians (about 64 m): the terms left out are below 1e-21.
const NEAR_LAT_RAD: f64 = 1e-5;

/// A latitude's sine and cosine and what follows from them: what one dead-reckoning
/// step needs at its start and midpoint latitudes, which are micro-degrees apart.
#[derive(Clone, Copy, Debug)]
struct LatTerms {
    lat_deg: f64,
    sin: f64,
    cos: f64,
}

impl LatTerms {
    fn new(lat_deg: f64) -> Self {
        let (sin, cos) = lat_deg.to_radians().sin_cos();
        LatTerms { lat_deg, sin, cos }
    }

    /// The terms at `lat_deg`, from these by the angle-addition formulas with the
    /// small angle's sine and cosine as series (exact to the last bit or two within
    /// [`NEAR_LAT_RAD`]); computed anew farther away.
    fn near(&self, lat_deg: f64) -> Self {
        let d = (lat_deg - self.lat_deg).to_radians();
        if d.abs() > NEAR_LAT_RAD || d.is_nan() {
            return LatTerms::new(lat_deg);
        }
        let (sd, cd) = small_sin_cos(d);
        LatTerms {
            lat_deg,
            sin: self.sin * cd + self.cos * sd,
            cos: self.cos * cd - self.sin * sd,
        }
    }

    /// (meridian, prime vertical) radii of curvature, metres.
    fn radii_m(&self) -> (f64, f64) {
        let x = 1.0 - WGS84_E2 * self.sin * self.sin;
        let w = x.sqrt();
        (WGS84_A_M * (1.0 - WGS84_E2) / (x * w), WGS84_A_M / w)
    }
}

/// sin and cos of an angle of at most [`NEAR_LAT_RAD`] (or [`NEAR_HEADING_RAD`]) by their
/// series, to well below an ulp.
fn small_sin_cos(d_rad: f64) -> (f64, f64) {
    let d2 = d_rad * d_rad;
    (d_rad * (1.0 - d2 / 6.0), 1.0 - 0.5 * d2)
}

/// How far a step's heading is turned by series instead of a new `sin_cos`, radians.
const NEAR_HEADING_RAD: f64 = 1e-5;

pub fn geodetic_to_ecef(p: Geodetic) -> Ecef {
    let (slat, clat) = p.lat_deg.to_radians().sin_cos();
    let (slon, clon) = p.lon_deg.to_radians().sin_cos();
    let n = prime_vertical_radius_m(p.lat_deg);
    Ecef {
        x_m: (n + p.h_m) * clat * clon,
        y_m: (n + p.h_m) * clat * slon,
        z_m: (n * (1.0 - WGS84_E2) + p.h_m) * slat,
    }
}

/// ECEF to geodetic by Bowring's starting value and Newton refinement of the latitude;
/// converges to well below a millimetre for any point within 1000 km of the surface.
pub fn ecef_to_geodetic(e: Ecef) -> Geodetic {
    let p = e.x_m.hypot(e.y_m);
    let lon = e.y_m.atan2(e.x_m);
    let b = WGS84_A_M * (1.0 - WGS84_F);
    let ep2 = (WGS84_A_M * WGS84_A_M - b * b) / (b * b);
    // Bowring (1976) starting value.
    let theta = (e.z_m * WGS84_A_M).atan2(p * b);
    let (st, ct) = theta.sin_cos();
    let mut lat = (e.z_m + ep2 * b * st.powi(3)).atan2(p - WGS84_E2 * WGS84_A_M * ct.powi(3));
    let mut h = 0.0;
    for _ in 0..4 {
        let (sl, cl) = lat.sin_cos();
        let n = WGS84_A_M / (1.0 - WGS84_E2 * sl * sl).sqrt();
        h = if cl.abs() > 1e-10 {
            p / cl - n
        } else {
            e.z_m.abs() - b
        };
        lat = e.z_m.atan2(p * (1.0 - WGS84_E2 * n / (n + h)));
    }
    Geodetic {
        lat_deg: lat.to_degrees(),
        lon_deg: lon.to_degrees(),
        h_m: h,
    }
}

/// A local East-North-Up frame tangent to the ellipsoid at `origin`.
///
/// Use it to express nearby positions (GPS fixes against the DR position, errors
/// against the truth) in metres. It is exact (through ECEF) at any distance, but
/// "north" in it is north *at the origin*: for integrating motion use [`GeoTrack`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalFrame {
    origin: Geodetic,
    origin_ecef: Ecef,
    // Rows of the ECEF -> ENU rotation.
    east: [f64; 3],
    north: [f64; 3],
    up: [f64; 3],
}

impl LocalFrame {
    pub fn new(origin: Geodetic) -> Self {
        let (sl, cl) = origin.lat_deg.to_radians().sin_cos();
        let (so, co) = origin.lon_deg.to_radians().sin_cos();
        LocalFrame {
            origin,
            origin_ecef: geodetic_to_ecef(origin),
            east: [-so, co, 0.0],
            north: [-sl * co, -sl * so, cl],
            up: [cl * co, cl * so, sl],
        }
    }

    pub fn origin(&self) -> Geodetic {
        self.origin
    }

    /// ECEF to (east, north, up) metres.
    pub fn ecef_to_enu(&self, e: Ecef) -> (Enu, f64) {
        let d = [
            e.x_m - self.origin_ecef.x_m,
            e.y_m - self.origin_ecef.y_m,
            e.z_m - self.origin_ecef.z_m,
        ];
        let dot = |r: &[f64; 3]| r[0] * d[0] + r[1] * d[1] + r[2] * d[2];
        (Enu::new(dot(&self.east), dot(&self.north)), dot(&self.up))
    }

    pub fn enu_to_ecef(&self, enu: Enu, up_m: f64) -> Ecef {
        let c =
            |i: usize| self.east[i] * enu.east_m + self.north[i] * enu.north_m + self.up[i] * up_m;
        Ecef {
            x_m: self.origin_ecef.x_m + c(0),
            y_m: self.origin_ecef.y_m + c(1),
            z_m: self.origin_ecef.z_m + c(2),
        }
    }

    pub fn geodetic_to_enu(&self, p: Geodetic) -> (Enu, f64) {
        self.ecef_to_enu(geodetic_to_ecef(p))
    }

    pub fn enu_to_geodetic(&self, enu: Enu, up_m: f64) -> Geodetic {
        ecef_to_geodetic(self.enu_to_ecef(enu, up_m))
    }
}

/// Offset of `to` from `from` in the local ENU frame at `from`, metres (horizontal).
pub fn enu_offset(from: Geodetic, to: Geodetic) -> Enu {
    LocalFrame::new(from).geodetic_to_enu(to).0
}

/// A dead-reckoned track on the ellipsoid: a geodetic position and a heading to true
/// north there, advanced by increments of travelled distance and turned heading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GeoTrack {
    pub position: Geodetic,
    /// Degrees clockwise from true north *at `position`*.
    pub heading_deg: f64,
}

impl GeoTrack {
    pub fn new(position: Geodetic, heading_deg: f64) -> Self {
        GeoTrack {
            position,
            heading_deg: wrap_deg_360(heading_deg),
        }
    }

    /// Move by `distance_m` (signed: negative while reversing) after turning the
    /// vehicle by `turn_deg` (clockwise positive, i.e. the heading change the gyro saw).
    ///
    /// The heading over the step is the midpoint heading (half the turn and half the
    /// step's meridian convergence `d_east * tan(lat) / N`); the radii are evaluated at
    /// the midpoint latitude, so the step is second-order accurate.
    pub fn advance(&mut self, distance_m: f64, turn_deg: f64) {
        // First pass: the step's meridian convergence from the heading before it; second
        // pass: the step along the midpoint heading, which includes half of it. The
        // second pass's heading and latitudes are within micro-degrees of the first's, so
        // their sines and cosines are carried over by series (LatTerms::near) rather
        // than computed anew: one sin_cos of the heading and one of the latitude a step.
        let h_turned = self.heading_deg + 0.5 * turn_deg;
        let lat0 = LatTerms::new(self.position.lat_deg);
        let m0 = meridian_radius_from_sin_m(lat0.sin) + self.position.h_m;
        let (sin_h, cos_h) = h_turned.to_radians().sin_cos();
        let (_, conv0_deg) = self.increments(distance_m, (sin_h, cos_h), &lat0, m0);
        let turn_rad = (0.5 * conv0_deg).to_radians();
        let (sin_h, cos_h) = if turn_rad.abs() <= NEAR_HEADING_RAD {
            let (sd, cd) = small_sin_cos(turn_rad);
            (sin_h * cd + cos_h * sd, cos_h * cd - sin_h * sd)
        } else {
            (h_turned + 0.5 * conv0_deg).to_radians().sin_cos()
        };
        let (d_geo, convergence_deg) = self.increments(distance_m, (sin_h, cos_h), &lat0, m0);
        self.position.lat_deg += d_geo.0;
        self.position.lon_deg = wrap_lon_deg(self.position.lon_deg + d_geo.1);
        self.heading_deg = wrap_deg_360(self.heading_deg + turn_deg + convergence_deg);
    }

    /// (dlat_deg, dlon_deg) and the meridian convergence in degrees for a step of
    /// `distance_m` along the heading whose (sin, cos) is `heading`, with the radii at the
    /// step's midpoint latitude; `lat0` and `m0_m` (meridian radius plus height) are the
    /// start's.
    fn increments(
        &self,
        distance_m: f64,
        (sin_h, cos_h): (f64, f64),
        lat0: &LatTerms,
        m0_m: f64,
    ) -> ((f64, f64), f64) {
        let d = Enu::new(distance_m * sin_h, distance_m * cos_h);
        let h = self.position.h_m;
        let lat_mid = lat0.lat_deg + 0.5 * (d.north_m / m0_m).to_degrees();
        let mid = lat0.near(lat_mid);
        let (m, n) = mid.radii_m();
        let dlat_deg = (d.north_m / (m + h)).to_degrees();
        let dlon_rad = d.east_m / ((n + h) * mid.cos);
        // d_east tan(lat) / N = dlon sin(lat).
        let convergence_deg = (dlon_rad * mid.sin).to_degrees();
        ((dlat_deg, dlon_rad.to_degrees()), convergence_deg)
    }

    /// Shift the position by a small ENU correction (e.g. a position-filter update).
    pub fn shift(&mut self, correction: Enu) {
        let lat = LatTerms::new(self.position.lat_deg);
        let (m, n) = lat.radii_m();
        let (m, n) = (m + self.position.h_m, n + self.position.h_m);
        self.position.lat_deg += (correction.north_m / m).to_degrees();
        self.position.lon_deg =
            wrap_lon_deg(self.position.lon_deg + (correction.east_m / (n * lat.cos)).to_degrees());
    }
}

/// Longitude wrapped into [-180, 180).
pub fn wrap_lon_deg(lon_deg: f64) -> f64 {
    let x = lon_deg + 180.0;
    // rem_euclid is the identity on [0, 360), and a software fmod: skip it there.
    let w = if (0.0..360.0).contains(&x) {
        x
    } else {
        x.rem_euclid(360.0)
    };
    w - 180.0
}

#[cfg(test)]
mod tests;
