//! iceoryx2 used directly (no gpsdr code): the floor of the latency comparison.
//!
//! The benchmark's publisher, bare relay and subscribers open gpsdr's services here with
//! exactly the settings of the service table (`gpsdr_ipc_types::services`, read as
//! data), so that `gpsdrd` can take the bare relay's place in the same layout.

use anyhow::{Context, Result, anyhow};
use gpsdr_ipc_types::{Message, ServiceSpec};
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

use gpsdr_ipc_types::bus::{self, EventFactory as Event, PubSubFactory as PubSub};
use gpsdr_ipc_types::services::event_id;

/// A node on the bus of `prefix` and `root` (a run's own, so runs never share files).
pub fn node(name: &str, prefix: &str, root: &str) -> Result<Node<ipc::Service>> {
    set_log_level_from_env_or(LogLevel::Error);
    let mut cfg = Config::default();
    cfg.global.prefix = FileName::new(prefix.as_bytes())
        .map_err(|e| anyhow!("iceoryx2 prefix {prefix:?}: {e:?}"))?;
    let root = if root.ends_with('/') {
        root.to_owned()
    } else {
        format!("{root}/")
    };
    cfg.global.set_root_path(
        &Path::new(root.as_bytes()).map_err(|e| anyhow!("iceoryx2 root {root:?}: {e:?}"))?,
    );
    NodeBuilder::new()
        .name(&NodeName::new(name).map_err(|e| anyhow!("node name {name:?}: {e:?}"))?)
        .config(&cfg)
        .create::<ipc::Service>()
        .map_err(|e| anyhow!("creating the iceoryx2 node {name}: {e:?}"))
}

/// The publish-subscribe service, as `gpsdr_ipc_types::Bus` opens it.
pub fn pubsub<T: Message>(node: &Node<ipc::Service>, spec: &ServiceSpec) -> Result<PubSub<T>> {
    bus::open_publish_subscribe(node, spec).with_context(|| format!("opening {}", spec.name))
}

/// The event service of the same name, as `gpsdr_ipc_types::Bus` opens it.
pub fn event(node: &Node<ipc::Service>, spec: &ServiceSpec) -> Result<Event> {
    bus::open_event(node, spec).with_context(|| format!("opening the event service {}", spec.name))
}

/// A publisher and its notifier: send, then wake the listeners.
pub struct Out<T: Message> {
    pub service: PubSub<T>,
    pub events: Event,
    publisher: Publisher<ipc::Service, T, ()>,
    notifier: Notifier<ipc::Service>,
}

impl<T: Message> Out<T> {
    pub fn open(node: &Node<ipc::Service>, spec: &ServiceSpec) -> Result<Self> {
        let service = pubsub::<T>(node, spec)?;
        let events = event(node, spec)?;
        let publisher = service
            .publisher_builder()
            .create()
            .map_err(|e| anyhow!("publisher on {}: {e:?}", spec.name))?;
        let notifier = events
            .notifier_builder()
            .create()
            .map_err(|e| anyhow!("notifier on {}: {e:?}", spec.name))?;
        Ok(Out {
            service,
            events,
            publisher,
            notifier,
        })
    }

    pub fn send(&self, m: T) -> Result<()> {
        self.publisher
            .send_copy(m)
            .map_err(|e| anyhow!("send: {e:?}"))?;
        self.notifier
            .notify()
            .map_err(|e| anyhow!("notify: {e:?}"))?;
        Ok(())
    }

    /// A subscriber and a listener are attached (someone will be woken).
    pub fn has_reader(&self) -> bool {
        self.service.dynamic_config().number_of_subscribers() > 0
            && self.events.dynamic_config().number_of_listeners() > 0
    }
}

/// A subscriber and its listener.
pub struct In<T: Message> {
    pub subscriber: Subscriber<ipc::Service, T, ()>,
    pub listener: Listener<ipc::Service>,
}

impl<T: Message> In<T> {
    pub fn open(node: &Node<ipc::Service>, spec: &ServiceSpec) -> Result<Self> {
        let subscriber = pubsub::<T>(node, spec)?
            .subscriber_builder()
            .buffer_size(spec.subscriber_max_buffer_size)
            .create()
            .map_err(|e| anyhow!("subscriber on {}: {e:?}", spec.name))?;
        let listener = event(node, spec)?
            .listener_builder()
            .create()
            .map_err(|e| anyhow!("listener on {}: {e:?}", spec.name))?;
        Ok(In {
            subscriber,
            listener,
        })
    }

    /// Takes the pending wake-ups; true if the publisher left (dropped or found dead).
    pub fn take_events(&self) -> bool {
        let mut gone = false;
        let _ = self.listener.try_wait(|e| {
            let id = e.id.as_value();
            gone |= id == event_id::NOTIFIER_DROPPED || id == event_id::NOTIFIER_DEAD;
        });
        gone
    }

    /// The next queued message, copied out.
    pub fn receive(&self) -> Result<Option<T>> {
        Ok(self
            .subscriber
            .receive()
            .context("receive")?
            .map(|s| *s.payload()))
    }
}
