//! Opening gpsdr's ports: every publisher and subscriber is built here, from [`crate::services`].

use iceoryx2::node::NodeCreationFailure;
use iceoryx2::port::listener::{Listener, ListenerCreateError};
use iceoryx2::port::notifier::{Notifier, NotifierCreateError, NotifierNotifyError};
use iceoryx2::port::publisher::{Publisher, PublisherCreateError};
use iceoryx2::port::subscriber::{Subscriber, SubscriberCreateError};
use iceoryx2::port::{ReceiveError, SendError};
use iceoryx2::prelude::*;
use iceoryx2::service::builder::event::EventOpenOrCreateError;
use iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenOrCreateError;

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use crate::clock::monotonic_now;
use crate::message::Message;
use crate::services::{ServiceSpec, Topic, event_id};

/// Where the bus lives. Processes see each other only with equal settings.
///
/// The default is iceoryx2's own (`/tmp/iceoryx2/`, `/dev/shm/iox2_*`). Tests and parallel
/// setups give each bus its own prefix and root so they never share files.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct BusConfig {
    /// File name prefix of every iceoryx2 file (iceoryx2's default: `iox2_`).
    pub prefix: Option<String>,
    /// Directory for iceoryx2's non-shm files (default `/tmp/iceoryx2/`).
    pub root: Option<String>,
}

impl BusConfig {
    /// Environment variable read by [`BusConfig::from_env`] for the prefix.
    pub const ENV_PREFIX: &'static str = "GPSDR_IOX2_PREFIX";
    /// Environment variable read by [`BusConfig::from_env`] for the root directory.
    pub const ENV_ROOT: &'static str = "GPSDR_IOX2_ROOT";

    /// From `GPSDR_IOX2_PREFIX` and `GPSDR_IOX2_ROOT`, where set and not empty.
    pub fn from_env() -> Self {
        let var = |k| std::env::var(k).ok().filter(|v: &String| !v.is_empty());
        BusConfig {
            prefix: var(Self::ENV_PREFIX),
            root: var(Self::ENV_ROOT),
        }
    }

    /// The environment's settings, each overridden by a given flag.
    pub fn from_env_with(prefix: Option<String>, root: Option<String>) -> Self {
        let env = BusConfig::from_env();
        BusConfig {
            prefix: prefix.or(env.prefix),
            root: root.or(env.root),
        }
    }

    fn to_iceoryx2(&self) -> Result<Config, BusOpenError> {
        let mut cfg = Config::default();
        if let Some(p) = &self.prefix {
            cfg.global.prefix = FileName::new(p.as_bytes())
                .map_err(|_| BusOpenError::InvalidPrefix { prefix: p.clone() })?;
        }
        if let Some(r) = &self.root {
            let with_slash = if r.ends_with('/') {
                r.clone()
            } else {
                format!("{r}/")
            };
            let path = Path::new(with_slash.as_bytes())
                .map_err(|_| BusOpenError::InvalidRoot { root: r.clone() })?;
            cfg.global.set_root_path(&path);
        }
        Ok(cfg)
    }
}

/// Opening the bus (the process's iceoryx2 node) failed.
#[derive(Debug, thiserror::Error)]
pub enum BusOpenError {
    #[error("invalid iceoryx2 file prefix {prefix:?}")]
    InvalidPrefix { prefix: String },
    #[error("invalid iceoryx2 root directory {root:?}")]
    InvalidRoot { root: String },
    #[error("invalid node name {name:?}")]
    InvalidNodeName { name: String },
    #[error("creating the iceoryx2 node failed")]
    Node(#[source] NodeCreationFailure),
    #[error(transparent)]
    Shm(#[from] crate::shm_guard::ShmGuardError),
}

/// Opening a port on a service from the table failed.
#[derive(Debug, thiserror::Error)]
pub enum PortOpenError {
    #[error("invalid service name {service:?}")]
    InvalidServiceName { service: &'static str },
    #[error("opening publish-subscribe service {service}")]
    PublishSubscribe {
        service: &'static str,
        #[source]
        source: PublishSubscribeOpenOrCreateError,
    },
    #[error("opening event service {service}")]
    Event {
        service: &'static str,
        #[source]
        source: EventOpenOrCreateError,
    },
    #[error("creating a publisher on {service}")]
    Publisher {
        service: &'static str,
        #[source]
        source: PublisherCreateError,
    },
    #[error("creating a notifier on {service}")]
    Notifier {
        service: &'static str,
        #[source]
        source: NotifierCreateError,
    },
    #[error("creating a subscriber on {service}")]
    Subscriber {
        service: &'static str,
        #[source]
        source: SubscriberCreateError,
    },
    #[error("creating a listener on {service}")]
    Listener {
        service: &'static str,
        #[source]
        source: ListenerCreateError,
    },
}

/// Publishing a sample failed.
#[derive(Debug, thiserror::Error)]
pub enum PublishError {
    #[error("sending on {service}")]
    Send {
        service: &'static str,
        #[source]
        source: SendError,
    },
    #[error("notifying the listeners of {service}")]
    Notify {
        service: &'static str,
        #[source]
        source: NotifierNotifyError,
    },
}

/// Receiving a sample failed.
#[derive(Debug, thiserror::Error)]
#[error("receiving on {service}")]
pub struct SubscribeReceiveError {
    pub service: &'static str,
    #[source]
    pub source: ReceiveError,
}

/// One process's connection to the bus: its iceoryx2 node.
#[derive(Debug)]
pub struct Bus {
    node: Node<ipc::Service>,
}

impl Bus {
    /// Opens the bus as node `node_name` (shown by iceoryx2's tools, e.g. `gpsdr-fusion`).
    ///
    /// iceoryx2 logs only errors unless `IOX2_LOG_LEVEL` says otherwise.
    pub fn open(node_name: &str, config: &BusConfig) -> Result<Bus, BusOpenError> {
        set_log_level_from_env_or(LogLevel::Error);
        let cfg = config.to_iceoryx2()?;
        let name = NodeName::new(node_name).map_err(|_| BusOpenError::InvalidNodeName {
            name: node_name.to_owned(),
        })?;
        // iceoryx2's world-writable management file: another user's is refused, ours is
        // made 0600 (crate::shm_guard).
        let prefix = config.prefix.as_deref().unwrap_or("iox2_");
        crate::shm_guard::check_owner(prefix)?;
        let node = NodeBuilder::new()
            .name(&name)
            .config(&cfg)
            .create::<ipc::Service>()
            .map_err(BusOpenError::Node)?;
        crate::shm_guard::restrict(prefix)?;
        Ok(Bus { node })
    }

    /// The iceoryx2 node, for `node.wait(..)` loops and WaitSets.
    pub fn node(&self) -> &Node<ipc::Service> {
        &self.node
    }

    /// A publisher for `topic`, with its notifier; the service is created if it does not exist.
    /// Its `header.seq` counts its own messages, from 0.
    pub fn publisher<T: Message>(
        &self,
        topic: Topic<T>,
    ) -> Result<TopicPublisher<T>, PortOpenError> {
        self.publisher_with_seq(topic, &SeqCounter::new())
    }

    /// A publisher whose `header.seq` comes from `seq`, shared with the other publishers
    /// given the same counter: a sensor process numbers all its messages, on all its
    /// services, with one sequence (the daemon's merger orders each process by it).
    pub fn publisher_with_seq<T: Message>(
        &self,
        topic: Topic<T>,
        seq: &SeqCounter,
    ) -> Result<TopicPublisher<T>, PortOpenError> {
        let spec = topic.spec;
        let service = spec.name;
        let service_factory = self.open_publish_subscribe::<T>(&spec)?;
        let publisher = service_factory
            .publisher_builder()
            .create()
            .map_err(|source| PortOpenError::Publisher { service, source })?;
        let notifier = self
            .open_event(&spec)?
            .notifier_builder()
            .create()
            .map_err(|source| PortOpenError::Notifier { service, source })?;
        Ok(TopicPublisher {
            spec,
            service: service_factory,
            publisher,
            notifier,
            seq: seq.clone(),
        })
    }

    /// A subscriber for `topic`, with its listener; the service is created if it does not
    /// exist, so a subscriber may start before its publisher.
    pub fn subscriber<T: Message>(
        &self,
        topic: Topic<T>,
    ) -> Result<TopicSubscriber<T>, PortOpenError> {
        let spec = topic.spec;
        let service = spec.name;
        let service_factory = self.open_publish_subscribe::<T>(&spec)?;
        let subscriber = service_factory
            .subscriber_builder()
            // Explicit, though iceoryx2 defaults to the service's maximum (it is the table's number).
            .buffer_size(spec.subscriber_max_buffer_size)
            .create()
            .map_err(|source| PortOpenError::Subscriber { service, source })?;
        let listener = self
            .open_event(&spec)?
            .listener_builder()
            .create()
            .map_err(|source| PortOpenError::Listener { service, source })?;
        Ok(TopicSubscriber {
            spec,
            service: service_factory,
            subscriber,
            listener,
        })
    }

    fn open_publish_subscribe<T: Message>(
        &self,
        spec: &ServiceSpec,
    ) -> Result<PubSubFactory<T>, PortOpenError> {
        open_publish_subscribe(&self.node, spec)
    }

    fn open_event(&self, spec: &ServiceSpec) -> Result<EventFactory, PortOpenError> {
        open_event(&self.node, spec)
    }
}

/// A publish-subscribe service's factory on gpsdr's bus.
pub type PubSubFactory<T> =
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, T, ()>;
/// An event service's factory on gpsdr's bus.
pub type EventFactory = iceoryx2::service::port_factory::event::PortFactory<ipc::Service>;

fn service_name(spec: &ServiceSpec) -> Result<ServiceName, PortOpenError> {
    ServiceName::new(spec.name)
        .map_err(|_| PortOpenError::InvalidServiceName { service: spec.name })
}

/// The publish-subscribe service of `spec` with the table's settings, on `node`: how
/// every gpsdr port (and the benchmarks' bare iceoryx2 relay) opens it.
pub fn open_publish_subscribe<T: Message>(
    node: &Node<ipc::Service>,
    spec: &ServiceSpec,
) -> Result<PubSubFactory<T>, PortOpenError> {
    node.service_builder(&service_name(spec)?)
        .publish_subscribe::<T>()
        .history_size(spec.history_size)
        .subscriber_max_buffer_size(spec.subscriber_max_buffer_size)
        .max_publishers(spec.max_publishers)
        .max_subscribers(spec.max_subscribers)
        .open_or_create()
        .map_err(|source| PortOpenError::PublishSubscribe {
            service: spec.name,
            source,
        })
}

/// The event service of the same name as `spec`'s, with the table's settings and
/// gpsdr's notifier event ids, on `node`.
pub fn open_event(
    node: &Node<ipc::Service>,
    spec: &ServiceSpec,
) -> Result<EventFactory, PortOpenError> {
    node.service_builder(&service_name(spec)?)
        .event()
        .max_notifiers(spec.max_publishers)
        .max_listeners(spec.max_subscribers)
        .notifier_created_event(EventId::new(event_id::NOTIFIER_CREATED))
        .notifier_dropped_event(EventId::new(event_id::NOTIFIER_DROPPED))
        .notifier_dead_event(EventId::new(event_id::NOTIFIER_DEAD))
        .open_or_create()
        .map_err(|source| PortOpenError::Event {
            service: spec.name,
            source,
        })
}

/// One sequence of `header.seq` numbers, from 0, shared by the publishers made with it
/// ([`Bus::publisher_with_seq`]); clones share the count.
#[derive(Clone, Debug, Default)]
pub struct SeqCounter(Arc<AtomicU64>);

impl SeqCounter {
    pub fn new() -> Self {
        SeqCounter::default()
    }

    /// The number the next message will get.
    pub fn peek(&self) -> u64 {
        self.0.load(Ordering::Relaxed)
    }

    fn take(&self) -> u64 {
        self.0.fetch_add(1, Ordering::Relaxed)
    }
}

/// A publisher plus the notifier that wakes the subscribers.
#[derive(Debug)]
pub struct TopicPublisher<T: Message> {
    spec: ServiceSpec,
    service: PubSubFactory<T>,
    publisher: Publisher<ipc::Service, T, ()>,
    notifier: Notifier<ipc::Service>,
    seq: SeqCounter,
}

impl<T: Message> TopicPublisher<T> {
    pub fn spec(&self) -> &ServiceSpec {
        &self.spec
    }

    /// Subscribers currently connected to the service (from any process).
    pub fn subscriber_count(&self) -> usize {
        self.service.dynamic_config().number_of_subscribers()
    }

    /// Stamps `header.seq` (the next number of this publisher's [`SeqCounter`]) and
    /// `header.t_publish_ns` (now), sends, and wakes the listeners. Returns the number of
    /// subscribers reached. A failed send still uses up its number (a gap, as a loss).
    pub fn publish(&mut self, mut msg: T) -> Result<usize, PublishError> {
        let header = msg.header_mut();
        header.seq = self.seq.take();
        header.t_publish_ns = monotonic_now().as_ns();
        self.publish_as_is(msg)
    }

    /// Sends `msg` with its header untouched (replay), and wakes the listeners.
    pub fn publish_as_is(&mut self, msg: T) -> Result<usize, PublishError> {
        let service = self.spec.name;
        let reached = self
            .publisher
            .send_copy(msg)
            .map_err(|source| PublishError::Send { service, source })?;
        self.notifier
            .notify()
            .map_err(|source| PublishError::Notify { service, source })?;
        Ok(reached)
    }
}

/// A subscriber plus the listener a WaitSet waits on.
#[derive(Debug)]
pub struct TopicSubscriber<T: Message> {
    spec: ServiceSpec,
    service: PubSubFactory<T>,
    subscriber: Subscriber<ipc::Service, T, ()>,
    listener: Listener<ipc::Service>,
}

impl<T: Message> TopicSubscriber<T> {
    pub fn spec(&self) -> &ServiceSpec {
        &self.spec
    }

    /// Publishers currently connected to the service (from any process).
    pub fn publisher_count(&self) -> usize {
        self.service.dynamic_config().number_of_publishers()
    }

    /// The listener to attach to a WaitSet (e.g. with `attach_deadline(listener, spec.deadline)`).
    pub fn listener(&self) -> &Listener<ipc::Service> {
        &self.listener
    }

    /// Consumes the pending wake-ups (a WaitSet keeps firing until they are taken) and
    /// returns their event ids (see [`crate::services::event_id`]).
    pub fn take_events(&self) -> Vec<usize> {
        let mut ids = Vec::new();
        self.for_each_event(|e| ids.push(e));
        ids
    }

    /// [`Self::take_events`] without allocating: `f` gets each event id. For loops that
    /// run once per sample.
    pub fn for_each_event(&self, mut f: impl FnMut(usize)) {
        // An error here only means no events could be read; receive() still works.
        let _ = self.listener.try_wait(|e| f(e.id.as_value()));
    }

    /// The next queued sample, copied out, or `None` when the queue is empty.
    pub fn receive(&self) -> Result<Option<T>, SubscribeReceiveError> {
        match self.subscriber.receive() {
            Ok(Some(sample)) => Ok(Some(*sample.payload())),
            Ok(None) => Ok(None),
            Err(source) => Err(SubscribeReceiveError {
                service: self.spec.name,
                source,
            }),
        }
    }
}
