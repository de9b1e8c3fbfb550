//! A topic's writer and reader on either middleware.
use futures::future::Either;
use futures::stream::FusedStream;
use ros2_client::{MessageInfo, ReadResult, WriteResult};
use serde::de::DeserializeOwned;
use serde::Serialize;

use super::zenoh::publisher::ZenohPublisher;
use super::zenoh::subscription::ZenohSubscription;

/// A writer of `M` messages.
// Few and long-lived (one per endpoint): their size does not matter, a box would only add a hop.
#[allow(clippy::large_enum_variant)]
pub enum Publisher<M: Serialize> {
    Dds(ros2_client::dds::Publisher<M>),
    Zenoh(ZenohPublisher<M>),
}

impl<M: Serialize> Publisher<M> {
    pub fn publish(&self, message: M) -> WriteResult<(), M> {
        match self {
            Publisher::Dds(p) => p.publish(message),
            Publisher::Zenoh(p) => p.publish(message),
        }
    }
}

/// A reader of `M` messages.
// Few and long-lived (one per endpoint): their size does not matter, a box would only add a hop.
#[allow(clippy::large_enum_variant)]
pub enum Subscription<M> {
    Dds(ros2_client::dds::Subscription<M>),
    Zenoh(ZenohSubscription<M>),
}

impl<M: DeserializeOwned + 'static> Subscription<M> {
    /// A message already delivered, if any.
    pub fn take(&self) -> ReadResult<Option<(M, MessageInfo)>> {
        match self {
            Subscription::Dds(s) => s.take(),
            Subscription::Zenoh(s) => s.try_take(),
        }
    }

    /// The messages as they arrive.
    pub fn async_stream(&self) -> impl FusedStream<Item = ReadResult<(M, MessageInfo)>> + '_ {
        match self {
            Subscription::Dds(s) => Either::Left(s.async_stream()),
            Subscription::Zenoh(s) => Either::Right(s.async_stream()),
        }
    }
}
