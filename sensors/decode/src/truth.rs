//! `truth.csv` of a drive folder: the true path, when known (simulated drives).
//!
//! A header line names the columns; `t_s,lat_deg,lon_deg,speed_mps` are required, in
//! any order, the rest optional: `h_m,heading_deg,yaw_rate_dps,gyro_bias_dps,gyro_sf,
//! odo_sf,reversing,in_tunnel` (see docs/FORMATS.md). Unknown columns are ignored;
//! an empty cell is "not known". `t_s` is on the clock of the log prefixes.

use std::io::{self, BufRead, Write};

use serde::Deserialize;
use thiserror::Error;

/// One row of `truth.csv`: read by column name (serde), unknown columns ignored, an
/// empty or absent cell `None`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Deserialize)]
pub struct TruthRow {
    pub t_s: f64,
    pub lat_deg: f64,
    pub lon_deg: f64,
    /// Signed along the car's axis (negative reversing), m/s.
    pub speed_mps: f64,
    /// Height above the ellipsoid, metres.
    pub h_m: Option<f64>,
    /// Clockwise from true north, degrees.
    pub heading_deg: Option<f64>,
    /// Counter-clockwise positive, deg/s.
    pub yaw_rate_dps: Option<f64>,
    /// The yaw-rate sensor's true bias, deg/s, and scale factor.
    pub gyro_bias_dps: Option<f64>,
    pub gyro_sf: Option<f64>,
    /// The odometer's true scale factor (wheel distance / true distance).
    pub odo_sf: Option<f64>,
    #[serde(default, deserialize_with = "flag")]
    pub reversing: Option<bool>,
    #[serde(default, deserialize_with = "flag")]
    pub in_tunnel: Option<bool>,
}

/// Every column, required first, in the order [`TruthWriter`] writes them.
pub const TRUTH_COLUMNS: [&str; 12] = [
    "t_s",
    "lat_deg",
    "lon_deg",
    "h_m",
    "speed_mps",
    "heading_deg",
    "yaw_rate_dps",
    "gyro_bias_dps",
    "gyro_sf",
    "odo_sf",
    "reversing",
    "in_tunnel",
];

/// The columns every truth.csv must have.
const REQUIRED: [&str; 4] = ["t_s", "lat_deg", "lon_deg", "speed_mps"];

#[derive(Debug, Error)]
pub enum TruthError {
    #[error("reading truth.csv: {0}")]
    Read(#[from] csv::Error),
    #[error("truth.csv has no header line")]
    NoHeader,
    #[error("truth.csv lacks the required column {0:?}")]
    MissingColumn(&'static str),
    #[error("truth.csv line {line}: column {column:?}: cannot read {value:?}")]
    Value {
        line: u64,
        column: &'static str,
        value: String,
    },
}

/// Reads all rows, through the `csv` crate (quoting, blank lines, spaces around cells).
pub fn read_truth(r: impl BufRead) -> Result<Vec<TruthRow>, TruthError> {
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .flexible(true)
        .from_reader(r);
    let headers = rdr.headers()?.clone();
    if headers.is_empty() {
        return Err(TruthError::NoHeader);
    }
    let column = |c: &str| headers.iter().position(|h| h == c);
    if let Some(c) = REQUIRED.into_iter().find(|c| column(c).is_none()) {
        return Err(TruthError::MissingColumn(c));
    }
    let mut rows = Vec::new();
    let mut record = csv::StringRecord::new();
    while rdr.read_record(&mut record)? {
        let row = record.deserialize(Some(&headers)).map_err(|e| {
            let line = record.position().map_or(0, csv::Position::line);
            // The cell that failed: the one serde names, or a required one the row lacks.
            let cell = match e.kind() {
                csv::ErrorKind::Deserialize { err, .. } => err.field().map(|i| i as usize),
                _ => None,
            }
            .or_else(|| {
                REQUIRED
                    .iter()
                    .filter_map(|c| column(c))
                    .find(|&i| record.get(i).is_none())
            });
            let known = cell.and_then(|i| {
                let name = TRUTH_COLUMNS
                    .into_iter()
                    .find(|c| Some(*c) == headers.get(i))?;
                Some((name, record.get(i).unwrap_or("").to_owned()))
            });
            match known {
                Some((column, value)) => TruthError::Value {
                    line,
                    column,
                    value,
                },
                None => TruthError::Read(e),
            }
        })?;
        rows.push(row);
    }
    Ok(rows)
}

/// A flag cell: any number but 0 is true (truth.csv writes 0 and 1).
fn flag<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<bool>, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.map(|v| v != 0.0))
}

/// Writes `truth.csv` with all [`TRUTH_COLUMNS`]; unknown values are empty cells.
///
/// By hand, not with the `csv` crate (which reads it): each column has its fixed
/// decimals (`{:.3}`, `{:.9}`, ...), the simulator's files are hashed by its tests, and
/// csv's serde writer writes the shortest round-trip form instead (`0.3` where `{:.3}`
/// writes `0.300`, `0.30000000000000004` for 0.1 + 0.2); with every cell formatted here, the crate would only add the
/// commas, and no cell can need quoting.
pub struct TruthWriter<W> {
    inner: W,
}

impl<W: Write> TruthWriter<W> {
    pub fn new(mut inner: W) -> io::Result<Self> {
        writeln!(inner, "{}", TRUTH_COLUMNS.join(","))?;
        Ok(TruthWriter { inner })
    }

    pub fn write_row(&mut self, r: &TruthRow) -> io::Result<()> {
        fn o(v: Option<f64>, prec: usize) -> String {
            v.map(|v| format!("{v:.prec$}")).unwrap_or_default()
        }
        fn b(v: Option<bool>) -> String {
            v.map(|v| u8::from(v).to_string()).unwrap_or_default()
        }
        writeln!(
            self.inner,
            "{:.3},{:.9},{:.9},{},{:.4},{},{},{},{},{},{},{}",
            r.t_s,
            r.lat_deg,
            r.lon_deg,
            o(r.h_m, 3),
            r.speed_mps,
            o(r.heading_deg, 4),
            o(r.yaw_rate_dps, 4),
            o(r.gyro_bias_dps, 5),
            o(r.gyro_sf, 6),
            o(r.odo_sf, 6),
            b(r.reversing),
            b(r.in_tunnel),
        )
    }

    pub fn into_inner(self) -> W {
        self.inner
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_minimal_header_in_another_order() {
        let row = TruthRow {
            t_s: 30.1,
            lat_deg: 37.5665,
            lon_deg: 126.978,
            speed_mps: -1.25,
            h_m: Some(38.0),
            heading_deg: Some(45.0),
            reversing: Some(true),
            in_tunnel: Some(false),
            ..TruthRow::default()
        };
        let mut w = TruthWriter::new(Vec::new()).unwrap();
        w.write_row(&row).unwrap();
        let text = String::from_utf8(w.into_inner()).unwrap();
        assert_eq!(read_truth(text.as_bytes()).unwrap(), vec![row]);
        let min = "speed_mps,t_s,lon_deg,lat_deg,extra\n2.5,1.0,126.9,37.5,x\n";
        let r = read_truth(min.as_bytes()).unwrap();
        assert_eq!((r[0].t_s, r[0].speed_mps, r[0].lat_deg), (1.0, 2.5, 37.5));
        assert_eq!(r[0].heading_deg, None);
        assert!(matches!(
            read_truth("t_s,lat_deg,lon_deg\n".as_bytes()),
            Err(TruthError::MissingColumn("speed_mps"))
        ));
        assert!(matches!(
            read_truth("t_s,lat_deg,lon_deg,speed_mps\n1,2,x,4\n".as_bytes()),
            Err(TruthError::Value {
                line: 2,
                column: "lon_deg",
                ..
            })
        ));
    }

    #[test]
    fn spaces_blank_lines_flags_and_a_short_row() {
        let text = "t_s, lat_deg ,lon_deg,speed_mps,reversing\n\n 1.5 ,37.5,126.9,2.0, 2\n2.5,37.5,126.9,2.0,\n";
        let r = read_truth(text.as_bytes()).unwrap();
        assert_eq!(r.len(), 2);
        assert_eq!((r[0].t_s, r[0].reversing), (1.5, Some(true)));
        assert_eq!(r[1].reversing, None);
        assert!(matches!(
            read_truth("t_s,lat_deg,lon_deg,speed_mps\n1,2,3,4\n1,2\n".as_bytes()),
            Err(TruthError::Value {
                line: 3,
                column: "lon_deg",
                ..
            })
        ));
        assert!(matches!(
            read_truth("".as_bytes()),
            Err(TruthError::NoHeader)
        ));
    }
}
