//! `gpsdr view`: the live pose in a browser. An HTTP server with one page (HTML, JS and
//! CSS in the binary) and a server-sent-events stream fed from the bus or a replay.

mod bus_source;
pub(crate) mod event;
mod http;
mod hub;
mod replay_source;
mod roads;

use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

use anyhow::Context;
use clap::Args;
use gpsdr_ipc_types::BusConfig;
use gpsdr_ipc_types::iceoryx2::prelude::*;
use gpsdr_ipc_types::waitset_loop::wait_and_process_until_signal;
use gpsdr_replay::Outage;

pub use hub::Hub;

const AFTER_HELP: &str = "\
The page shows the track on a local canvas (east and north metres from the first pose,
with a scale bar; no map tiles; --roads draws a GeoJSON file's road lines under it), the
uncertainty ellipse and the heading, the motion class and the fusion mode against time,
each sensor's age and health flags, and the calibration (gyro bias and scale, odometer
scale, and the noise learnt when gpsdrd publishes gpsdr/fusion/status/v2). It is updated
at most 10 times a second; a browser that falls behind loses frames (counted, shown on
the page) and never slows the bus.

Without --replay it subscribes to gpsdr/fusion/pose and the status on the bus given by
--iox2-prefix and --iox2-root, and may start before gpsdrd. With --replay it plays a
drive folder (as `gpsdr replay` does) or a `gpsdrd --record` folder through the same page,
paced by --speed, starting when the first browser opens the page.

Once listening it prints `gpsdr view: serving http://ADDR:PORT/` on stderr (`--listen
127.0.0.1:0` picks a free port). It serves only its own page, script, style sheet and
/events; anything else is 404. The default address is loopback: binding 0.0.0.0 shows
the pose to anyone who can reach this machine (docs/VIEW.md).

Exit status: 0 on SIGINT or SIGTERM; 1 on an error (port in use, unreadable folder).";

/// Show the live pose in a browser (track, uncertainty, class, mode, sensors).
#[derive(Debug, Args)]
#[command(after_help = AFTER_HELP)]
pub struct ViewArgs {
    /// Address and port to serve on (port 0: a free one)
    #[arg(long, value_name = "ADDR:PORT", default_value = "127.0.0.1:8080")]
    pub listen: SocketAddr,
    /// Play this drive folder or `gpsdrd --record` folder instead of reading the bus
    #[arg(long, value_name = "DIR")]
    pub replay: Option<PathBuf>,
    /// Pace of the replay, times real time (0: as fast as it runs)
    #[arg(long, value_name = "X", default_value_t = 1.0, requires = "replay")]
    pub speed: f64,
    /// Cut GPS from START to END seconds after the drive's first input (repeatable;
    /// drive folders only) [default: the folder's scenario.toml outages, if any]
    #[arg(long = "outage", value_name = "START:END", requires = "replay")]
    pub outages: Vec<Outage>,
    /// Draw the LineStrings of this GeoJSON file (longitude, latitude) under the track
    #[arg(long, value_name = "FILE.geojson")]
    pub roads: Option<PathBuf>,
}

/// A running view server.
pub struct View {
    pub hub: Arc<Hub>,
    pub url: String,
}

/// iceoryx2 installs its SIGINT/SIGTERM handler on the first WaitSet wait; installed
/// now, a signal while the bus or the replay is still opening ends the view as one later
/// does (as gpsdrd does at its start). Idempotent.
fn keep_signals() {
    let _ = iceoryx2_bb_posix::signal::SignalHandler::termination_requested();
}

/// Binds `listen`, starts the HTTP server and the broadcaster, and prints the URL.
pub fn start(
    listen: SocketAddr,
    source: serde_json::Value,
    roads: Option<roads::Roads>,
) -> anyhow::Result<View> {
    keep_signals();
    // Rust ignores SIGPIPE; main() restores it for the pipes, but a browser closing its
    // socket must end only its stream.
    // SAFETY: setting a signal's disposition; no handler runs our code.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_IGN);
    }
    let listener = http::bind(listen)?;
    let hub = Hub::new(source, roads);
    let addr = http::spawn(listener, hub.clone())?;
    hub.spawn_broadcaster()
        .context("starting the broadcast thread")?;
    let url = format!("http://{addr}/");
    eprintln!("gpsdr view: serving {url}");
    if addr.ip().is_unspecified() {
        eprintln!(
            "gpsdr view: listening on every interface: whoever reaches port {} sees the pose",
            addr.port()
        );
    }
    Ok(View { hub, url })
}

/// Waits for SIGINT or SIGTERM, calling `check` every 200 ms; an
/// error from `check` ends the wait with it.
pub fn wait_for_signal(mut check: impl FnMut() -> anyhow::Result<()>) -> anyhow::Result<()> {
    let waitset = WaitSetBuilder::new()
        .create::<ipc::Service>()
        .context("creating the WaitSet")?;
    let _tick = waitset
        .attach_interval(Duration::from_millis(200))
        .context("attaching the interval")?;
    let mut failure = None;
    // Whatever ended the wait (a signal, or a stop), the view ends.
    wait_and_process_until_signal(&waitset, |_| match check() {
        Ok(()) => CallbackProgression::Continue,
        Err(e) => {
            failure = Some(e);
            CallbackProgression::Stop
        }
    })
    .context("waiting on the WaitSet")?;
    if let Some(e) = failure {
        return Err(e);
    }
    Ok(())
}

/// A view of a bus that another part of the program drives (`gpsdr demo --view`): the
/// server, and the bus reader on a thread of its own.
pub struct BusView {
    pub view: View,
    stop: Arc<AtomicBool>,
    reader: Option<JoinHandle<anyhow::Result<()>>>,
}

impl BusView {
    pub fn start(listen: SocketAddr, bus: &BusConfig) -> anyhow::Result<BusView> {
        let view = start(listen, bus_source::describe(), None)?;
        let stop = Arc::new(AtomicBool::new(false));
        let reader = bus_source::spawn(bus.clone(), view.hub.clone(), stop.clone())?;
        Ok(BusView {
            view,
            stop,
            reader: Some(reader),
        })
    }

    /// Serves until SIGINT or SIGTERM, then closes the bus reader's node.
    pub fn serve_until_signal(mut self) -> anyhow::Result<()> {
        eprintln!(
            "gpsdr view: the page stays at {} until SIGINT (Ctrl-C) or SIGTERM",
            self.view.url
        );
        wait_for_signal(|| Ok(()))?;
        stopping(&self.view.hub);
        self.close()
    }

    fn close(&mut self) -> anyhow::Result<()> {
        self.stop.store(true, Ordering::Release);
        match self.reader.take().map(JoinHandle::join) {
            Some(Ok(r)) => r,
            Some(Err(_)) => Err(anyhow::anyhow!("the view's bus thread panicked")),
            None => Ok(()),
        }
    }
}

impl Drop for BusView {
    fn drop(&mut self) {
        let _ = self.close();
    }
}

/// The last line, after SIGINT or SIGTERM: what slow browsers lost.
pub fn stopping(hub: &Hub) {
    eprintln!(
        "gpsdr view: stopping ({} frames dropped for browsers that fell behind)",
        hub.dropped_total()
    );
}

pub fn run(bus: &BusConfig, a: &ViewArgs) -> anyhow::Result<()> {
    keep_signals();
    let roads = a.roads.as_deref().map(roads::load).transpose()?;
    if let (Some(r), Some(p)) = (&roads, &a.roads) {
        eprintln!(
            "gpsdr view: {}: {} road lines, {} points ({} other geometries not drawn)",
            p.display(),
            r.lines.len(),
            r.points(),
            r.skipped
        );
    }
    let Some(dir) = a.replay.clone() else {
        let reader = bus_source::BusReader::open(bus)?;
        let view = start(a.listen, bus_source::describe(), roads)?;
        reader.run(&view.hub, &AtomicBool::new(false))?;
        stopping(&view.hub);
        return Ok(());
    };
    if !(a.speed.is_finite() && a.speed >= 0.0) {
        anyhow::bail!("--speed {}: must be 0 or more", a.speed);
    }
    let source = replay_source::ReplaySource {
        dir,
        speed: a.speed,
        outages: a.outages.clone(),
    };
    source.check()?;
    let view = start(a.listen, source.describe(), roads)?;
    eprintln!(
        "gpsdr view: the replay of {} starts when a browser opens {}",
        source.dir.display(),
        view.url
    );
    let mut player = Some(source.spawn(view.hub.clone())?);
    wait_for_signal(|| match player.take_if(|h| h.is_finished()) {
        Some(h) => match h.join() {
            Ok(r) => r.map(|_| ()),
            Err(_) => Err(anyhow::anyhow!("the replay thread panicked")),
        },
        None => Ok(()),
    })?;
    stopping(&view.hub);
    Ok(())
}
