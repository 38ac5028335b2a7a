//! The live source: the pose and the status (version 2 when the daemon publishes it,
//! else version 1) from the bus, as `gpsdr sub` reads them, into the hub.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use anyhow::Context;
use gpsdr_ipc_types::iceoryx2::prelude::*;
use gpsdr_ipc_types::services::{FUSION_POSE, FUSION_STATUS, FUSION_STATUS_V2};
use gpsdr_ipc_types::waitset_loop::wait_and_process_until_signal;
use gpsdr_ipc_types::{Bus, BusConfig, Message, PoseV1, StatusV1, StatusV2, TopicSubscriber};
use serde_json::{Value, json};

use super::hub::Hub;

/// How often the loop looks at `stop` (and so how late it sees it at most).
const STOP_CHECK: Duration = Duration::from_millis(200);

/// What the page shows as the source.
pub fn describe() -> Value {
    json!({
        "kind": "bus",
        "pose": FUSION_POSE.spec.name,
        "status": [FUSION_STATUS_V2.spec.name, FUSION_STATUS.spec.name],
    })
}

/// Drains `sub` into the hub with `offer`; false on a receive error (kept in `failure`).
fn drain<T: Message>(
    sub: &TopicSubscriber<T>,
    failure: &mut Option<anyhow::Error>,
    mut offer: impl FnMut(&T),
) -> bool {
    loop {
        match sub.receive() {
            Ok(Some(m)) => offer(&m),
            Ok(None) => return true,
            Err(e) => {
                *failure = Some(e.into());
                return false;
            }
        }
    }
}

/// The view's ports on the bus: open before the server says it serves, so that what is
/// published from then on reaches the page.
pub struct BusReader {
    _bus: Bus,
    poses: TopicSubscriber<PoseV1>,
    status: TopicSubscriber<StatusV1>,
    status_v2: TopicSubscriber<StatusV2>,
}

impl BusReader {
    pub fn open(bus_cfg: &BusConfig) -> anyhow::Result<BusReader> {
        let bus = Bus::open("gpsdr-view", bus_cfg).context("opening the bus")?;
        Ok(BusReader {
            poses: bus.subscriber(FUSION_POSE)?,
            status: bus.subscriber(FUSION_STATUS)?,
            status_v2: bus.subscriber(FUSION_STATUS_V2)?,
            _bus: bus,
        })
    }

    /// Reads the bus until SIGINT or SIGTERM or until `stop` is set. Never waits on a
    /// browser: the hub only stores.
    pub fn run(&self, hub: &Hub, stop: &AtomicBool) -> anyhow::Result<()> {
        let Self {
            poses,
            status,
            status_v2,
            ..
        } = self;
        let waitset = WaitSetBuilder::new()
            .create::<ipc::Service>()
            .context("creating the WaitSet")?;
        let _guards = [
            waitset.attach_notification(poses.listener()),
            waitset.attach_notification(status.listener()),
            waitset.attach_notification(status_v2.listener()),
        ]
        .into_iter()
        .collect::<Result<Vec<_>, _>>()
        .context("attaching the listeners to the WaitSet")?;
        let _tick = waitset
            .attach_interval(STOP_CHECK)
            .context("attaching the stop check")?;
        let mut failure = None;
        // Whatever ended the wait (a signal, or a stop), the view ends.
        wait_and_process_until_signal(&waitset, |_id| {
            // iceoryx2 coalesces events; every wake-up drains every queue.
            let _ = poses.take_events();
            let _ = status.take_events();
            let _ = status_v2.take_events();
            let ok = drain(poses, &mut failure, |p| hub.offer_pose(p))
                && drain(status_v2, &mut failure, |s| hub.offer_status_v2(s))
                && drain(status, &mut failure, |s| hub.offer_status_v1(s));
            if !ok || stop.load(Ordering::Acquire) {
                CallbackProgression::Stop
            } else {
                CallbackProgression::Continue
            }
        })
        .context("waiting on the WaitSet")?;
        if let Some(e) = failure {
            return Err(e.context("receiving from the bus"));
        }
        Ok(())
    }
}

/// A [`BusReader`] opened and run on a thread of its own, stopped (and its bus node
/// closed) by setting the flag.
pub fn spawn(
    bus_cfg: BusConfig,
    hub: Arc<Hub>,
    stop: Arc<AtomicBool>,
) -> anyhow::Result<std::thread::JoinHandle<anyhow::Result<()>>> {
    std::thread::Builder::new()
        .name("view-bus".into())
        .spawn(move || BusReader::open(&bus_cfg)?.run(&hub, &stop))
        .context("starting the bus thread")
}
