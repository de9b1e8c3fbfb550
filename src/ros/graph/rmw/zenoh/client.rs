//! A service's client over Zenoh that asks under its type's real hash and names it in its
//! liveliness token, as rmw_zenoh's clients do (entity.rs says why not ros2-client's).
use std::marker::PhantomData;
use std::sync::atomic::AtomicI64;

use ros2_client::{CreateResult, EntityKind, Name, QosProfile, ServiceError, ServiceTypeName};
use serde::de::DeserializeOwned;
use serde::Serialize;
use zenoh::query::{ConsolidationMode, QueryTarget};

use super::entity::{Attachment, Endpoint, Entity, EntityOwner};
use crate::ros::graph::cdr::{from_cdr, to_cdr};

/// A client of one service taking `Req` and answering `Resp`.
pub struct ZenohClient<Req, Resp> {
    session: zenoh::Session,
    key: String,
    sequence: AtomicI64,
    entity: Entity,
    types: PhantomData<fn(Req) -> Resp>,
}

impl<Req: Serialize, Resp: DeserializeOwned> ZenohClient<Req, Resp> {
    /// A client of `name` on `owner`'s node.
    pub fn new(
        owner: &EntityOwner,
        name: &Name,
        type_name: &ServiceTypeName,
    ) -> CreateResult<Self> {
        let endpoint = Endpoint::service(owner, name, type_name)?;
        let entity = owner.declare(EntityKind::ServiceClient, &endpoint, &QosProfile::default())?;
        Ok(ZenohClient {
            session: owner.session().clone(),
            key: owner.data_key(&endpoint, false),
            sequence: AtomicI64::new(0),
            entity,
            types: PhantomData,
        })
    }

    /// Sends `request` and waits for the first answer (within the session's query timeout);
    /// a call no server answers fails at once.
    pub async fn async_call(&self, request: Req) -> Result<Resp, ServiceError> {
        let payload = to_cdr(&request).map_err(|e| ServiceError::Cdr {
            reason: e.to_string(),
        })?;
        let attachment = Attachment::next(&self.sequence, self.entity.gid);
        let replies = self
            .session
            .get(&self.key)
            .payload(payload)
            .attachment(attachment.to_zbytes())
            .target(QueryTarget::AllComplete)
            .consolidation(ConsolidationMode::None)
            .await?;
        while let Ok(reply) = replies.recv_async().await {
            if let Ok(sample) = reply.result() {
                return from_cdr(&sample.payload().to_bytes()).map_err(|e| ServiceError::Cdr {
                    reason: e.to_string(),
                });
            }
        }
        Err(ServiceError::NoReply)
    }
}
