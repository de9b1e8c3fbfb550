//! A topic's writer over Zenoh that names its type's real hash, in its key expression and
//! its liveliness token, so rmw_zenoh's subscribers receive it (entity.rs says why
//! not ros2-client's).
use std::marker::PhantomData;
use std::sync::atomic::AtomicI64;

use ros2_client::{CreateResult, EntityKind, QosProfile, WriteError, WriteResult};
use serde::Serialize;
use zenoh::Wait;

use super::entity::{Attachment, Endpoint, Entity, EntityOwner};
use crate::ros::graph::cdr::to_cdr;

/// A writer of `M` messages on one topic.
pub struct ZenohPublisher<M> {
    publisher: zenoh::pubsub::Publisher<'static>,
    sequence: AtomicI64,
    entity: Entity,
    message: PhantomData<fn(M)>,
}

impl<M: Serialize> ZenohPublisher<M> {
    /// A writer on `topic` of `owner`'s node (`qos` instead of the topic's own).
    pub fn new(
        owner: &EntityOwner,
        topic: &ros2_client::zenoh::Topic,
        qos: Option<QosProfile>,
    ) -> CreateResult<Self> {
        let endpoint = Endpoint::topic(topic)?;
        let qos = qos.unwrap_or_else(|| topic.qos().clone());
        let publisher = owner
            .session()
            .declare_publisher(owner.data_key(&endpoint, false))
            .wait()?;
        let entity = owner.declare(EntityKind::Publisher, &endpoint, &qos)?;
        Ok(ZenohPublisher {
            publisher,
            sequence: AtomicI64::new(0),
            entity,
            message: PhantomData,
        })
    }

    pub fn publish(&self, message: M) -> WriteResult<(), M> {
        let payload = match to_cdr(&message) {
            Ok(payload) => payload,
            Err(e) => {
                return Err(WriteError::Serialization {
                    reason: e.to_string(),
                    data: message,
                })
            }
        };
        let attachment = Attachment::next(&self.sequence, self.entity.gid);
        self.publisher
            .put(payload)
            .attachment(attachment.to_zbytes())
            .wait()
            .map_err(|e| WriteError::Middleware {
                reason: e.to_string(),
                data: message,
            })
    }
}
