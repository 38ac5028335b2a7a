//! Writing NMEA 0183: the sentences gpsdr writes (GGA, RMC, VTG, GSA, version 2.3 with
//! its mode indicator) and their fields, for the simulator's receiver (`gpsdr sim`) and
//! the pose as NMEA (`gpsdr nmea-out`). The frame is [`with_checksum`]'s `$body*HH`,
//! without line end.
//!
//! Every field is optional: an unknown value is an empty field, as NMEA allows, never an
//! invented one. What differs between writers (talker, decimals) is a [`Dialect`].

use chrono::Datelike;

use crate::nmea_line::with_checksum;

/// Knots per m/s (1852 m per hour).
const KNOTS_PER_MPS: f64 = 3600.0 / 1852.0;
/// GSA carries twelve satellite numbers.
const GSA_PRN_FIELDS: usize = 12;

/// What a writer chooses: its talker and its decimals.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Dialect {
    /// `GP`: GPS. Older software reads nothing else.
    pub talker: &'static str,
    /// Decimals of the minutes of latitude and longitude: 4 is 0.19 m, 5 is 1.9 cm.
    pub minute_decimals: u32,
    /// Decimals of VTG's speed in km/h.
    pub kmh_decimals: usize,
}

/// NMEA 2.3 mode indicator (RMC field 12, VTG field 9).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModeIndicator {
    Autonomous,
    Differential,
    /// Estimated: dead reckoning.
    Estimated,
    NotValid,
}

impl ModeIndicator {
    fn letter(self) -> char {
        match self {
            ModeIndicator::Autonomous => 'A',
            ModeIndicator::Differential => 'D',
            ModeIndicator::Estimated => 'E',
            ModeIndicator::NotValid => 'N',
        }
    }
}

/// RMC field 2.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RmcStatus {
    /// `A`: data valid.
    Valid,
    /// `V`: navigation receiver warning.
    Warning,
}

/// GSA field 2.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GsaFixMode {
    NoFix = 1,
    TwoD = 2,
    ThreeD = 3,
}

/// UTC as `hhmmss.sss` and `ddmmyy`, rounded to the millisecond (carries into the date).
pub fn utc_fields(utc_ns: i64) -> (String, String) {
    let ms = utc_ns.div_euclid(1_000_000) + i64::from(utc_ns.rem_euclid(1_000_000) >= 500_000);
    let days = ms.div_euclid(86_400_000);
    let ms_of_day = ms.rem_euclid(86_400_000);
    let (h, m, s, milli) = (
        ms_of_day / 3_600_000,
        ms_of_day / 60_000 % 60,
        ms_of_day / 1000 % 60,
        ms_of_day % 1000,
    );
    // i64 nanoseconds span the years 1677 to 2262: within chrono's range and an i32 of days.
    let date = i32::try_from(days)
        .ok()
        .and_then(chrono::NaiveDate::from_epoch_days)
        .map(|d| {
            format!(
                "{:02}{:02}{:02}",
                d.day(),
                d.month(),
                d.year().rem_euclid(100)
            )
        })
        .unwrap_or_default();
    (format!("{h:02}{m:02}{s:02}.{milli:03}"), date)
}

/// Degrees as `d…dmm.m…` with `deg_digits` digits of degrees and `minute_decimals`
/// decimals of minutes, and the hemisphere letter.
fn angle_fields(
    deg: f64,
    deg_digits: usize,
    minute_decimals: u32,
    [positive, negative]: [char; 2],
) -> (String, char) {
    let scale = 10_u64.pow(minute_decimals);
    let units_per_deg = 60 * scale;
    // Whole units of the last decimal, rounded once, so 59.99995' carries into the degrees.
    let units = (deg.abs() * units_per_deg as f64).round() as u64;
    let (whole_deg, minute_units) = (units / units_per_deg, units % units_per_deg);
    let text = format!(
        "{whole_deg:0deg_digits$}{:02}.{:0width$}",
        minute_units / scale,
        minute_units % scale,
        width = minute_decimals as usize
    );
    (text, if deg < 0.0 { negative } else { positive })
}

/// `ddmm.m…,N,dddmm.m…,E`, or the four fields empty.
fn lat_lon(pos: Option<(f64, f64)>, minute_decimals: u32) -> String {
    match pos {
        Some((lat, lon)) => {
            let (la, ns) = angle_fields(lat, 2, minute_decimals, ['N', 'S']);
            let (lo, ew) = angle_fields(lon, 3, minute_decimals, ['E', 'W']);
            format!("{la},{ns},{lo},{ew}")
        }
        None => ",,,".to_owned(),
    }
}

fn opt<T>(v: Option<T>, f: impl FnOnce(T) -> String) -> String {
    v.map(f).unwrap_or_default()
}

/// Speed over ground in knots, two decimals.
fn knots(speed_mps: Option<f64>) -> String {
    opt(speed_mps, |v| format!("{:.2}", v * KNOTS_PER_MPS))
}

/// Course over ground in degrees, two decimals.
fn course(course_deg: Option<f64>) -> String {
    opt(course_deg, |c| format!("{c:.2}"))
}

/// One decimal (DOPs, altitudes).
fn one_decimal(v: Option<f64>) -> String {
    opt(v, |x| format!("{x:.1}"))
}

/// GGA: time, position, fix quality, satellites, HDOP, altitude.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Gga {
    pub utc_ns: Option<i64>,
    /// (latitude, longitude), degrees.
    pub lat_lon_deg: Option<(f64, f64)>,
    /// 0 invalid, 1 GPS, 2 DGPS, 6 estimated (dead reckoning).
    pub quality: u8,
    pub sats_used: Option<u8>,
    pub hdop: Option<f64>,
    /// Above mean sea level.
    pub alt_msl_m: Option<f64>,
    /// Ellipsoid minus mean sea level.
    pub geoid_sep_m: Option<f64>,
    /// The differential reference station (4 digits; SiRF writes `0000` without one).
    pub dgps_station: Option<u16>,
}

impl Gga {
    pub fn sentence(&self, d: &Dialect) -> String {
        with_checksum(&format!(
            "{}GGA,{},{},{},{},{},{},M,{},M,,{}",
            d.talker,
            opt(self.utc_ns, |t| utc_fields(t).0),
            lat_lon(self.lat_lon_deg, d.minute_decimals),
            self.quality,
            opt(self.sats_used, |n| format!("{n:02}")),
            one_decimal(self.hdop),
            one_decimal(self.alt_msl_m),
            one_decimal(self.geoid_sep_m),
            opt(self.dgps_station, |s| format!("{s:04}")),
        ))
    }
}

/// RMC: time, status, position, speed and course over ground, date, mode.
#[derive(Clone, Debug, PartialEq)]
pub struct Rmc {
    pub utc_ns: Option<i64>,
    pub status: RmcStatus,
    pub lat_lon_deg: Option<(f64, f64)>,
    pub speed_over_ground_mps: Option<f64>,
    /// Degrees clockwise from true north.
    pub course_deg: Option<f64>,
    pub mode: ModeIndicator,
}

impl Rmc {
    pub fn sentence(&self, d: &Dialect) -> String {
        let (time, date) = self.utc_ns.map(utc_fields).unwrap_or_default();
        with_checksum(&format!(
            "{}RMC,{time},{},{},{},{},{date},,,{}",
            d.talker,
            match self.status {
                RmcStatus::Valid => 'A',
                RmcStatus::Warning => 'V',
            },
            lat_lon(self.lat_lon_deg, d.minute_decimals),
            knots(self.speed_over_ground_mps),
            course(self.course_deg),
            self.mode.letter(),
        ))
    }
}

/// VTG: course and speed over ground, mode.
#[derive(Clone, Debug, PartialEq)]
pub struct Vtg {
    pub course_deg: Option<f64>,
    pub speed_over_ground_mps: Option<f64>,
    pub mode: ModeIndicator,
}

impl Vtg {
    pub fn sentence(&self, d: &Dialect) -> String {
        with_checksum(&format!(
            "{}VTG,{},T,,M,{},N,{},K,{}",
            d.talker,
            course(self.course_deg),
            knots(self.speed_over_ground_mps),
            opt(self.speed_over_ground_mps, |v| format!(
                "{:.*}",
                d.kmh_decimals,
                v * 3.6
            )),
            self.mode.letter(),
        ))
    }
}

/// GSA: fix mode, the satellites used and the dilutions of precision.
#[derive(Clone, Debug, PartialEq)]
pub struct Gsa {
    pub mode: GsaFixMode,
    /// Numbers (PRNs) of the satellites used; the first twelve are written, the other
    /// fields are empty.
    pub prns: Vec<u8>,
    pub pdop: Option<f64>,
    pub hdop: Option<f64>,
    pub vdop: Option<f64>,
}

impl Gsa {
    pub fn sentence(&self, d: &Dialect) -> String {
        let prns: Vec<String> = (0..GSA_PRN_FIELDS)
            .map(|i| opt(self.prns.get(i), |p| format!("{p:02}")))
            .collect();
        with_checksum(&format!(
            "{}GSA,A,{},{},{},{},{}",
            d.talker,
            self.mode as u8,
            prns.join(","),
            one_decimal(self.pdop),
            one_decimal(self.hdop),
            one_decimal(self.vdop),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const FIVE: Dialect = Dialect {
        talker: "GP",
        minute_decimals: 5,
        kmh_decimals: 2,
    };

    fn lat(deg: f64, decimals: u32) -> (String, char) {
        angle_fields(deg, 2, decimals, ['N', 'S'])
    }

    fn lon(deg: f64, decimals: u32) -> (String, char) {
        angle_fields(deg, 3, decimals, ['E', 'W'])
    }

    #[test]
    fn the_checksum_is_that_of_a_published_example() {
        // NMEA's GGA example as printed in receiver manuals (SiRF, u-blox).
        let s = "GPGGA,092750.000,5321.6802,N,00630.3372,W,1,8,1.03,61.7,M,55.2,M,,";
        assert_eq!(with_checksum(s), format!("${s}*76"));
    }

    #[test]
    fn utc_fields_give_time_and_date_with_carries() {
        // 2024-05-02T00:00:00Z
        let t0 = 1_714_608_000_000_000_000_i64;
        assert_eq!(utc_fields(t0), ("000000.000".into(), "020524".into()));
        assert_eq!(
            utc_fields(t0 + 3_723_456_000_000),
            ("010203.456".into(), "020524".into())
        );
        // 23:59:59.9996 rounds to the next day.
        assert_eq!(
            utc_fields(t0 - 400_000),
            ("000000.000".into(), "020524".into())
        );
        assert_eq!(
            utc_fields(t0 - 1_000_000),
            ("235959.999".into(), "010524".into())
        );
        // Leap day, and the turn of the century.
        assert_eq!(utc_fields(951_782_400_000_000_000).1, "290200");
        assert_eq!(utc_fields(946_684_799_000_000_000).1, "311299");
        assert_eq!(utc_fields(0).1, "010170");
        // The ends of i64 nanoseconds: 1677-09-21 and 2262-04-11.
        assert_eq!(utc_fields(i64::MIN).1, "210977");
        assert_eq!(utc_fields(i64::MAX).1, "110462");
    }

    #[test]
    fn dates_match_a_day_count_over_four_centuries() {
        // Count calendar days independently, day by day from 1678-01-01 to 2262-04-10
        // (what i64 nanoseconds hold): more than a full 400-year Gregorian cycle.
        let leap = |y: i64| (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
        let month_len = |y: i64, m: u32| match m {
            2 if leap(y) => 29,
            2 => 28,
            4 | 6 | 9 | 11 => 30,
            _ => 31,
        };
        let mut ymd = (1678_i64, 1_u32, 1_u32);
        let first = -(1678..1970).map(|y| 365 + i64::from(leap(y))).sum::<i64>();
        let ns_per_day = 86_400_000_000_000_i64;
        for d in first..=i64::MAX / ns_per_day {
            let want = format!("{:02}{:02}{:02}", ymd.2, ymd.1, ymd.0.rem_euclid(100));
            assert_eq!(utc_fields(d * ns_per_day).1, want, "day {d}");
            ymd.2 += 1;
            if ymd.2 > month_len(ymd.0, ymd.1) {
                ymd = if ymd.1 == 12 {
                    (ymd.0 + 1, 1, 1)
                } else {
                    (ymd.0, ymd.1 + 1, 1)
                };
            }
        }
    }

    #[test]
    fn latitude_and_longitude_carry_at_either_precision() {
        assert_eq!(lat(37.5665, 5), ("3733.99000".into(), 'N'));
        assert_eq!(lon(126.978, 5), ("12658.68000".into(), 'E'));
        assert_eq!(lat(-33.8688, 5), ("3352.12800".into(), 'S'));
        assert_eq!(lon(-0.1276, 5), ("00007.65600".into(), 'W'));
        // 9.99999999 deg is 9 deg 59.9999994 min: rounds to 10 deg 00.00000 min.
        assert_eq!(lat(9.99999999, 5), ("1000.00000".into(), 'N'));
        assert_eq!(lat(9.9999999, 5), ("0959.99999".into(), 'N'));
        assert_eq!(lon(179.99999999, 5), ("18000.00000".into(), 'E'));
        assert_eq!(
            lat_lon(Some((37.566_535, 126.977_969)), 4),
            "3733.9921,N,12658.6781,E"
        );
        assert_eq!(
            lat_lon(Some((-0.999_999_9, -9.5)), 4),
            "0100.0000,S,00930.0000,W"
        );
    }

    #[test]
    fn sentences_parse_back_with_an_independent_parser() {
        let t = 1_714_608_000_000_000_000_i64 + 45_296_789_000_000; // 12:34:56.789
        let pos = Some((37.573_123_456, 126.974_987_654));
        let gga = Gga {
            utc_ns: Some(t),
            lat_lon_deg: pos,
            quality: 6,
            sats_used: Some(0),
            alt_msl_m: Some(41.5),
            ..Gga::default()
        }
        .sentence(&FIVE);
        let rmc = Rmc {
            utc_ns: Some(t),
            status: RmcStatus::Warning,
            lat_lon_deg: pos,
            speed_over_ground_mps: Some(14.0),
            course_deg: Some(33.25),
            mode: ModeIndicator::Estimated,
        }
        .sentence(&FIVE);
        let vtg = Vtg {
            course_deg: Some(33.25),
            speed_over_ground_mps: Some(14.0),
            mode: ModeIndicator::Estimated,
        }
        .sentence(&FIVE);
        let gsa = Gsa {
            mode: GsaFixMode::TwoD,
            prns: Vec::new(),
            pdop: None,
            hdop: None,
            vdop: None,
        }
        .sentence(&FIVE);
        for s in [&gga, &rmc, &vtg, &gsa] {
            // 82 characters with the line end.
            assert!(s.len() <= 80, "{s:?}");
        }
        match nmea::parse_str(&gga).unwrap() {
            nmea::ParseResult::GGA(g) => {
                assert_eq!(g.fix_type, Some(nmea::sentences::FixType::Estimated));
                assert!((g.latitude.unwrap() - 37.573_123_456).abs() < 2e-7);
                assert!((g.longitude.unwrap() - 126.974_987_654).abs() < 2e-7);
                assert_eq!(g.fix_satellites, Some(0));
                assert_eq!(g.altitude, Some(41.5));
                assert_eq!(g.fix_time.unwrap().to_string(), "12:34:56.789");
            }
            other => panic!("{other:?}"),
        }
        match nmea::parse_str(&rmc).unwrap() {
            nmea::ParseResult::RMC(r) => {
                assert_eq!(
                    r.status_of_fix,
                    nmea::sentences::rmc::RmcStatusOfFix::Invalid
                );
                assert_eq!(r.faa_mode, Some(nmea::sentences::FaaMode::Estimated));
                assert_eq!(r.fix_date.unwrap().to_string(), "2024-05-02");
                assert!(
                    (f64::from(r.speed_over_ground.unwrap()) - 14.0 * KNOTS_PER_MPS).abs() < 0.01
                );
                assert_eq!(r.true_course, Some(33.25));
            }
            other => panic!("{other:?}"),
        }
        match nmea::parse_str(&vtg).unwrap() {
            nmea::ParseResult::VTG(v) => assert_eq!(v.true_course, Some(33.25)),
            other => panic!("{other:?}"),
        }
        match nmea::parse_str(&gsa).unwrap() {
            nmea::ParseResult::GSA(g) => {
                assert_eq!(g.mode2, nmea::sentences::gsa::GsaMode2::Fix2D);
                assert!(g.fix_sats_prn.is_empty());
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn unknown_fields_are_empty() {
        let gga = Gga::default().sentence(&FIVE);
        assert_eq!(gga, with_checksum("GPGGA,,,,,,0,,,,M,,M,,"));
        let rmc = Rmc {
            utc_ns: None,
            status: RmcStatus::Warning,
            lat_lon_deg: None,
            speed_over_ground_mps: None,
            course_deg: None,
            mode: ModeIndicator::NotValid,
        }
        .sentence(&FIVE);
        assert_eq!(rmc, with_checksum("GPRMC,,V,,,,,,,,,,N"));
        let gsa = Gsa {
            mode: GsaFixMode::NoFix,
            prns: Vec::new(),
            pdop: None,
            hdop: None,
            vdop: None,
        }
        .sentence(&FIVE);
        assert_eq!(gsa, with_checksum("GPGSA,A,1,,,,,,,,,,,,,,,"));
    }
}
