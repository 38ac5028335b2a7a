//! HTML pieces of the report pages: escaping, the page around a body, the percentile
//! table, and the evaluation's page.

use std::fmt::Write as _;
use std::path::Path;

use super::text::two_decimals;
use super::{EvalError, Row};

/// `s` with `&`, `<` and `>` escaped.
pub fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// A whole page: `title` as its title and first heading, `style` its CSS, then `body`.
pub fn page(title: &str, style: &str, body: &str) -> String {
    format!(
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>{t}</title>\n<style>{style}</style></head><body>\n<h1>{t}</h1>\n{body}</body></html>\n",
        t = esc(title)
    )
}

/// Writes [`page`] to `path`.
pub fn write_page(path: &Path, title: &str, style: &str, body: &str) -> Result<(), EvalError> {
    std::fs::write(path, page(title, style, body)).map_err(EvalError::io("writing", path))
}

/// The percentile table as an HTML table.
pub fn rows_html(rows: &[Row]) -> String {
    let mut s = String::from(
        "<table><tr><th>windows</th><th>figure</th><th>mode</th><th>n</th><th>p10</th><th>p50</th><th>p68</th><th>p90</th><th>p95</th></tr>\n",
    );
    for r in rows {
        let [p10, p50, p68, p90, p95] = r.percentiles().map(two_decimals);
        let _ = writeln!(
            s,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{p10}</td><td>{p50}</td><td>{p68}</td><td>{p90}</td><td>{p95}</td></tr>",
            esc(r.kind),
            esc(r.figure),
            r.mode,
            r.n,
        );
    }
    s.push_str("</table>\n");
    s
}

const EVAL_STYLE: &str = "body{font-family:sans-serif;max-width:1000px;margin:2em auto}table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}td:first-child,td:nth-child(2){text-align:left}img{max-width:100%}";

/// The evaluation's page, `out/index.html`: what the modes and windows are, the
/// percentile table (`table`: [`rows_html`] and the distributions), then each drive's
/// section.
pub fn write_eval_page(
    out: &Path,
    title: &str,
    table: &str,
    sections: &str,
) -> Result<std::path::PathBuf, EvalError> {
    let body = format!(
        "<p>Motion-aided: the paper's method (the gyro is corrected while stopped or driving straight, with or without GPS). Conventional: the same core whose only heading reference is GPS. Windows: software GPS outages (<code>outage</code>) and the drive's own tunnels and underground sections; errors against truth.csv. End error % is of the distance driven in the window (at least 200 m).</p>\n<h2>Percentiles over all drives</h2>\n{table}\n{sections}\n"
    );
    let index = out.join("index.html");
    write_page(&index, title, EVAL_STYLE, &body)?;
    Ok(index)
}
