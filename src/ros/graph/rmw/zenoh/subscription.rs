//! A topic's reader over Zenoh whose liveliness token names its type's real hash
//! (entity.rs says why not ros2-client's). It takes samples under any hash: an
//! rmw_zenoh publisher's real one, or the all-zero one of a ros2-client node's.
use std::marker::PhantomData;

use futures::stream::{self, FusedStream, StreamExt};
use ros2_client::{
    CreateResult, EntityKind, Gid, MessageInfo, QosProfile, ROSTime, ReadError, ReadResult,
};
use serde::de::DeserializeOwned;
use zenoh::handlers::FifoChannelHandler;
use zenoh::pubsub::Subscriber;
use zenoh::sample::Sample;
use zenoh::Wait;

use super::entity::{Attachment, Endpoint, Entity, EntityOwner};
use crate::ros::graph::cdr::from_cdr;

/// A reader of `M` messages on one topic.
pub struct ZenohSubscription<M> {
    subscriber: Subscriber<FifoChannelHandler<Sample>>,
    _entity: Entity,
    message: PhantomData<fn() -> M>,
}

impl<M: DeserializeOwned> ZenohSubscription<M> {
    /// A reader of `topic` on `owner`'s node (`qos` instead of the topic's own).
    pub fn new(
        owner: &EntityOwner,
        topic: &ros2_client::zenoh::Topic,
        qos: Option<QosProfile>,
    ) -> CreateResult<Self> {
        let endpoint = Endpoint::topic(topic)?;
        let subscriber = owner
            .session()
            .declare_subscriber(owner.data_key(&endpoint, true))
            .wait()?;
        let qos = qos.unwrap_or_else(|| topic.qos().clone());
        let entity = owner.declare(EntityKind::Subscription, &endpoint, &qos)?;
        Ok(ZenohSubscription {
            subscriber,
            _entity: entity,
            message: PhantomData,
        })
    }

    /// The message and who sent it; a sample that is not one is an error, not the end.
    fn decode(sample: &Sample) -> ReadResult<(M, MessageInfo)> {
        let message =
            from_cdr(&sample.payload().to_bytes()).map_err(|e| ReadError::Deserialization {
                reason: e.to_string(),
            })?;
        let info = match sample.attachment() {
            Some(bytes) => {
                let a = Attachment::from_zbytes(bytes).ok_or(ReadError::Malformed)?;
                MessageInfo::new(
                    None,
                    Some(ROSTime::from_nanos(a.source_timestamp)),
                    a.sequence_number,
                    Gid::from(a.source_gid),
                    None,
                )
            }
            None => MessageInfo::new(None, None, 0, Gid::default(), None),
        };
        Ok((message, info))
    }

    /// A message already delivered, if any.
    pub fn try_take(&self) -> ReadResult<Option<(M, MessageInfo)>> {
        match self.subscriber.try_recv() {
            Ok(Some(sample)) => Self::decode(&sample).map(Some),
            Ok(None) => Ok(None),
            Err(_) => Err(ReadError::Closed),
        }
    }

    /// The messages as they arrive.
    pub fn async_stream(&self) -> impl FusedStream<Item = ReadResult<(M, MessageInfo)>> + '_ {
        stream::unfold(self, |reader| async move {
            let item = match reader.subscriber.recv_async().await {
                Ok(sample) => Self::decode(&sample),
                Err(_) => Err(ReadError::Closed),
            };
            Some((item, reader))
        })
        .fuse()
    }
}
