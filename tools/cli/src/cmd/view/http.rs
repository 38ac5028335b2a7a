//! The HTTP side: the page's three assets, the event stream, 404 for anything else.

use std::io::{self, Write};
use std::net::{SocketAddr, TcpListener};
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::sync::mpsc::RecvTimeoutError;
use std::time::{Duration, Instant};

use anyhow::Context;
use serde_json::json;
use tiny_http::{Header, Method, Request, Response, Server};

use super::hub::{Hub, Subscription};

const PAGE: &str = include_str!("page.html");
const SCRIPT: &str = include_str!("view.js");
const STYLE: &str = include_str!("view.css");

/// A comment line on an idle stream, so a proxy or the browser sees it alive.
const KEEP_ALIVE: Duration = Duration::from_secs(15);

/// Binds `addr`; a port in use or a refused address says which.
pub fn bind(addr: SocketAddr) -> anyhow::Result<TcpListener> {
    TcpListener::bind(addr).map_err(|e| {
        let why = match e.kind() {
            io::ErrorKind::AddrInUse => format!(
                "port {} is in use (another `gpsdr view`?); choose another with --listen",
                addr.port()
            ),
            io::ErrorKind::AddrNotAvailable => {
                format!("{} is not an address of this machine", addr.ip())
            }
            io::ErrorKind::PermissionDenied => {
                format!(
                    "port {} needs privileges; choose one above 1023",
                    addr.port()
                )
            }
            _ => e.to_string(),
        };
        anyhow::anyhow!("cannot listen on {addr}: {why}")
    })
}

/// Serves on `listener` from threads of its own; returns the address it serves.
pub fn spawn(listener: TcpListener, hub: Arc<Hub>) -> anyhow::Result<SocketAddr> {
    let addr = listener.local_addr().context("the listening address")?;
    let server = Server::from_listener(listener, None)
        .map_err(|e| anyhow::anyhow!("starting the HTTP server on {addr}: {e}"))?;
    std::thread::Builder::new()
        .name("view-http".into())
        .spawn(move || {
            for rq in server.incoming_requests() {
                handle(rq, &hub, addr);
            }
        })
        .context("starting the HTTP thread")?;
    Ok(addr)
}

fn header(name: &str, value: &str) -> Header {
    Header::from_bytes(name.as_bytes(), value.as_bytes()).expect("a valid header")
}

/// No script, style or image from anywhere but this server; no framing by other pages.
const SECURITY: [(&str, &str); 3] = [
    (
        "Content-Security-Policy",
        "default-src 'self'; img-src 'self' data:; frame-ancestors 'none'",
    ),
    ("X-Content-Type-Options", "nosniff"),
    ("Cache-Control", "no-store"),
];

fn respond(rq: Request, status: u16, content_type: &str, body: &str) {
    let mut r = Response::from_string(body)
        .with_status_code(status)
        .with_header(header("Content-Type", content_type));
    for (k, v) in SECURITY {
        r.add_header(header(k, v));
    }
    // The browser has gone: nothing to do.
    let _ = rq.respond(r);
}

/// On a loopback address, only requests that name it: a page elsewhere cannot reach
/// the view through a DNS name pointed at 127.0.0.1 (DNS rebinding).
fn host_allowed(rq: &Request, addr: SocketAddr) -> bool {
    if !addr.ip().is_loopback() {
        return true;
    }
    let Some(host) = rq.headers().iter().find(|h| h.field.equiv("Host")) else {
        return false;
    };
    let port = addr.port();
    let host = host.value.as_str();
    [
        format!("127.0.0.1:{port}"),
        format!("localhost:{port}"),
        format!("[::1]:{port}"),
    ]
    .iter()
    .any(|ok| host.eq_ignore_ascii_case(ok))
}

fn handle(rq: Request, hub: &Arc<Hub>, addr: SocketAddr) {
    if !host_allowed(&rq, addr) {
        return respond(rq, 403, "text/plain", "forbidden: unknown Host\n");
    }
    if !matches!(rq.method(), Method::Get | Method::Head) {
        return respond(rq, 405, "text/plain", "only GET\n");
    }
    let path = rq.url().split('?').next().unwrap_or_default().to_owned();
    if path == "/events" && *rq.method() != Method::Get {
        return respond(rq, 405, "text/plain", "only GET\n");
    }
    match path.as_str() {
        "/" => respond(rq, 200, "text/html; charset=utf-8", PAGE),
        "/view.js" => respond(rq, 200, "text/javascript; charset=utf-8", SCRIPT),
        "/view.css" => respond(rq, 200, "text/css; charset=utf-8", STYLE),
        "/events" => match hub.subscribe() {
            Some(sub) => stream(rq, sub),
            None => respond(rq, 503, "text/plain", "too many browsers connected\n"),
        },
        _ => respond(rq, 404, "text/plain", "not found\n"),
    }
}

/// The event stream, on a thread of its own: it writes what the browser's queue holds,
/// and ends when the browser goes (a write fails) or the queue's sender is gone.
fn stream(rq: Request, sub: Subscription) {
    let spawned = std::thread::Builder::new()
        .name("view-sse".into())
        .spawn(move || {
            let mut w = rq.into_writer();
            let _ = write_stream(&mut w, &sub);
        });
    if let Err(e) = spawned {
        eprintln!("gpsdr view: cannot start a stream thread: {e}");
    }
}

fn write_stream(w: &mut dyn Write, sub: &Subscription) -> io::Result<()> {
    let mut head =
        String::from("HTTP/1.1 200 OK\r\nContent-Type: text/event-stream\r\nConnection: close\r\n");
    for (k, v) in SECURITY {
        head.push_str(&format!("{k}: {v}\r\n"));
    }
    head.push_str("\r\n");
    w.write_all(head.as_bytes())?;
    w.flush()?;
    let mut reported = 0;
    let mut last_report = Instant::now();
    loop {
        match sub.rx.recv_timeout(KEEP_ALIVE) {
            Ok(frame) => w.write_all(frame.as_bytes())?,
            Err(RecvTimeoutError::Timeout) => w.write_all(b": keep-alive\n\n")?,
            Err(RecvTimeoutError::Disconnected) => return Ok(()),
        }
        // This browser's drops, at most once a second, when they change.
        let dropped = sub.dropped.load(Ordering::Relaxed);
        if dropped != reported && last_report.elapsed() >= Duration::from_secs(1) {
            reported = dropped;
            last_report = Instant::now();
            let data = json!({ "dropped_frames": dropped });
            w.write_all(format!("event: client\ndata: {data}\n\n").as_bytes())?;
        }
        w.flush()?;
    }
}
