//! Service names and the one place that opens them. iceoryx2's defaults (2 publishers,
//! 8 subscribers, 20 nodes per service) are fixed by whoever creates a service first, so every
//! process opens every service through these functions with limits derived from the face size.

use iceoryx2::port::publisher::Publisher;
use iceoryx2::prelude::*;

use crate::error::WireError;
use crate::messages::{Command, FaceDescription, Measurement};
use crate::ports::{
    CommandReceiver, CommandSender, MeasurementReceiver, MeasurementSender, Receiver, Sender,
};

/// Extra subscribers and nodes on every service for monitors (a Python view, `longwall` tools).
pub const MONITOR_SLOTS: usize = 8;
/// Samples a subscriber buffers. A receiver drains them each tick and keeps the one it asks
/// for, so on the wall clock a late sample of the tick before can wait beside this tick's,
/// with room left for a monitor that reads a little late.
pub const SUBSCRIBER_BUFFER: usize = 4;

/// A face name: the namespace of every service and file of one running face.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FaceName(String);

impl FaceName {
    pub fn new(name: &str) -> Result<Self, WireError> {
        let ok = !name.is_empty()
            && name.len() <= 48
            && name
                .bytes()
                .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-');
        if ok {
            Ok(Self(name.to_owned()))
        } else {
            Err(WireError::BadFaceName(name.to_owned()))
        }
    }

    /// The face name a host's own supports use on a face across hosts: the face's, with the
    /// host's name (`<face>-<host>`), so each host's services and block are its own.
    pub fn of_host(face: &str, host: &str) -> Result<Self, WireError> {
        Self::new(&format!("{face}-{host}"))
    }

    pub fn as_str(&self) -> &str {
        &self.0
    }

    pub fn measurements(&self) -> String {
        format!("longwall/{}/measurements", self.0)
    }

    pub fn command(&self, support: usize) -> String {
        format!("longwall/{}/support/{support}/command", self.0)
    }

    /// What the face is (supports, control period, fingerprint, run id), for monitors.
    pub fn description(&self) -> String {
        format!("longwall/{}/face", self.0)
    }

    /// Prefix of every file iceoryx2 creates for this face (in /dev/shm and its root
    /// directory), so that one face's resources can be told from another's and cleaned alone.
    pub fn file_prefix(&self) -> String {
        format!("iox2_lw_{}_", self.0)
    }

    /// The iceoryx2 config of this face: the global one with the face's file prefix. Every
    /// process of the face, and any monitor, must use the same prefix to see its services.
    pub fn iceoryx_config(&self) -> Result<Config, WireError> {
        let mut config = Config::global_config().clone();
        let prefix = self.file_prefix();
        config.global.prefix =
            FileName::new(prefix.as_bytes()).map_err(ice("file prefix", &prefix))?;
        Ok(config)
    }

    /// Node name of a process of this face.
    pub fn node_name(&self, role: &str) -> String {
        format!("longwall/{}/{role}", self.0)
    }
}

fn ice<'a, E: core::fmt::Debug>(
    what: &'static str,
    service: &'a str,
) -> impl FnOnce(E) -> WireError + 'a {
    move |e| WireError::Iceoryx {
        what,
        service: service.to_owned(),
        detail: format!("{e:?}"),
    }
}

/// Why a service would not open. A service's limits are fixed by whoever creates it: when they
/// are not the face's, another process created it first — typically a monitor that used
/// `open_or_create` before the face started — and the face cannot start until it is gone.
fn opening_failed<E: core::fmt::Debug>(service: &str, e: E) -> WireError {
    let detail = format!("{e:?}");
    if detail.contains("DoesNotSupport") || detail.contains("Incompatible") {
        WireError::Incompatible {
            service: service.to_owned(),
            detail,
        }
    } else {
        WireError::Iceoryx {
            what: "open service",
            service: service.to_owned(),
            detail,
        }
    }
}

fn service_name(name: &str) -> Result<ServiceName, WireError> {
    ServiceName::new(name).map_err(ice("service name", name))
}

/// iceoryx2 logs through its own logger (to stderr); keep it to errors unless IOX2_LOG_LEVEL
/// says otherwise. Call before the first iceoryx2 call of a process.
pub fn quiet_iceoryx_logs() {
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error);
}

/// One process's connection to a face: its iceoryx2 node, and the one place that opens the
/// face's services (or creates them, with limits for up to `max_supports` supports) and hands
/// out typed ports.
#[derive(Debug)]
pub struct FaceServices {
    node: Node<ipc::Service>,
    face: FaceName,
    max_supports: usize,
}

impl FaceServices {
    /// Join `face` as `role` (`plant`, `support-3`, ...): an iceoryx2 node named for both,
    /// without iceoryx2's own signal handler (the processes install theirs and decide how to
    /// stop).
    pub fn join(face: &FaceName, role: &str, max_supports: usize) -> Result<Self, WireError> {
        Ok(Self {
            node: face_node(face, role)?,
            face: face.clone(),
            max_supports,
        })
    }

    /// Open (or create) a support's service with the face's limits: one publisher, `subscribers`
    /// plus the monitor slots, and enough nodes for all of them.
    fn service<T: core::fmt::Debug + ZeroCopySend>(
        &self,
        name: &str,
        subscribers: usize,
        history: usize,
    ) -> Result<PortFactory<T>, WireError> {
        self.node
            .service_builder(&service_name(name)?)
            .publish_subscribe::<T>()
            .max_publishers(1)
            .max_subscribers(subscribers + MONITOR_SLOTS)
            .max_nodes(subscribers + 1 + MONITOR_SLOTS)
            .subscriber_max_buffer_size(SUBSCRIBER_BUFFER)
            .history_size(history)
            .enable_safe_overflow(true)
            .open_or_create()
            .map_err(|e| opening_failed(name, e))
    }

    /// A support's own publisher on one of its services; a second process is refused.
    fn own_sender<T: core::fmt::Debug + Copy + ZeroCopySend + 'static>(
        &self,
        support: usize,
        name: String,
        factory: PortFactory<T>,
    ) -> Result<Sender<T>, WireError> {
        let publisher: Publisher<ipc::Service, T, ()> =
            factory.publisher_builder().create().map_err(|e| match e {
                iceoryx2::port::publisher::PublisherCreateError::ExceedsMaxSupportedPublishers => {
                    WireError::DuplicateSupport {
                        id: support,
                        face: self.face.as_str().to_owned(),
                        service: name.clone(),
                    }
                }
                other => ice("publisher", &name)(other),
            })?;
        Ok(Sender::new(publisher, name))
    }

    fn receiver<T: core::fmt::Debug + Copy + ZeroCopySend + 'static>(
        name: String,
        factory: PortFactory<T>,
    ) -> Result<Receiver<T>, WireError> {
        let subscriber = factory
            .subscriber_builder()
            .create()
            .map_err(ice("subscriber", &name))?;
        Ok(Receiver::new(subscriber, name))
    }

    /// The measurement service: like [`Self::service`] with every support subscribed, for a
    /// slice payload (iceoryx2 builds slices with a builder of their own).
    fn measurements_service(&self) -> Result<PortFactory<[Measurement]>, WireError> {
        let name = self.face.measurements();
        self.node
            .service_builder(&service_name(&name)?)
            .publish_subscribe::<[Measurement]>()
            .max_publishers(1)
            .max_subscribers(self.max_supports + MONITOR_SLOTS)
            .max_nodes(self.max_supports + 1 + MONITOR_SLOTS)
            .subscriber_max_buffer_size(SUBSCRIBER_BUFFER)
            .history_size(1)
            .enable_safe_overflow(true)
            .open_or_create()
            .map_err(|e| opening_failed(&name, e))
    }

    /// The plant's publisher of the measurement slice of `supports` entries.
    pub fn measurement_sender(&self, supports: usize) -> Result<MeasurementSender, WireError> {
        let name = self.face.measurements();
        let publisher = self
            .measurements_service()?
            .publisher_builder()
            .initial_max_slice_len(supports)
            .create()
            .map_err(ice("measurement publisher", &name))?;
        Ok(MeasurementSender::new(publisher, name, supports))
    }

    pub fn measurement_receiver(&self) -> Result<MeasurementReceiver, WireError> {
        let name = self.face.measurements();
        let subscriber = self
            .measurements_service()?
            .subscriber_builder()
            .create()
            .map_err(ice("measurement subscriber", &name))?;
        Ok(MeasurementReceiver::new(subscriber, name))
    }

    /// The support's own command publisher (one subscriber, the plant, and the monitor slots;
    /// no history).
    pub fn command_sender(&self, support: usize) -> Result<CommandSender, WireError> {
        let name = self.face.command(support);
        let factory = self.service::<Command>(&name, 1, 0)?;
        self.own_sender(support, name, factory)
    }

    pub fn command_receiver(&self, support: usize) -> Result<CommandReceiver, WireError> {
        let name = self.face.command(support);
        let factory = self.service::<Command>(&name, 1, 0)?;
        Self::receiver(name, factory)
    }

    /// The plant's publisher of the face's description (kept for every late subscriber).
    pub fn description_sender(&self) -> Result<Sender<FaceDescription>, WireError> {
        let name = self.face.description();
        let factory = self.service::<FaceDescription>(&name, 0, 1)?;
        let publisher = factory
            .publisher_builder()
            .create()
            .map_err(ice("publisher", &name))?;
        Ok(Sender::new(publisher, name))
    }
}

/// An iceoryx2 node named for the face and the role, without iceoryx2's own signal handler.
fn face_node(face: &FaceName, role: &str) -> Result<Node<ipc::Service>, WireError> {
    let name = face.node_name(role);
    let node_name = NodeName::new(&name).map_err(ice("node name", &name))?;
    let config = face.iceoryx_config()?;
    NodeBuilder::new()
        .config(&config)
        .name(&node_name)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(ice("node creation", &name))
}

/// A monitor on a running face (`longwall watch`): it *opens* the face's description and its
/// measurement slices, never creates them, so it takes one of the [`MONITOR_SLOTS`] and cannot
/// fix the face's limits. Both services overflow safely: a monitor that reads late loses
/// slices, and the plant never waits for it.
#[derive(Debug)]
pub struct FaceMonitor {
    description: Receiver<FaceDescription>,
    measurements: MeasurementReceiver,
    // Dropped last: the ports above belong to it.
    _node: Node<ipc::Service>,
}

impl FaceMonitor {
    /// Open `face`'s services as `role`; [`WireError::NoSuchFace`] when no plant of that name
    /// has created them.
    pub fn open(face: &FaceName, role: &str) -> Result<Self, WireError> {
        let node = face_node(face, role)?;
        let missing = |service: &str| {
            let face = face.as_str().to_owned();
            let service = service.to_owned();
            move |e: iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenError| {
                if e == iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenError::DoesNotExist {
                    WireError::NoSuchFace(face)
                } else {
                    opening_failed(&service, e)
                }
            }
        };
        let name = face.description();
        let subscriber = node
            .service_builder(&service_name(&name)?)
            .publish_subscribe::<FaceDescription>()
            .open()
            .map_err(missing(&name))?
            .subscriber_builder()
            .create()
            .map_err(ice("subscriber", &name))?;
        let description = Receiver::new(subscriber, name);
        let name = face.measurements();
        let subscriber = node
            .service_builder(&service_name(&name)?)
            .publish_subscribe::<[Measurement]>()
            .open()
            .map_err(missing(&name))?
            .subscriber_builder()
            .create()
            .map_err(ice("measurement subscriber", &name))?;
        let measurements = MeasurementReceiver::new(subscriber, name);
        Ok(Self {
            description,
            measurements,
            _node: node,
        })
    }

    /// The face's description (kept by the service for late subscribers), once it came.
    pub fn description(&self) -> Result<Option<FaceDescription>, WireError> {
        let mut newest = None;
        while let Some(d) = self.description.receive()? {
            newest = Some(d);
        }
        Ok(newest)
    }

    /// The newest measurement slice since the last call, if any came.
    pub fn latest_slice(&self) -> Result<Option<Vec<Measurement>>, WireError> {
        self.measurements.latest_slice()
    }
}

type PortFactory<T> =
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, T, ()>;

/// Remove what dead processes of a face left behind (iceoryx2 does not do it for survivors).
/// Returns how many dead nodes were cleaned.
pub fn cleanup_dead_nodes(face: &FaceName) -> usize {
    let Ok(config) = face.iceoryx_config() else {
        return 0;
    };
    let mut cleaned = 0;
    let _ = Node::<ipc::Service>::list(&config, |state| {
        if let NodeState::<ipc::Service>::Dead(view) = state
            && view.try_remove_stale_resources().is_ok()
        {
            cleaned += 1;
        }
        CallbackProgression::Continue
    });
    cleaned
}

/// After every process of a face has exited and [`cleanup_dead_nodes`] ran: remove whatever
/// files with the face's prefix remain (iceoryx2 keeps a per-prefix management segment in
/// /dev/shm). Returns how many files were removed.
pub fn remove_face_files(face: &FaceName) -> usize {
    let prefix = face.file_prefix();
    let mut removed = 0;
    let mut dirs = vec![std::path::PathBuf::from("/dev/shm")];
    if let Ok(config) = face.iceoryx_config() {
        dirs.push(std::path::PathBuf::from(
            config.global.root_path().to_string(),
        ));
    }
    while let Some(dir) = dirs.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for entry in entries.flatten() {
            let path = entry.path();
            let is_ours = entry.file_name().to_string_lossy().starts_with(&prefix);
            match entry.file_type() {
                Ok(t) if t.is_dir() && dir.as_os_str() != "/dev/shm" => dirs.push(path),
                Ok(t) if t.is_file() && is_ours && std::fs::remove_file(&path).is_ok() => {
                    removed += 1
                }
                _ => {}
            }
        }
    }
    removed
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn face_names_are_checked() {
        assert!(FaceName::new("test-face_1").is_ok());
        for bad in ["", "a/b", "with space", &"x".repeat(49)] {
            assert!(FaceName::new(bad).is_err(), "{bad:?}");
        }
        let f = FaceName::new("f").expect("valid");
        assert_eq!(f.command(3), "longwall/f/support/3/command");
    }
}

#[cfg(test)]
mod deploy_config {
    use iceoryx2::prelude::*;

    /// deploy/iceoryx2.toml is a valid iceoryx2 config with the face-sized limits it promises.
    #[test]
    fn deploy_iceoryx2_config_loads() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../deploy/iceoryx2.toml");
        let file = FilePath::new(path.as_bytes()).expect("path");
        let config = iceoryx2::config::Config::from_file(&file)
            .expect("deploy/iceoryx2.toml is an iceoryx2 config");
        assert!(config.defaults.publish_subscribe.max_subscribers >= 1024 + super::MONITOR_SLOTS);
        assert!(config.defaults.publish_subscribe.max_nodes > 1024 + super::MONITOR_SLOTS);
    }
}
