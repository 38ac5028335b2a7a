//! The GPS receiver's serial output: NMEA 0183 sentences as a SiRFstarIII sends them.
//!
//! The sentences are gpsdr-decode's writer's ([`gpsdr_decode::nmea_write`]) in the
//! receiver's [`SIRF`] dialect; this module chooses what they say.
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

use gpsdr_decode::nmea_write::{Dialect, Gga, Gsa, GsaFixMode, ModeIndicator, Rmc, RmcStatus, Vtg};
use gpsdr_units::MonoTime;

use crate::sensors::SimFix;

/// How the SiRFstarIII writes: talker `GP`, 4 decimals of minutes, km/h with one.
pub const SIRF: Dialect = Dialect {
    talker: "GP",
    minute_decimals: 4,
    kmh_decimals: 1,
};

/// The satellites named in GSA, the first `satellites_used` of them.
const PRNS: [u8; 12] = [2, 4, 5, 9, 10, 12, 15, 17, 20, 25, 26, 29];

/// One line and its receive time.
#[derive(Clone, Debug, PartialEq)]
pub struct NmeaLine {
    pub t_receive: MonoTime,
    /// The sentence with `$` and checksum, without line end.
    pub sentence: String,
}

/// The four sentences of one epoch (`$...*hh`, no line end).
pub fn epoch_sentences(f: &SimFix, utc_start_s: i64, vdop_factor: f64) -> [String; 4] {
    let utc_s = utc_start_s + f.t_valid.as_secs_f64().round() as i64;
    let utc_ns = Some(utc_s * 1_000_000_000);
    let fix = f.valid;
    let lat_lon_deg = fix.then_some((f.lat_deg, f.lon_deg));
    let mode = if fix {
        ModeIndicator::Autonomous
    } else {
        ModeIndicator::NotValid
    };
    let hdop = f.hdop;
    let vdop = ((hdop * vdop_factor) * 10.0).round() / 10.0;
    let pdop = (hdop.hypot(vdop) * 10.0).round() / 10.0;
    let n = if fix { usize::from(f.satellites) } else { 0 };
    let speed = fix.then_some(f.speed_mps);
    let course = fix.then_some(f.course_deg);
    [
        Gga {
            utc_ns,
            lat_lon_deg,
            quality: u8::from(fix),
            sats_used: Some(if fix { f.satellites } else { 0 }),
            hdop: fix.then_some(hdop),
            alt_msl_m: fix.then_some(f.alt_m),
            geoid_sep_m: Some(0.0),
            dgps_station: Some(0),
        }
        .sentence(&SIRF),
        Gsa {
            mode: if fix {
                GsaFixMode::ThreeD
            } else {
                GsaFixMode::NoFix
            },
            prns: PRNS[..n.min(PRNS.len())].to_vec(),
            pdop: fix.then_some(pdop),
            hdop: fix.then_some(hdop),
            vdop: fix.then_some(vdop),
        }
        .sentence(&SIRF),
        Rmc {
            utc_ns,
            status: if fix {
                RmcStatus::Valid
            } else {
                RmcStatus::Warning
            },
            lat_lon_deg,
            speed_over_ground_mps: speed,
            course_deg: course,
            mode,
        }
        .sentence(&SIRF),
        Vtg {
            course_deg: course,
            speed_over_ground_mps: speed,
            mode,
        }
        .sentence(&SIRF),
    ]
}

/// Every line of the drive with its receive time, in order.
pub fn lines(fixes: &[SimFix], utc_start_s: i64, vdop_factor: f64, baud: f64) -> Vec<NmeaLine> {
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
    fn an_epoch_reads_as_sirf_writes_it_with_a_fix_and_without() {
        let mut f = SimFix {
            t_valid: MonoTime::from_secs_f64(12.0),
            t_receive: MonoTime::from_secs_f64(12.1),
            valid: true,
            lat_deg: 37.566_535,
            lon_deg: 126.977_969,
            alt_m: 38.25,
            speed_mps: 13.9,
            course_deg: 271.125,
            hdop: 0.9,
            satellites: 8,
        };
        // 2024-05-02T00:00:12Z.
        assert_eq!(
            epoch_sentences(&f, 1_714_608_000, 1.5),
            [
                "$GPGGA,000012.000,3733.9921,N,12658.6781,E,1,08,0.9,38.2,M,0.0,M,,0000*50",
                "$GPGSA,A,3,02,04,05,09,10,12,15,17,,,,,1.7,0.9,1.4*32",
                "$GPRMC,000012.000,A,3733.9921,N,12658.6781,E,27.02,271.12,020524,,,A*5B",
                "$GPVTG,271.12,T,,M,27.02,N,50.0,K,A*08",
            ]
        );
        f.valid = false;
        assert_eq!(
            epoch_sentences(&f, 1_714_608_000, 1.5),
            [
                "$GPGGA,000012.000,,,,,0,00,,,M,0.0,M,,0000*55",
                "$GPGSA,A,1,,,,,,,,,,,,,,,*1E",
                "$GPRMC,000012.000,V,,,,,,,020524,,,N*4F",
                "$GPVTG,,T,,M,,N,,K,N*2C",
            ]
        );
    }
}
