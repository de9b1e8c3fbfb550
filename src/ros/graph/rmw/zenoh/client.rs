//! A service's client over Zenoh that asks under its type's real hash and names it in its
//! liveliness token, as rmw_zenoh's clients do (entity.rs says why not ros2-client's).
use std::marker::PhantomData;
use std::sync::atomic::AtomicI64;

use ros2_client::{
    CreateError, CreateResult, EntityKind, Name, QosProfile, ServiceError, ServiceTypeName,
};
use serde::de::DeserializeOwned;
use serde::Serialize;
use zenoh::query::{ConsolidationMode, QueryTarget};

use super::entity::{data_key, resolve, Attachment, Entity, EntityOwner};
use super::type_hash::{dds_service_type, type_hash};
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
        let service = resolve(name, owner.node_name());
        let dds_type = dds_service_type(type_name);
        let hash = type_hash(&dds_type).map_err(|e| CreateError::BadParameter {
            reason: e.to_string(),
        })?;
        let entity = owner.declare(
            EntityKind::ServiceClient,
            &service,
            &dds_type,
            hash,
            &QosProfile::default(),
        )?;
        Ok(ZenohClient {
            session: owner.session().clone(),
            key: data_key(owner.domain(), &service, &dds_type, hash),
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
