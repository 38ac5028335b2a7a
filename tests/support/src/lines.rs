//! Reading log lines.

use std::io::{BufRead, BufReader, Read};

/// The value after `key=` in a `key=value` log line.
pub fn field<'a>(line: &'a str, key: &str) -> &'a str {
    line.split_whitespace()
        .find_map(|w| w.strip_prefix(key)?.strip_prefix('='))
        .unwrap_or_else(|| panic!("no {key} in {line}"))
}

/// The number after `key=` in a `key=value` log line.
pub fn num(line: &str, key: &str) -> u64 {
    let v = field(line, key);
    v.parse()
        .unwrap_or_else(|e| panic!("{key}={v} in {line}: {e}"))
}

/// Reads lines until one contains `what`.
pub fn first_line_containing(r: &mut impl BufRead, what: &str) -> String {
    let mut line = String::new();
    loop {
        line.clear();
        assert!(r.read_line(&mut line).unwrap() > 0, "EOF before {what:?}");
        if line.contains(what) {
            return line;
        }
    }
}

/// Reads lines from a child's stream until one contains `what`; returns it. The rest
/// of the stream is drained in a thread (so the child never blocks on a full pipe).
pub fn wait_for_line(stream: impl Read + Send + 'static, what: &str) -> String {
    let mut r = BufReader::new(stream);
    let line = first_line_containing(&mut r, what);
    std::thread::spawn(move || {
        let mut sink = String::new();
        while r.read_line(&mut sink).is_ok_and(|n| n > 0) {
            sink.clear();
        }
    });
    line
}
