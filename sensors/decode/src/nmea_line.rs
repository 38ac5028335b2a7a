//! One NMEA 0183 line: framing checks, then the `nmea` crate's parser.
//!
//! The checks here run before `nmea::parse_str` so that every rejected line is
//! counted by a kind that says what was wrong with it ([`LineReject`]), and so that
//! unknown and proprietary sentences (which `nmea` reports as a parse error) are told
//! apart from damaged known ones.

use thiserror::Error;

/// NMEA 0183 allows 82 characters including `$` and `\r\n`; `nmea` accepts up to
/// 102 (`SENTENCE_MAX_LEN`). gpsdr accepts what `nmea` accepts, counted without `\r\n`.
pub const MAX_LINE_LEN: usize = 100;

/// Why a line was rejected. Each kind is counted, never raised as a panic.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Error)]
pub enum LineReject {
    #[error("line contains non-ASCII bytes")]
    NonAscii,
    #[error("line is longer than {MAX_LINE_LEN} characters")]
    TooLong,
    #[error("line does not start with '$' or '!'")]
    NotASentence,
    #[error("line has no '*hh' checksum (truncated)")]
    Truncated,
    #[error("checksum mismatch: computed {computed:02X}, found {found:02X}")]
    BadChecksum { computed: u8, found: u8 },
    #[error("a sentence gpsdr uses did not parse (bad field)")]
    Malformed,
}

/// What a well-framed line turned out to be.
#[derive(Debug)]
pub enum Line {
    /// A sentence gpsdr reads, parsed.
    Sentence(Box<nmea::ParseResult>),
    /// A valid sentence that carries nothing gpsdr uses (GSV, RMB, proprietary, ...).
    Skipped,
}

/// A line's address field (`GPGGA`, `PGRME`, ...), `""` if it has none.
pub fn address(line: &str) -> &str {
    let body = line.get(1..).unwrap_or("");
    body.split([',', '*']).next().unwrap_or("")
}

/// The sentence formatter (`GGA`) of an address (`GPGGA`), `None` for proprietary
/// (`P...`) sentences.
pub fn formatter(address: &str) -> Option<&str> {
    if address.starts_with('P') || address.len() != 5 {
        None
    } else {
        address.get(2..)
    }
}

/// The sentence types gpsdr assembles into fixes. Anything else is skipped.
pub fn is_used(formatter: &str) -> bool {
    matches!(
        formatter,
        "GGA" | "RMC" | "VTG" | "GSA" | "GST" | "GLL" | "ZDA"
    )
}

/// Classify and parse one line (trailing `\r`/`\n` allowed, leading blanks not).
///
/// Comments (`#`) and blank lines are the caller's business: pass only sentences.
pub fn parse_line(raw: &[u8]) -> Result<Line, LineReject> {
    let raw = trim_eol(raw);
    if !raw.is_ascii() {
        return Err(LineReject::NonAscii);
    }
    if raw.len() > MAX_LINE_LEN {
        return Err(LineReject::TooLong);
    }
    // ASCII was checked just above, so this cannot fail; map defensively anyway.
    let line = core::str::from_utf8(raw).map_err(|_| LineReject::NonAscii)?;
    if !(line.starts_with('$') || line.starts_with('!')) {
        return Err(LineReject::NotASentence);
    }
    let star = line.rfind('*').ok_or(LineReject::Truncated)?;
    let hex = line.get(star + 1..star + 3).ok_or(LineReject::Truncated)?;
    let found = u8::from_str_radix(hex, 16).map_err(|_| LineReject::Truncated)?;
    let computed = checksum(&line[1..star]);
    if computed != found {
        return Err(LineReject::BadChecksum { computed, found });
    }
    let used = formatter(address(line)).is_some_and(is_used);
    if !used {
        return Ok(Line::Skipped);
    }
    // `nmea` ignores text after the checksum but counts it in its length limit.
    let sentence = line.get(..star + 3).unwrap_or(line);
    match nmea::parse_str(sentence) {
        Ok(nmea::ParseResult::Unsupported(_)) => Ok(Line::Skipped),
        Ok(p) => Ok(Line::Sentence(Box::new(p))),
        Err(_) => Err(LineReject::Malformed),
    }
}

/// The checksum of a sentence's body (between `$` and `*`): the XOR of its bytes.
pub fn checksum(body: &str) -> u8 {
    body.bytes().fold(0, |a, b| a ^ b)
}

/// A sentence from its body (between `$` and `*`), with its checksum: `$body*HH`.
pub fn with_checksum(body: &str) -> String {
    format!("${body}*{:02X}", checksum(body))
}

/// `raw` without its trailing `\r` and `\n` bytes.
pub fn trim_eol(mut raw: &[u8]) -> &[u8] {
    while let [rest @ .., b'\r' | b'\n'] = raw {
        raw = rest;
    }
    raw
}

/// Speed over ground from a VTG line's km/h field, in km/h.
///
/// `nmea` 0.8 returns no speed for a VTG that carries only km/h (`...,,N,0.2,K,A`):
/// this reads field 7 directly for that case.
pub fn vtg_kmh(line: &str) -> Option<f64> {
    let body = line.split('*').next()?;
    let mut fields = body.split(',');
    let kmh = fields.nth(7)?;
    let unit = fields.next()?;
    if unit == "K" { kmh.parse().ok() } else { None }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_are_classified() {
        assert_eq!(
            parse_line(b"$GPGGA,1,2*00").unwrap_err(),
            LineReject::BadChecksum {
                computed: 0x55,
                found: 0
            }
        );
        assert_eq!(
            parse_line(b"$GPGGA,123519,4807.0").unwrap_err(),
            LineReject::Truncated
        );
        assert_eq!(
            parse_line(b"$GPGGA,123519*4").unwrap_err(),
            LineReject::Truncated
        );
        assert_eq!(
            parse_line("$GPGGA,\u{e9}*00".as_bytes()).unwrap_err(),
            LineReject::NonAscii
        );
        assert_eq!(
            parse_line(b"GPGGA,1*00").unwrap_err(),
            LineReject::NotASentence
        );
        let long = format!("$GPGSV,{}*00", "1".repeat(120));
        assert_eq!(
            parse_line(long.as_bytes()).unwrap_err(),
            LineReject::TooLong
        );
        // A known sentence with a broken field (latitude "48x7.0").
        let bad = with_checksum("GPGGA,123519,48x7.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,");
        assert_eq!(
            parse_line(bad.as_bytes()).unwrap_err(),
            LineReject::Malformed
        );
    }

    #[test]
    fn proprietary_and_unused_are_skipped_not_errors() {
        for l in [
            "$PGRME,15.0,M,22.5,M,27.0,M*1A",
            "$GPRMB,V,,,,,,,,,,,,A,S*0E",
            "$GPBOD,,T,,M,,*47",
        ] {
            assert!(matches!(parse_line(l.as_bytes()), Ok(Line::Skipped)), "{l}");
        }
        let gsv = "$GPGSV,3,3,09,30,67,294,50*48\r\n";
        assert!(matches!(parse_line(gsv.as_bytes()), Ok(Line::Skipped)));
    }

    #[test]
    fn vtg_kmh_fallback_reads_field_seven() {
        assert_eq!(vtg_kmh("$GNVTG,,T,,M,,N,0.216,K,A*3F"), Some(0.216));
        assert_eq!(vtg_kmh("$GPVTG,0.00,T,,,0.00,N,,,A*70"), None);
    }
}
