//! `--roads FILE.geojson`: road lines drawn under the track. The file's LineStrings and
//! MultiLineStrings (in a FeatureCollection, a Feature, a GeometryCollection or bare),
//! coordinates `[longitude, latitude(, altitude)]` in degrees (RFC 7946); other
//! geometries are skipped and counted.

use std::path::Path;

use anyhow::{Context, bail};
use gpsdr_fusion::geodesy::{Geodetic, enu_offset};
use serde_json::{Value, json};

/// More points than a page can draw ten times a second.
pub const MAX_POINTS: usize = 500_000;

#[derive(Debug, Default)]
pub struct Roads {
    pub lines: Vec<Vec<Geodetic>>,
    /// Geometries that are not lines (points, polygons), not drawn.
    pub skipped: usize,
}

impl Roads {
    pub fn points(&self) -> usize {
        self.lines.iter().map(Vec::len).sum()
    }
}

fn position(v: &Value) -> anyhow::Result<Geodetic> {
    let c = v.as_array().context("a position is not an array")?;
    let num = |i: usize| c.get(i).and_then(Value::as_f64);
    let (Some(lon_deg), Some(lat_deg)) = (num(0), num(1)) else {
        bail!("a position is not [longitude, latitude]: {v}");
    };
    if !((-90.0..=90.0).contains(&lat_deg) && (-180.0..=180.0).contains(&lon_deg)) {
        bail!("a position is not [longitude, latitude] in degrees: {v}");
    }
    Ok(Geodetic {
        lat_deg,
        lon_deg,
        h_m: 0.0,
    })
}

fn line(v: &Value) -> anyhow::Result<Vec<Geodetic>> {
    v.as_array()
        .context("a LineString's coordinates are not an array")?
        .iter()
        .map(position)
        .collect()
}

fn collect(v: &Value, out: &mut Roads) -> anyhow::Result<()> {
    match v["type"].as_str() {
        Some("FeatureCollection") => {
            for f in v["features"].as_array().context("no features array")? {
                collect(f, out)?;
            }
        }
        Some("Feature") if v["geometry"].is_null() => out.skipped += 1,
        Some("Feature") => collect(&v["geometry"], out)?,
        Some("GeometryCollection") => {
            for g in v["geometries"].as_array().context("no geometries array")? {
                collect(g, out)?;
            }
        }
        Some("LineString") => out.lines.push(line(&v["coordinates"])?),
        Some("MultiLineString") => {
            for l in v["coordinates"]
                .as_array()
                .context("no coordinates array")?
            {
                out.lines.push(line(l)?);
            }
        }
        Some(_) => out.skipped += 1,
        None => bail!("a GeoJSON object without a type"),
    }
    Ok(())
}

/// The road lines of a GeoJSON text.
pub fn parse(text: &str) -> anyhow::Result<Roads> {
    let v: Value = serde_json::from_str(text).context("not JSON")?;
    let mut roads = Roads::default();
    collect(&v, &mut roads)?;
    roads.lines.retain(|l| l.len() >= 2);
    if roads.points() > MAX_POINTS {
        bail!(
            "{} points in road lines; at most {MAX_POINTS} (cut the file to the area driven)",
            roads.points()
        );
    }
    Ok(roads)
}

/// The `roads` event: each line as `[east_m, north_m]` points from `origin`, to 0.1 m.
pub fn event(roads: &Roads, origin: Geodetic) -> Value {
    let dm = |x: f64| (x * 10.0).round() / 10.0;
    let lines: Vec<Vec<[f64; 2]>> = roads
        .lines
        .iter()
        .map(|l| {
            l.iter()
                .map(|&p| {
                    let d = enu_offset(origin, p);
                    [dm(d.east_m), dm(d.north_m)]
                })
                .collect()
        })
        .collect();
    json!({ "lines": lines, "skipped": roads.skipped })
}

pub fn load(path: &Path) -> anyhow::Result<Roads> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    parse(&text).with_context(|| format!("{}: not GeoJSON road lines", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_are_taken_from_every_container_and_the_rest_is_counted() {
        let r = parse(
            r#"{"type": "FeatureCollection", "features": [
                {"type": "Feature", "properties": {}, "geometry":
                    {"type": "LineString", "coordinates": [[11.0, 48.0], [11.001, 48.0, 520.0]]}},
                {"type": "Feature", "geometry":
                    {"type": "MultiLineString", "coordinates": [[[1, 2], [3, 4]], [[5, 6], [7, 8]]]}},
                {"type": "Feature", "geometry": {"type": "Point", "coordinates": [1, 2]}},
                {"type": "Feature", "geometry": null},
                {"type": "Feature", "geometry": {"type": "GeometryCollection", "geometries": [
                    {"type": "LineString", "coordinates": [[9, 9], [9.5, 9.5]]}]}}
            ]}"#,
        )
        .unwrap();
        assert_eq!(r.lines.len(), 4);
        assert_eq!(r.points(), 8);
        assert_eq!(r.skipped, 2);
        assert_eq!(r.lines[0][1].lon_deg, 11.001);
        assert_eq!(r.lines[0][1].lat_deg, 48.0);
    }

    #[test]
    fn latitude_and_longitude_swapped_or_missing_are_errors() {
        let bad = |c: &str| {
            parse(&format!(r#"{{"type": "LineString", "coordinates": {c}}}"#)).unwrap_err()
        };
        assert!(format!("{:#}", bad("[[11, 95], [11, 48]]")).contains("in degrees"));
        assert!(format!("{:#}", bad("[[11], [11, 48]]")).contains("[longitude, latitude]"));
        assert!(parse("{}").is_err());
        assert!(parse("not json").is_err());
    }
}
