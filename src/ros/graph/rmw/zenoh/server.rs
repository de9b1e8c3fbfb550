//! A service's server over Zenoh whose liveliness token names its type's real hash
//! (entity.rs says why not ros2-client's). It answers queries under any hash: an
//! rmw_zenoh client asks under the real one, ros2-client's under its all-zero one.
use std::collections::HashMap;
use std::marker::PhantomData;
use std::sync::Mutex;

use ros2_client::{
    CreateResult, EntityKind, Gid, Name, QosProfile, RmwRequestId, ServiceError, ServiceTypeName,
};
use serde::de::DeserializeOwned;
use serde::Serialize;
use zenoh::handlers::FifoChannelHandler;
use zenoh::query::{Query, Queryable};
use zenoh::Wait;

use super::entity::{Attachment, Endpoint, Entity, EntityOwner};
use crate::ros::graph::cdr::{from_cdr, to_cdr};

/// The server of one service taking `Req` and answering `Resp`.
pub struct ZenohServer<Req, Resp> {
    queryable: Queryable<FifoChannelHandler<Query>>,
    /// The queries taken and not answered yet, by (client gid, sequence number).
    pending: Mutex<HashMap<([u8; 16], i64), Query>>,
    _entity: Entity,
    types: PhantomData<fn(Req) -> Resp>,
}

impl<Req: DeserializeOwned, Resp: Serialize> ZenohServer<Req, Resp> {
    /// The server of `name` on `owner`'s node.
    pub fn new(
        owner: &EntityOwner,
        name: &Name,
        type_name: &ServiceTypeName,
    ) -> CreateResult<Self> {
        let endpoint = Endpoint::service(owner, name, type_name)?;
        let queryable = owner
            .session()
            .declare_queryable(owner.data_key(&endpoint, true))
            .complete(true)
            .wait()?;
        let entity = owner.declare(EntityKind::ServiceServer, &endpoint, &QosProfile::default())?;
        Ok(ZenohServer {
            queryable,
            pending: Mutex::new(HashMap::new()),
            _entity: entity,
            types: PhantomData,
        })
    }

    /// Decodes `query` and keeps it until its answer.
    fn accept(&self, query: Query) -> Result<(RmwRequestId, Req), ServiceError> {
        let attachment = query
            .attachment()
            .and_then(Attachment::from_zbytes)
            .ok_or(ServiceError::Malformed)?;
        let payload = query.payload().ok_or(ServiceError::Malformed)?;
        let request = from_cdr(&payload.to_bytes()).map_err(|e| ServiceError::Cdr {
            reason: e.to_string(),
        })?;
        let id = RmwRequestId {
            writer_gid: Gid::from(attachment.source_gid),
            sequence_number: attachment.sequence_number,
        };
        self.pending
            .lock()
            .expect("pending queries")
            .insert((attachment.source_gid, attachment.sequence_number), query);
        Ok((id, request))
    }

    /// A request already delivered, if any.
    pub fn try_receive_request(&self) -> Result<Option<(RmwRequestId, Req)>, ServiceError> {
        match self.queryable.try_recv() {
            Ok(Some(query)) => self.accept(query).map(Some),
            Ok(None) | Err(_) => Ok(None),
        }
    }

    /// The next request.
    pub async fn async_receive_request(&self) -> Result<(RmwRequestId, Req), ServiceError> {
        let query = self
            .queryable
            .recv_async()
            .await
            .map_err(|_| ServiceError::NoReply)?;
        self.accept(query)
    }

    /// Answers the request `id`, on the key it was asked under, with its sequence number
    /// and its client's gid.
    pub fn send_response(&self, id: RmwRequestId, response: Resp) -> Result<(), ServiceError> {
        let client = id.writer_gid.to_bytes16();
        let query = self
            .pending
            .lock()
            .expect("pending queries")
            .remove(&(client, id.sequence_number))
            .ok_or(ServiceError::UnknownRequest)?;
        let payload = to_cdr(&response).map_err(|e| ServiceError::Cdr {
            reason: e.to_string(),
        })?;
        let attachment = Attachment::stamped(id.sequence_number, client);
        query
            .reply(query.key_expr().clone(), payload)
            .attachment(attachment.to_zbytes())
            .wait()?;
        Ok(())
    }
}
