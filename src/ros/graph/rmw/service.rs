//! A service's client and server on either middleware.
use futures::future::Either;
use futures::stream::{self, FusedStream, StreamExt};
use ros2_client::dds::ServiceMapping;
use ros2_client::{Message, ReadError, RmwRequestId, ServiceError, WriteError};

use super::zenoh::client::ZenohClient;
use super::zenoh::server::ZenohServer;

/// Why a call or an answer did not go through, with the middleware's own error as its cause.
#[derive(Debug, thiserror::Error)]
pub enum ServiceFailure {
    #[error("the request or its answer was lost")]
    DdsCall(#[source] ros2_client::service::CallServiceError<()>),
    #[error("the request could not be read")]
    DdsRead(#[source] ReadError),
    #[error("the answer could not be sent")]
    DdsWrite(#[source] WriteError<()>),
    #[error("the Zenoh query failed")]
    Zenoh(#[source] ServiceError),
}

/// The mapping of requests onto DDS topics rclpy and rclcpp use.
pub const DDS_MAPPING: ServiceMapping = ServiceMapping::Enhanced;

/// A client of one service.
// Few and long-lived (one per endpoint): their size does not matter, a box would only add a hop.
#[allow(clippy::large_enum_variant)]
pub enum Client<Req: Message, Resp: Message> {
    Dds(ros2_client::dds::Client<Req, Resp>),
    Zenoh(ZenohClient<Req, Resp>),
}

impl<Req: Message + 'static, Resp: Message + 'static> Client<Req, Resp> {
    /// Sends `request` and waits for its answer (for ever: callers bound the wait). Over
    /// Zenoh a call no server answers fails at once.
    pub async fn async_call_service(&self, request: Req) -> Result<Resp, ServiceFailure> {
        match self {
            Client::Dds(c) => c
                .async_call_service(request)
                .await
                .map_err(ServiceFailure::DdsCall),
            Client::Zenoh(c) => c.async_call(request).await.map_err(ServiceFailure::Zenoh),
        }
    }
}

/// The server of one service.
// Few and long-lived (one per endpoint): their size does not matter, a box would only add a hop.
#[allow(clippy::large_enum_variant)]
pub enum Server<Req: Message, Resp: Message> {
    Dds(ros2_client::dds::Server<Req, Resp>),
    Zenoh(ZenohServer<Req, Resp>),
}

impl<Req: Message + 'static, Resp: Message + 'static> Server<Req, Resp> {
    /// A request already delivered, if any.
    pub fn receive_request(&self) -> Result<Option<(RmwRequestId, Req)>, ServiceFailure> {
        match self {
            Server::Dds(s) => s.receive_request().map_err(ServiceFailure::DdsRead),
            Server::Zenoh(s) => s.try_receive_request().map_err(ServiceFailure::Zenoh),
        }
    }

    /// The next request.
    pub async fn async_receive_request(&self) -> Result<(RmwRequestId, Req), ServiceFailure> {
        match self {
            Server::Dds(s) => s
                .async_receive_request()
                .await
                .map_err(ServiceFailure::DdsRead),
            Server::Zenoh(s) => s
                .async_receive_request()
                .await
                .map_err(ServiceFailure::Zenoh),
        }
    }

    /// The requests as they arrive.
    pub fn receive_request_stream(
        &self,
    ) -> impl FusedStream<Item = Result<(RmwRequestId, Req), ServiceFailure>> + '_ {
        match self {
            Server::Dds(s) => Either::Left(
                s.receive_request_stream()
                    .map(|r| r.map_err(ServiceFailure::DdsRead)),
            ),
            Server::Zenoh(_) => Either::Right(
                stream::unfold(self, |server| async move {
                    Some((server.async_receive_request().await, server))
                })
                .fuse(),
            ),
        }
    }

    /// Answers the request `id`.
    pub fn send_response(&self, id: RmwRequestId, response: Resp) -> Result<(), ServiceFailure> {
        match self {
            Server::Dds(s) => s
                .send_response(id, response)
                .map_err(ServiceFailure::DdsWrite),
            Server::Zenoh(s) => s.send_response(id, response).map_err(ServiceFailure::Zenoh),
        }
    }
}
