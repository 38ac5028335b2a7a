//! A plain HTTP/1.1 client over a TCP socket for the `gpsdr view` tests: one GET, and
//! a server-sent-events reader. No HTTP library: the test sees the bytes the server sends.
//! And headless Chromium through the DevTools protocol ([`devtools`]).

pub mod devtools;

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::Duration;

use gpsdr_test_support::Proc;
use serde_json::Value;

/// Generous: a busy machine may stall a read for seconds; a stuck server still fails.
const READ_TIMEOUT: Duration = Duration::from_secs(60);

/// A server process (`gpsdr view`, `gpsdr demo --view`) that a failing test does not
/// leave running: dropped without [`Server::terminate`], it gets SIGTERM (its clean
/// shutdown: the demo's own processes end with it), and SIGKILL after 10 s.
pub struct Server(Option<Proc>);

impl Server {
    pub fn new(p: Proc) -> Server {
        Server(Some(p))
    }

    /// SIGTERM; the log line containing `what`; asserts a clean exit.
    pub fn terminate(mut self, what: &str) -> String {
        self.0.take().unwrap().terminate(what)
    }
}

impl std::ops::Deref for Server {
    type Target = Proc;
    fn deref(&self) -> &Proc {
        self.0.as_ref().unwrap()
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let Some(mut p) = self.0.take() else { return };
        // SAFETY: kill(2) on our own child's id, which it keeps until we wait on it.
        unsafe {
            libc::kill(p.child.id() as libc::pid_t, libc::SIGTERM);
        }
        let end = std::time::Instant::now() + Duration::from_secs(10);
        while p.child.try_wait().is_ok_and(|s| s.is_none()) && std::time::Instant::now() < end {
            std::thread::sleep(Duration::from_millis(50));
        }
        let _ = p.child.kill();
        let _ = p.child.wait();
    }
}

/// The address in the server's `gpsdr view: serving http://ADDR/` line.
pub fn served_addr(p: &Proc) -> SocketAddr {
    let line = p.wait_log("gpsdr view: serving http://");
    let rest = line.split("http://").nth(1).unwrap();
    rest.trim_end_matches('/')
        .parse()
        .unwrap_or_else(|e| panic!("no address in {line:?}: {e}"))
}

fn connect(addr: SocketAddr, path: &str, host: &str) -> TcpStream {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(READ_TIMEOUT)).unwrap();
    write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    s
}

/// A response: the status code, the headers (names lower-cased) and the body.
pub struct Response {
    pub status: u16,
    pub headers: Vec<(String, String)>,
    pub body: String,
}

impl Response {
    pub fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.as_str())
    }
}

fn read_head(r: &mut impl BufRead) -> (u16, Vec<(String, String)>) {
    let mut line = String::new();
    r.read_line(&mut line).unwrap();
    let status = line
        .split_whitespace()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("not an HTTP status line: {line:?}"));
    let mut headers = Vec::new();
    loop {
        line.clear();
        r.read_line(&mut line).unwrap();
        let l = line.trim_end();
        if l.is_empty() {
            return (status, headers);
        }
        let (k, v) = l.split_once(':').unwrap();
        headers.push((k.trim().to_ascii_lowercase(), v.trim().to_owned()));
    }
}

/// `GET path` with the Host header `host` (the server's own address if `None`).
pub fn get_as(addr: SocketAddr, path: &str, host: Option<&str>) -> Response {
    let s = connect(addr, path, host.unwrap_or(&addr.to_string()));
    let mut r = BufReader::new(s);
    let (status, headers) = read_head(&mut r);
    let mut raw = Vec::new();
    r.read_to_end(&mut raw).unwrap();
    let chunked = headers
        .iter()
        .any(|(k, v)| k == "transfer-encoding" && v.contains("chunked"));
    let body = if chunked { dechunk(&raw) } else { raw };
    Response {
        status,
        headers,
        body: String::from_utf8(body).unwrap(),
    }
}

pub fn get(addr: SocketAddr, path: &str) -> Response {
    get_as(addr, path, None)
}

fn dechunk(mut raw: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    loop {
        let end = raw.windows(2).position(|w| w == b"\r\n").unwrap();
        let size =
            usize::from_str_radix(std::str::from_utf8(&raw[..end]).unwrap().trim(), 16).unwrap();
        if size == 0 {
            return out;
        }
        out.extend_from_slice(&raw[end + 2..end + 2 + size]);
        raw = &raw[end + 2 + size + 2..];
    }
}

/// An open `/events` stream.
pub struct Events {
    r: BufReader<TcpStream>,
    pub content_type: String,
}

impl Events {
    pub fn open(addr: SocketAddr) -> Events {
        let mut r = BufReader::new(connect(addr, "/events", &addr.to_string()));
        let (status, headers) = read_head(&mut r);
        assert_eq!(status, 200, "/events answered {status}");
        let content_type = headers
            .iter()
            .find(|(k, _)| k == "content-type")
            .map(|(_, v)| v.clone())
            .unwrap_or_default();
        Events { r, content_type }
    }

    /// The next event: its name and its data as JSON (comment lines skipped).
    pub fn next_event(&mut self) -> (String, Value) {
        let (mut name, mut data) = (String::new(), String::new());
        let mut line = String::new();
        loop {
            line.clear();
            let n = self.r.read_line(&mut line).unwrap();
            assert!(n > 0, "the event stream ended");
            let l = line.trim_end_matches(['\r', '\n']);
            if l.is_empty() {
                if !name.is_empty() {
                    let v = serde_json::from_str(&data)
                        .unwrap_or_else(|e| panic!("event {name}: bad JSON {data:?}: {e}"));
                    return (name, v);
                }
            } else if let Some(v) = l.strip_prefix("event: ") {
                name = v.to_owned();
            } else if let Some(v) = l.strip_prefix("data: ") {
                data.push_str(v);
            }
        }
    }

    /// Events until one named `what` (at most `limit` events); the events before it
    /// and that one.
    pub fn until(&mut self, what: &str, limit: usize) -> Vec<(String, Value)> {
        let mut seen = Vec::new();
        while seen.len() < limit {
            let ev = self.next_event();
            let done = ev.0 == what;
            seen.push(ev);
            if done {
                return seen;
            }
        }
        panic!("no {what} event in {limit} events");
    }
}
