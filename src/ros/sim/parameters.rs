//! ROS 2 parameter services (`ros2 param list/get/set/describe`) for a node that runs no
//! ros2-client spinner. The spinner would serve these, but it also subscribes `/clock` as
//! `builtin_interfaces/msg/Time`, which clashes with the `rosgraph_msgs/msg/Clock` the sim
//! node publishes there. Values live in the node (over DDS ros2-client's `Node` parameter
//! API, over Zenoh the node's own store; either runs the node's validator and publishes
//! `/parameter_events`). What each parameter accepts is a [`ParamSpec`]: the same table
//! declares, checks and describes it.
use ros2_client::parameters::{raw, NumericRange, ParameterDescriptor};
use ros2_client::rcl_interfaces::*;
use ros2_client::{Message, NodeOptions, Parameter, ParameterValue, ServiceTypeName};

use crate::ros::graph::qos::default_qos;
use crate::ros::graph::rmw::node::Node;
use crate::ros::graph::rmw::service::Server;
use crate::ros::graph::setup::{endpoint, name, SetupError};
use crate::spec::FloatSpec;

/// What a parameter accepts.
#[derive(Clone, Copy, Debug)]
pub enum ParamKind {
    Bool,
    Float(FloatSpec),
    /// An integer in `min..=max`.
    Integer {
        min: i64,
        max: i64,
    },
    /// One of the names this gives.
    Choice(fn() -> Vec<&'static str>),
}

/// One parameter of a node.
#[derive(Clone, Copy, Debug)]
pub struct ParamSpec {
    pub name: &'static str,
    pub description: &'static str,
    pub kind: ParamKind,
}

impl ParamSpec {
    pub fn check(&self, value: &ParameterValue) -> Result<(), String> {
        let n = self.name;
        match (self.kind, value) {
            (ParamKind::Bool, ParameterValue::Boolean(_)) => Ok(()),
            (ParamKind::Float(spec), ParameterValue::Double(x)) => {
                spec.check(*x).map(|_| ()).map_err(|e| e.to_string())
            }
            (ParamKind::Integer { min, max }, ParameterValue::Integer(i)) => {
                if (min..=max).contains(i) {
                    Ok(())
                } else {
                    Err(format!("{n} must be in {min}..={max}, got {i}"))
                }
            }
            (ParamKind::Choice(names), ParameterValue::String(s)) => {
                let names = names();
                if names.contains(&s.as_str()) {
                    Ok(())
                } else {
                    Err(format!(
                        "{n} must be one of {}, got {s:?}",
                        names.join(", ")
                    ))
                }
            }
            _ => Err(format!("{n} cannot be set to {value:?}")),
        }
    }

    /// What `ros2 param describe` shows: the description, the range, and in words what a
    /// range cannot say (open ends, the names of a choice).
    fn descriptor(&self, value: &ParameterValue) -> ParameterDescriptor {
        let (range, constraints) = match self.kind {
            ParamKind::Bool => (NumericRange::NotSpecified, String::new()),
            ParamKind::Float(spec) => {
                let (from_value, to_value) = spec.range.closure();
                let range = NumericRange::FloatingPointRange {
                    from_value,
                    to_value,
                    step: 0.0,
                };
                (range, spec.requirement())
            }
            ParamKind::Integer { min, max } => (
                NumericRange::IntegerRange {
                    from_value: min,
                    to_value: max,
                    step: 1,
                },
                String::new(),
            ),
            ParamKind::Choice(names) => (
                NumericRange::NotSpecified,
                format!("one of {}", names().join(", ")),
            ),
        };
        ParameterDescriptor {
            description: self.description.to_string(),
            additional_constraints: constraints,
            range,
            ..ParameterDescriptor::from_value(self.name, value)
        }
    }
}

/// Holds `value` of parameter `name` to its spec in `specs`.
fn check(specs: &[ParamSpec], name: &str, value: &ParameterValue) -> Result<(), String> {
    match specs.iter().find(|s| s.name == name) {
        Some(spec) => spec.check(value),
        // Declared by ros2-client itself (and by the Zenoh node's store, as it does).
        None if name == "use_sim_time" => match value {
            ParameterValue::Boolean(_) => Ok(()),
            _ => Err("use_sim_time must be a boolean".into()),
        },
        None => Err(format!("{name} is not a parameter of this node")),
    }
}

/// Every parameter of `specs` with the value `initial` gives it.
fn initial_values(
    specs: &[ParamSpec],
    initial: impl Fn(&ParamSpec) -> ParameterValue,
) -> Vec<Parameter> {
    specs
        .iter()
        .map(|spec| Parameter {
            name: spec.name.into(),
            value: initial(spec),
        })
        .collect()
}

/// Node options declaring every parameter of `specs` with the value `initial` gives it, and
/// a validator that holds each to its spec (over DDS; over Zenoh [`ParameterServices::new`]
/// declares them).
pub fn declare(
    specs: &'static [ParamSpec],
    initial: impl Fn(&ParamSpec) -> ParameterValue,
) -> NodeOptions {
    initial_values(specs, initial)
        .into_iter()
        .fold(NodeOptions::new(), |o, p| {
            o.declare_parameter(&p.name, p.value)
        })
        .parameter_validator(Box::new(move |name, value| check(specs, name, value)))
}

/// The six services of `rcl_interfaces`, served here with the specs' ranges and
/// descriptions, over either middleware.
pub struct ParameterServices {
    specs: &'static [ParamSpec],
    servers: Servers,
}

struct Servers {
    get: Server<GetParametersRequest, GetParametersResponse>,
    get_types: Server<GetParameterTypesRequest, GetParameterTypesResponse>,
    set: Server<SetParametersRequest, SetParametersResponse>,
    set_atomically: Server<SetParametersRequest, SetParametersAtomicallyResponse>,
    list: Server<ListParametersRequest, ListParametersResponse>,
    describe: Server<DescribeParametersRequest, DescribeParametersResponse>,
}

fn server<Req, Resp>(node: &mut Node, base: &str, ty: &str) -> Result<Server<Req, Resp>, SetupError>
where
    Req: Message + Clone + 'static,
    Resp: Message + 'static,
{
    let service = format!("{}/{base}", node.fully_qualified_name());
    endpoint(
        || format!("the parameter service {service}"),
        node.create_server(
            &name(&service)?,
            &ServiceTypeName::new("rcl_interfaces", ty),
            default_qos(),
            default_qos(),
        ),
    )
}

/// Answers every pending request of one server.
fn answer<Req, Resp>(server: &Server<Req, Resp>, mut respond: impl FnMut(Req) -> Resp)
where
    Req: Message + Clone + 'static,
    Resp: Message + 'static,
{
    while let Ok(Some((id, request))) = server.receive_request() {
        // A client that vanished before its answer is not the node's problem.
        let _ = server.send_response(id, respond(request));
    }
}

impl ParameterServices {
    /// The services of `node`, whose options were [`declare`]`(specs, initial)`; over Zenoh
    /// the node keeps the same values from here on.
    pub fn new(
        node: &mut Node,
        specs: &'static [ParamSpec],
        initial: impl Fn(&ParamSpec) -> ParameterValue,
    ) -> Result<Self, SetupError> {
        let node_name = node.fully_qualified_name();
        endpoint(
            || format!("the parameters of {node_name}"),
            node.keep_parameters(
                initial_values(specs, initial),
                Box::new(move |name, value| check(specs, name, value)),
            ),
        )?;
        let servers = Servers {
            get: server(node, "get_parameters", "GetParameters")?,
            get_types: server(node, "get_parameter_types", "GetParameterTypes")?,
            set: server(node, "set_parameters", "SetParameters")?,
            set_atomically: server(node, "set_parameters_atomically", "SetParametersAtomically")?,
            list: server(node, "list_parameters", "ListParameters")?,
            describe: server(node, "describe_parameters", "DescribeParameters")?,
        };
        Ok(ParameterServices { specs, servers })
    }

    /// Serves what has arrived; cheap when nothing has. Returns the names of the parameters
    /// set.
    pub fn serve(&self, node: &Node) -> Vec<String> {
        let Servers {
            get,
            get_types,
            set,
            set_atomically,
            list,
            describe,
        } = &self.servers;
        let set_names = std::cell::RefCell::new(Vec::new());
        let value = |name: &str| node.get_parameter(name).unwrap_or(ParameterValue::NotSet);
        answer(get, |r| GetParametersResponse {
            values: r.names.iter().map(|n| value(n).into()).collect(),
        });
        answer(get_types, |r| GetParameterTypesResponse {
            values: r
                .names
                .iter()
                .map(|n| ParameterValue::to_parameter_type_raw(&value(n)))
                .collect(),
        });
        let set_one = |p: raw::Parameter| {
            let Parameter { name, value } = Parameter::from(p);
            let result = node.set_parameter(&name, value);
            if result.is_ok() {
                set_names.borrow_mut().push(name);
            }
            result
        };
        answer(set, |r| SetParametersResponse {
            results: r.parameter.into_iter().map(|p| set_one(p).into()).collect(),
        });
        answer(set_atomically, |r| {
            // All or nothing: refuse the lot if any one is refused, before setting any.
            let params: Vec<Parameter> = r.parameter.into_iter().map(Parameter::from).collect();
            let unknown = params.iter().find(|p| !node.has_parameter(&p.name));
            let result = match unknown {
                Some(p) => Err(format!("parameter {} is not declared", p.name)),
                None => params.into_iter().try_for_each(|p| {
                    node.set_parameter(&p.name, p.value)?;
                    set_names.borrow_mut().push(p.name);
                    Ok(())
                }),
            };
            SetParametersAtomicallyResponse {
                result: result.into(),
            }
        });
        answer(list, |r| {
            let names: Vec<String> = node
                .list_parameters()
                .into_iter()
                .filter(|n| r.prefixes.is_empty() || r.prefixes.iter().any(|p| p == n))
                .collect();
            ListParametersResponse {
                result: ListParametersResult {
                    names,
                    prefixes: vec![],
                },
            }
        });
        answer(describe, |r| DescribeParametersResponse {
            values: r
                .names
                .iter()
                .map(|n| {
                    let v = value(n);
                    match self.specs.iter().find(|s| s.name == n) {
                        Some(spec) => spec.descriptor(&v),
                        None => ParameterDescriptor::from_value(n, &v),
                    }
                    .into()
                })
                .collect(),
        });
        set_names.into_inner()
    }
}
