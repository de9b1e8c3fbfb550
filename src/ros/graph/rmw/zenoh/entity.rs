//! What the node's own Zenoh endpoints (publishers, subscriptions, clients, servers) share
//! with rmw_zenoh's: the data key expression and the liveliness token, both carrying the
//! type's real hash (type_hash.rs), the entity's gid, and the 33-byte attachment every
//! sample, query and reply carries.
//!
//! ros2-client's Zenoh endpoints name the hash of the few ROS interfaces it knows and an
//! all-zero one for the rest, so an rmw_zenoh node would neither receive the project's
//! topics nor reach its services. Its session, graph cache, node token and logger stay in
//! use.
use std::sync::atomic::{AtomicI64, AtomicU64, Ordering};

use ros2_client::qos::{Durability, History, Liveliness, Reliability};
use ros2_client::{
    CreateError, CreateResult, EntityKind, Name, NodeName, QosProfile, ServiceTypeName,
};
use zenoh::bytes::ZBytes;
use zenoh::liveliness::LivelinessToken;
use zenoh::{Session, Wait};
use zenoh_ext::{ZDeserializer, ZSerializer};

use super::type_hash::{dds_service_type, type_hash};

/// rmw_zenoh's admin space, under which every liveliness token lives.
const ADMIN_SPACE: &str = "@ros2_lv";

/// The first entity id of the node's own endpoints: ros2-client numbers its entities from 0
/// in the same node, and ids must not repeat within a node.
const FIRST_OWN_ENTITY: u64 = 1 << 32;

/// The node an entity belongs to, as its liveliness token names it.
pub struct EntityOwner {
    session: Session,
    domain: u16,
    node_id: u64,
    node_name: NodeName,
    next_entity: AtomicU64,
}

/// A declared endpoint: its gid and the token that keeps it in the graph.
pub struct Entity {
    pub gid: [u8; 16],
    pub token: LivelinessToken,
}

impl EntityOwner {
    /// The node `node_id` of `session` (ros2-client's numbering: the contexts's nodes in the
    /// order they were made).
    pub fn new(session: Session, domain: u16, node_id: u64, node_name: NodeName) -> Self {
        EntityOwner {
            session,
            domain,
            node_id,
            node_name,
            next_entity: AtomicU64::new(FIRST_OWN_ENTITY),
        }
    }

    pub fn session(&self) -> &Session {
        &self.session
    }

    /// Declares `endpoint`'s liveliness token; its gid is the token key's XXH3-128, as
    /// rmw_zenoh derives it.
    pub fn declare(
        &self,
        kind: EntityKind,
        endpoint: &Endpoint,
        qos: &QosProfile,
    ) -> zenoh::Result<Entity> {
        let key = format!(
            "{ADMIN_SPACE}/{domain}/{zid}/{node}/{entity}/{kind}/%/{namespace}/{name}/{topic}/{dds_type}/{hash}/{qos}",
            domain = self.domain,
            zid = self.session.zid(),
            node = self.node_id,
            entity = self.next_entity.fetch_add(1, Ordering::Relaxed),
            kind = kind.code(),
            namespace = mangle(self.node_name.namespace()),
            name = mangle(self.node_name.base_name()),
            topic = mangle(&endpoint.name),
            dds_type = endpoint.dds_type,
            hash = endpoint.hash,
            qos = encode_qos(qos),
        );
        let gid = xxhash_rust::xxh3::xxh3_128(key.as_bytes()).to_le_bytes();
        let token = self.session.liveliness().declare_token(key).wait()?;
        Ok(Entity { gid, token })
    }

    /// `<domain>/<name>/<type>/<hash>`: where `endpoint`'s samples and queries go, under its
    /// own hash, or under any (`*`) for a receiver.
    pub fn data_key(&self, endpoint: &Endpoint, any_hash: bool) -> String {
        let hash = if any_hash { "*" } else { endpoint.hash };
        data_key(self.domain, &endpoint.name, &endpoint.dds_type, hash)
    }
}

/// A topic or service as its keys name it: fully qualified name, DDS type, type hash.
pub struct Endpoint {
    pub name: String,
    pub dds_type: String,
    pub hash: &'static str,
}

impl Endpoint {
    pub fn topic(topic: &ros2_client::zenoh::Topic) -> CreateResult<Self> {
        Endpoint::new(topic.name().to_owned(), topic.type_name().to_owned())
    }

    /// The service `name` of `owner`'s node.
    pub fn service(
        owner: &EntityOwner,
        name: &Name,
        type_name: &ServiceTypeName,
    ) -> CreateResult<Self> {
        Endpoint::new(resolve(name, &owner.node_name), dds_service_type(type_name))
    }

    fn new(name: String, dds_type: String) -> CreateResult<Self> {
        let hash = type_hash(&dds_type).map_err(|e| CreateError::BadParameter {
            reason: e.to_string(),
        })?;
        Ok(Endpoint {
            name,
            dds_type,
            hash,
        })
    }
}

/// The fully qualified name of `name`, relative ones under `node`'s namespace.
fn resolve(name: &Name, node: &NodeName) -> String {
    match node.namespace() {
        _ if name.is_absolute() => name.to_string(),
        "/" => format!("/{name}"),
        namespace => format!("{namespace}/{name}"),
    }
}

/// `<domain>/<name>/<type>/<hash>`.
fn data_key(domain: u16, fully_qualified: &str, dds_type: &str, hash: &str) -> String {
    format!(
        "{domain}/{}/{dds_type}/{hash}",
        fully_qualified.trim_matches('/')
    )
}

/// A name inside a liveliness key: `/` becomes `%`, and an empty one `%`.
fn mangle(name: &str) -> String {
    if name.is_empty() {
        "%".into()
    } else {
        name.replace('/', "%")
    }
}

/// rmw_zenoh's compact QoS in a liveliness key, each field empty where it is the default:
/// `reliability:durability:history,depth:deadline:lifespan:liveliness,lease`.
fn encode_qos(qos: &QosProfile) -> String {
    let reliability = match qos.reliability {
        Reliability::Reliable { .. } => "",
        Reliability::BestEffort => "2",
    };
    let durability = match qos.durability {
        Durability::Volatile => "",
        Durability::TransientLocal => "1",
    };
    let history = match qos.history {
        History::KeepLast { depth } => format!(",{depth}"),
        History::KeepAll => "2,0".into(),
    };
    let liveliness = match qos.liveliness {
        Liveliness::Automatic => "",
        Liveliness::ManualByTopic => "3",
    };
    let time = |d: Option<std::time::Duration>| {
        d.map_or(",".into(), |d| {
            format!("{},{}", d.as_secs(), d.subsec_nanos())
        })
    };
    format!(
        "{reliability}:{durability}:{history}:{}:{}:{liveliness},{}",
        time(qos.deadline),
        time(qos.lifespan),
        time(qos.liveliness_lease)
    )
}

/// What rides with every sample, query and reply: a sequence number, the wall clock and the
/// sender's gid, in zenoh-ext's serialization.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Attachment {
    pub sequence_number: i64,
    pub source_timestamp: i64,
    pub source_gid: [u8; 16],
}

impl Attachment {
    /// The next of `counter` (from 1), stamped now.
    pub fn next(counter: &AtomicI64, source_gid: [u8; 16]) -> Self {
        Attachment::stamped(counter.fetch_add(1, Ordering::Relaxed) + 1, source_gid)
    }

    pub fn stamped(sequence_number: i64, source_gid: [u8; 16]) -> Self {
        let now = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH);
        Attachment {
            sequence_number,
            source_timestamp: now.map_or(0, |d| d.as_nanos() as i64),
            source_gid,
        }
    }

    pub fn to_zbytes(self) -> ZBytes {
        let mut s = ZSerializer::new();
        s.serialize(self.sequence_number);
        s.serialize(self.source_timestamp);
        s.serialize(self.source_gid);
        s.finish()
    }

    /// `None` when the bytes are not an attachment.
    pub fn from_zbytes(bytes: &ZBytes) -> Option<Self> {
        let mut d = ZDeserializer::new(bytes);
        Some(Attachment {
            sequence_number: d.deserialize().ok()?,
            source_timestamp: d.deserialize().ok()?,
            source_gid: d.deserialize().ok()?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_attachment_is_rmw_zenohs_33_bytes() {
        let a = Attachment {
            sequence_number: 7,
            source_timestamp: 0x0102_0304_0506_0708,
            source_gid: [0xab; 16],
        };
        let bytes = a.to_zbytes().to_bytes().to_vec();
        let mut expected = 7i64.to_le_bytes().to_vec();
        expected.extend(0x0102_0304_0506_0708i64.to_le_bytes());
        expected.push(16);
        expected.extend([0xab; 16]);
        assert_eq!(bytes, expected);
        assert_eq!(Attachment::from_zbytes(&a.to_zbytes()), Some(a));
        assert_eq!(Attachment::from_zbytes(&ZBytes::from(vec![1u8, 2])), None);
    }

    #[test]
    fn qos_is_encoded_as_rmw_zenoh_writes_it() {
        let keep_last = |depth| QosProfile {
            reliability: Reliability::Reliable {
                when_full: ros2_client::qos::WhenFull::DEFAULT,
            },
            history: History::KeepLast { depth },
            ..QosProfile::default()
        };
        // rmw_zenoh's own examples for its default profiles.
        assert_eq!(encode_qos(&keep_last(10)), "::,10:,:,:,,");
        let latched = QosProfile {
            durability: Durability::TransientLocal,
            reliability: Reliability::BestEffort,
            history: History::KeepAll,
            ..QosProfile::default()
        };
        assert_eq!(encode_qos(&latched), "2:1:2,0:,:,:,,");
    }

    #[test]
    fn names_are_mangled_and_resolved() {
        assert_eq!(mangle("/lander/state"), "%lander%state");
        assert_eq!(mangle(""), "%");
        let sim = NodeName::new("/lander", "sim").unwrap();
        assert_eq!(
            resolve(&Name::parse("state").unwrap(), &sim),
            "/lander/state"
        );
        assert_eq!(resolve(&Name::parse("/clock").unwrap(), &sim), "/clock");
        let top = NodeName::new("/", "learner").unwrap();
        assert_eq!(resolve(&Name::parse("clock").unwrap(), &top), "/clock");
        assert_eq!(data_key(3, "/lander/state", "T", "H"), "3/lander/state/T/H");
    }
}
