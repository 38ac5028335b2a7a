//! NMEA 0183 sentences as text: the `$…*HH\r\n` frame and the fields gpsdr writes
//! (GGA, RMC, VTG, GSA, version 2.3 with its mode indicator). Every field is optional:
//! an unknown value is an empty field, as NMEA allows, never an invented one.

use std::fmt::Write;

/// Metres per second in one knot (1852 m per hour).
const MPS_PER_KNOT: f64 = 1852.0 / 3600.0;
/// Decimals of the minutes of latitude and longitude: 1e-5 min is 1.9 cm of latitude.
const MINUTE_DECIMALS: u32 = 5;

/// The XOR of every byte between `$` and `*`.
pub fn checksum(body: &str) -> u8 {
    body.bytes().fold(0, |c, b| c ^ b)
}

/// `$BODY*HH\r\n`.
pub fn frame(body: &str) -> String {
    format!("${body}*{:02X}\r\n", checksum(body))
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
    let (year, month, day) = civil_from_days(days);
    (
        format!("{h:02}{m:02}{s:02}.{milli:03}"),
        format!("{day:02}{month:02}{:02}", year.rem_euclid(100)),
    )
}

/// Proleptic Gregorian (year, month, day) of a count of days since 1970-01-01.
fn civil_from_days(days: i64) -> (i64, u32, u32) {
    // Eras of 400 years (146,097 days) starting on 0000-03-01, so the leap day ends a year.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let day_of_era = z.rem_euclid(146_097);
    let year_of_era =
        (day_of_era - day_of_era / 1460 + day_of_era / 36_524 - day_of_era / 146_096) / 365;
    let day_of_year = day_of_era - (365 * year_of_era + year_of_era / 4 - year_of_era / 100);
    let month_from_march = (5 * day_of_year + 2) / 153;
    let day = (day_of_year - (153 * month_from_march + 2) / 5 + 1) as u32;
    let month = if month_from_march < 10 {
        month_from_march + 3
    } else {
        month_from_march - 9
    } as u32;
    let year = year_of_era + era * 400 + i64::from(month <= 2);
    (year, month, day)
}

/// Degrees as `d…dmm.mmmmm` with `deg_digits` digits of degrees, and the hemisphere letter.
fn angle_fields(deg: f64, deg_digits: usize, positive: char, negative: char) -> (String, char) {
    let scale = 10_u64.pow(MINUTE_DECIMALS);
    // Whole units of 1e-5 minute, so rounding carries into minutes and degrees.
    let units = (deg.abs() * 60.0 * scale as f64).round() as u64;
    let (whole_deg, minute_units) = (units / (60 * scale), units % (60 * scale));
    let text = format!(
        "{whole_deg:0deg_digits$}{:02}.{:0width$}",
        minute_units / scale,
        minute_units % scale,
        width = MINUTE_DECIMALS as usize
    );
    (text, if deg < 0.0 { negative } else { positive })
}

/// Latitude as `ddmm.mmmmm` and `N`/`S`.
pub fn lat_fields(lat_deg: f64) -> (String, char) {
    angle_fields(lat_deg, 2, 'N', 'S')
}

/// Longitude as `dddmm.mmmmm` and `E`/`W`.
pub fn lon_fields(lon_deg: f64) -> (String, char) {
    angle_fields(lon_deg, 3, 'E', 'W')
}

fn opt<T>(v: Option<T>, f: impl FnOnce(T) -> String) -> String {
    v.map(f).unwrap_or_default()
}

fn lat_lon(pos: Option<(f64, f64)>) -> String {
    match pos {
        Some((lat, lon)) => {
            let ((la, ns), (lo, ew)) = (lat_fields(lat), lon_fields(lon));
            format!("{la},{ns},{lo},{ew}")
        }
        None => ",,,".to_owned(),
    }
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
    pub hdop: Option<f32>,
    /// Above mean sea level.
    pub alt_msl_m: Option<f64>,
    /// Ellipsoid minus mean sea level.
    pub geoid_sep_m: Option<f64>,
}

impl Gga {
    pub fn sentence(&self, talker: &str) -> String {
        let mut b = format!(
            "{talker}GGA,{},{},{},{},{},",
            opt(self.utc_ns, |t| utc_fields(t).0),
            lat_lon(self.lat_lon_deg),
            self.quality,
            opt(self.sats_used, |n| format!("{n:02}")),
            opt(self.hdop, |h| format!("{h:.1}")),
        );
        match self.alt_msl_m {
            Some(a) => write!(b, "{a:.1},M,").unwrap(),
            None => b.push_str(",M,"),
        }
        match self.geoid_sep_m {
            Some(g) => write!(b, "{g:.1},M,,").unwrap(),
            None => b.push_str(",M,,"),
        }
        frame(&b)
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
    pub fn sentence(&self, talker: &str) -> String {
        let (time, date) = self
            .utc_ns
            .map(utc_fields)
            .unwrap_or_else(|| (String::new(), String::new()));
        frame(&format!(
            "{talker}RMC,{time},{},{},{},{},{date},,,{}",
            match self.status {
                RmcStatus::Valid => 'A',
                RmcStatus::Warning => 'V',
            },
            lat_lon(self.lat_lon_deg),
            opt(self.speed_over_ground_mps, |v| format!(
                "{:.2}",
                v / MPS_PER_KNOT
            )),
            opt(self.course_deg, |c| format!("{c:.2}")),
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
    pub fn sentence(&self, talker: &str) -> String {
        frame(&format!(
            "{talker}VTG,{},T,,M,{},N,{},K,{}",
            opt(self.course_deg, |c| format!("{c:.2}")),
            opt(self.speed_over_ground_mps, |v| format!(
                "{:.2}",
                v / MPS_PER_KNOT
            )),
            opt(self.speed_over_ground_mps, |v| format!("{:.2}", v * 3.6)),
            self.mode.letter(),
        ))
    }
}

/// GSA: fix mode and dilutions of precision; gpsdr knows no satellite numbers, so the
/// twelve PRN fields are empty.
#[derive(Clone, Debug, PartialEq)]
pub struct Gsa {
    pub mode: GsaFixMode,
    pub pdop: Option<f32>,
    pub hdop: Option<f32>,
    pub vdop: Option<f32>,
}

impl Gsa {
    pub fn sentence(&self, talker: &str) -> String {
        let dop = |d: Option<f32>| opt(d, |x| format!("{x:.1}"));
        frame(&format!(
            "{talker}GSA,A,{},,,,,,,,,,,,,{},{},{}",
            self.mode as u8,
            dop(self.pdop),
            dop(self.hdop),
            dop(self.vdop),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_checksum_is_that_of_a_published_example() {
        // NMEA's GGA example as printed in receiver manuals (SiRF, u-blox).
        let s = "GPGGA,092750.000,5321.6802,N,00630.3372,W,1,8,1.03,61.7,M,55.2,M,,";
        assert_eq!(frame(s), format!("${s}*76\r\n"));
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
    }

    #[test]
    fn civil_dates_match_a_day_count_over_four_centuries() {
        // Walk day by day from 1970 and count calendar days independently.
        let mut ymd = (1970_i64, 1_u32, 1_u32);
        let month_len = |y: i64, m: u32| match m {
            2 if (y % 4 == 0 && y % 100 != 0) || y % 400 == 0 => 29,
            2 => 28,
            4 | 6 | 9 | 11 => 30,
            _ => 31,
        };
        for d in 0..146_097 {
            assert_eq!(civil_from_days(d), ymd, "day {d}");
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
    fn latitude_and_longitude_have_five_decimals_of_minutes_and_carry() {
        assert_eq!(lat_fields(37.5665), ("3733.99000".into(), 'N'));
        assert_eq!(lon_fields(126.978), ("12658.68000".into(), 'E'));
        assert_eq!(lat_fields(-33.8688), ("3352.12800".into(), 'S'));
        assert_eq!(lon_fields(-0.1276), ("00007.65600".into(), 'W'));
        // 9.99999999 deg is 9 deg 59.9999994 min: rounds to 10 deg 00.00000 min.
        assert_eq!(lat_fields(9.99999999), ("1000.00000".into(), 'N'));
        assert_eq!(lat_fields(9.9999999), ("0959.99999".into(), 'N'));
        assert_eq!(lon_fields(179.99999999), ("18000.00000".into(), 'E'));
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
            hdop: None,
            alt_msl_m: Some(41.5),
            geoid_sep_m: None,
        }
        .sentence("GP");
        let rmc = Rmc {
            utc_ns: Some(t),
            status: RmcStatus::Warning,
            lat_lon_deg: pos,
            speed_over_ground_mps: Some(14.0),
            course_deg: Some(33.25),
            mode: ModeIndicator::Estimated,
        }
        .sentence("GP");
        let vtg = Vtg {
            course_deg: Some(33.25),
            speed_over_ground_mps: Some(14.0),
            mode: ModeIndicator::Estimated,
        }
        .sentence("GP");
        let gsa = Gsa {
            mode: GsaFixMode::TwoD,
            pdop: None,
            hdop: None,
            vdop: None,
        }
        .sentence("GP");
        for s in [&gga, &rmc, &vtg, &gsa] {
            assert!(s.ends_with("\r\n") && s.len() <= 82, "{s:?}");
        }
        let trim = |s: &str| s.trim_end().to_owned();
        match nmea::parse_str(&trim(&gga)).unwrap() {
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
        match nmea::parse_str(&trim(&rmc)).unwrap() {
            nmea::ParseResult::RMC(r) => {
                assert_eq!(
                    r.status_of_fix,
                    nmea::sentences::rmc::RmcStatusOfFix::Invalid
                );
                assert_eq!(r.faa_mode, Some(nmea::sentences::FaaMode::Estimated));
                assert_eq!(r.fix_date.unwrap().to_string(), "2024-05-02");
                assert!(
                    (f64::from(r.speed_over_ground.unwrap()) - 14.0 / MPS_PER_KNOT).abs() < 0.01
                );
                assert_eq!(r.true_course, Some(33.25));
            }
            other => panic!("{other:?}"),
        }
        match nmea::parse_str(&trim(&vtg)).unwrap() {
            nmea::ParseResult::VTG(v) => assert_eq!(v.true_course, Some(33.25)),
            other => panic!("{other:?}"),
        }
        match nmea::parse_str(&trim(&gsa)).unwrap() {
            nmea::ParseResult::GSA(g) => {
                assert_eq!(g.mode2, nmea::sentences::gsa::GsaMode2::Fix2D);
                assert!(g.fix_sats_prn.is_empty());
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn unknown_fields_are_empty() {
        let gga = Gga::default().sentence("GP");
        assert_eq!(gga, frame("GPGGA,,,,,,0,,,,M,,M,,"));
        let rmc = Rmc {
            utc_ns: None,
            status: RmcStatus::Warning,
            lat_lon_deg: None,
            speed_over_ground_mps: None,
            course_deg: None,
            mode: ModeIndicator::NotValid,
        }
        .sentence("GP");
        assert_eq!(rmc, frame("GPRMC,,V,,,,,,,,,,N"));
    }
}
