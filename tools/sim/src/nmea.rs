//! The GPS receiver's serial output: NMEA 0183 sentences as a SiRFstarIII sends them.
//!
//! gpsdr-decode has the checksum ([`gpsdr_decode::nmea_line::with_checksum`]) and the
//! timestamped writer ([`gpsdr_decode::tnmea::TnmeaWriter`]) but no sentence
//! formatter; the formatting lives here.
//!
//! One epoch a second, in SiRF's order GGA, GSA, RMC, VTG, talker `GP`:
//!
//! ```text
//! $GPGGA,hhmmss.sss,ddmm.mmmm,N,dddmm.mmmm,E,1,08,0.9,545.4,M,0.0,M,,0000*hh
//! $GPGSA,A,3,02,04,05,...,1.6,0.9,1.4*hh
//! $GPRMC,hhmmss.sss,A,ddmm.mmmm,N,dddmm.mmmm,E,0.13,309.62,ddmmyy,,,A*hh
//! $GPVTG,309.62,T,,M,0.13,N,0.2,K,A*hh
//! ```
//!
//! - Time: the UTC of validity (whole seconds, `.000`), date from the scenario's UTC
//!   start.
//! - Position: 4 decimals of arc minutes (0.19 m), as SiRF writes them.
//! - Altitude: the truth's ellipsoidal height plus the vertical error, with a geoid
//!   separation of 0.0 (the simulator has no geoid model).
//! - No fix (outage, tunnel, reacquiring): GGA quality 0 with empty position fields,
//!   GSA mode 1, RMC status `V`, VTG mode `N`.
//! - Receive times: the epoch's first byte at the fix's `t_receive`; each later line
//!   when its first byte leaves the serial port (`nmea_baud`, 10 bits a character,
//!   `\r\n` included).

use gpsdr_decode::nmea_line::with_checksum;
use gpsdr_units::MonoTime;

use crate::sensors::GpsFix;

/// Knots per m/s.
const KNOTS_PER_MPS: f64 = 3600.0 / 1852.0;

/// The satellites named in GSA, the first `satellites_used` of them.
const PRNS: [u8; 12] = [2, 4, 5, 9, 10, 12, 15, 17, 20, 25, 26, 29];

/// One line and its receive time.
#[derive(Clone, Debug, PartialEq)]
pub struct NmeaLine {
    pub t_receive: MonoTime,
    /// The sentence with `$` and checksum, without line end.
    pub sentence: String,
}

/// Civil date (year, month, day) of a day count since 1970-01-01 (H. Hinnant's
/// `civil_from_days`).
pub fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let y = yoe + era * 400;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    (if m <= 2 { y + 1 } else { y }, m, d)
}

/// `ddmm.mmmm,N` / `dddmm.mmmm,E`.
fn lat_lon(lat_deg: f64, lon_deg: f64) -> String {
    fn dm(v: f64, deg_digits: usize) -> String {
        // Round to 1e-4 minute first, so 59.99995' carries into the degrees.
        let total = (v.abs() * 600_000.0).round() as u64; // 1e-4 minutes
        let deg = total / 600_000;
        let min = total % 600_000;
        format!(
            "{deg:0deg_digits$}{:02}.{:04}",
            min / 10_000,
            min % 10_000,
            deg_digits = deg_digits
        )
    }
    format!(
        "{},{},{},{}",
        dm(lat_deg, 2),
        if lat_deg < 0.0 { 'S' } else { 'N' },
        dm(lon_deg, 3),
        if lon_deg < 0.0 { 'W' } else { 'E' }
    )
}

/// The four sentences of one epoch (`$...*hh`, no line end).
pub fn epoch_sentences(f: &GpsFix, utc_start_s: i64, vdop_factor: f64) -> [String; 4] {
    let utc = utc_start_s + f.t_valid.as_secs_f64().round() as i64;
    let (days, sod) = (utc.div_euclid(86_400), utc.rem_euclid(86_400));
    let (y, mo, d) = civil_from_days(days);
    let time = format!("{:02}{:02}{:02}.000", sod / 3600, (sod / 60) % 60, sod % 60);
    let date = format!("{d:02}{mo:02}{:02}", y.rem_euclid(100));
    if !f.valid {
        return [
            with_checksum(&format!("GPGGA,{time},,,,,0,00,,,M,0.0,M,,0000")),
            with_checksum("GPGSA,A,1,,,,,,,,,,,,,,,"),
            with_checksum(&format!("GPRMC,{time},V,,,,,,,{date},,,N")),
            with_checksum("GPVTG,,T,,M,,N,,K,N"),
        ];
    }
    let pos = lat_lon(f.lat_deg, f.lon_deg);
    let n = usize::from(f.satellites).min(PRNS.len());
    let mut prns: Vec<String> = PRNS[..n].iter().map(|p| format!("{p:02}")).collect();
    prns.resize(12, String::new());
    let hdop = f.hdop;
    let vdop = ((hdop * vdop_factor) * 10.0).round() / 10.0;
    let pdop = (hdop.hypot(vdop) * 10.0).round() / 10.0;
    let knots = f.speed_mps * KNOTS_PER_MPS;
    let kmh = f.speed_mps * 3.6;
    let course = f.course_deg;
    [
        with_checksum(&format!(
            "GPGGA,{time},{pos},1,{:02},{hdop:.1},{:.1},M,0.0,M,,0000",
            f.satellites, f.alt_m
        )),
        with_checksum(&format!(
            "GPGSA,A,3,{},{pdop:.1},{hdop:.1},{vdop:.1}",
            prns.join(",")
        )),
        with_checksum(&format!(
            "GPRMC,{time},A,{pos},{knots:.2},{course:.2},{date},,,A"
        )),
        with_checksum(&format!("GPVTG,{course:.2},T,,M,{knots:.2},N,{kmh:.1},K,A")),
    ]
}

/// Every line of the drive with its receive time, in order.
pub fn lines(fixes: &[GpsFix], utc_start_s: i64, vdop_factor: f64, baud: f64) -> Vec<NmeaLine> {
    let s_per_char = 10.0 / baud;
    let mut out = Vec::with_capacity(fixes.len() * 4);
    for f in fixes {
        let mut t = f.t_receive.as_secs_f64();
        for sentence in epoch_sentences(f, utc_start_s, vdop_factor) {
            let chars = sentence.len() + 2;
            out.push(NmeaLine {
                t_receive: MonoTime::from_secs_f64(t),
                sentence,
            });
            t += chars as f64 * s_per_char;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates_and_angles_are_formatted_as_nmea() {
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        // 2024-05-02 is day 19845.
        assert_eq!(civil_from_days(19_845), (2024, 5, 2));
        assert_eq!(civil_from_days(11_016), (2000, 2, 29));
        assert_eq!(lat_lon(37.566_535, 126.977_969), "3733.9921,N,12658.6781,E");
        assert_eq!(lat_lon(-0.999_999_9, -9.5), "0100.0000,S,00930.0000,W");
    }
}
