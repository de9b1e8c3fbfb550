//! A node's parameter values over Zenoh, kept as ros2-client's DDS node keeps them: each set
//! checked, then announced on `/parameter_events`. ros2-client's Zenoh backend has a store
//! too, but only inside a parameter server whose queryables answer the six parameter
//! services' keys themselves, with plain descriptions (no ranges, no texts); the node's own
//! services answer those keys instead (`ros/sim/parameters.rs`).
use std::collections::BTreeMap;
use std::sync::Mutex;

use ros2_client::builtin_interfaces::Time;
use ros2_client::parameters::raw;
use ros2_client::{CreateResult, MessageTypeName, Name, Parameter, ParameterValue, QosProfile};

/// Whether a parameter may take a value (`Err` says why not).
pub type Check = dyn Fn(&str, &ParameterValue) -> Result<(), String> + Send + Sync;

/// The declared parameters of one node, their rule and their events' publisher.
pub struct ZenohParameters {
    node: String,
    values: Mutex<BTreeMap<String, ParameterValue>>,
    check: Box<Check>,
    events: ros2_client::zenoh::Publisher<raw::ParameterEvent>,
}

impl ZenohParameters {
    /// `values` declared on `node` (with `use_sim_time` false, as ros2-client declares it on
    /// every node), each later set held to `check`.
    pub fn new(
        node: &ros2_client::zenoh::Node,
        values: Vec<Parameter>,
        check: Box<Check>,
    ) -> CreateResult<Self> {
        let name = Name::new("/", "parameter_events").map_err(|e| {
            ros2_client::CreateError::BadParameter {
                reason: e.to_string(),
            }
        })?;
        let topic = node.create_topic(
            &name,
            MessageTypeName::new("rcl_interfaces", "ParameterEvent"),
            &QosProfile::default(),
        );
        let mut all: BTreeMap<String, ParameterValue> = values
            .into_iter()
            .map(|Parameter { name, value }| (name, value))
            .collect();
        all.entry("use_sim_time".into())
            .or_insert(ParameterValue::Boolean(false));
        Ok(ZenohParameters {
            node: node.fully_qualified_name(),
            values: Mutex::new(all),
            check,
            events: node.create_publisher(&topic, None)?,
        })
    }

    pub fn get(&self, name: &str) -> Option<ParameterValue> {
        self.values.lock().expect("parameters").get(name).cloned()
    }

    pub fn names(&self) -> Vec<String> {
        self.values
            .lock()
            .expect("parameters")
            .keys()
            .cloned()
            .collect()
    }

    /// Sets a declared parameter the check accepts, and announces the change.
    pub fn set(&self, name: &str, value: ParameterValue) -> Result<(), String> {
        let mut values = self.values.lock().expect("parameters");
        let Some(slot) = values.get_mut(name) else {
            return Err(format!("parameter {name} is not declared"));
        };
        (self.check)(name, &value)?;
        *slot = value.clone();
        drop(values);
        let event = raw::ParameterEvent {
            stamp: Time::now(),
            node: self.node.clone(),
            new_parameters: vec![],
            changed_parameters: vec![Parameter {
                name: name.into(),
                value,
            }
            .into()],
            deleted_parameters: vec![],
        };
        // A lost event is a monitor's loss, not the set's: the value stands.
        let _ = self.events.publish(event);
        Ok(())
    }
}
