//! ROS 2 parameter services (`ros2 param list/get/set/describe`) for a node that runs no
//! ros2-client spinner. The spinner would serve these, but it also subscribes `/clock` as
//! `builtin_interfaces/msg/Time`, which clashes with the `rosgraph_msgs/msg/Clock` the sim
//! node publishes there. Values live in the node (ros2-client's `Node` parameter API, which
//! runs the node's validator and publishes `/parameter_events`).
use ros2_client::parameters::{raw, ParameterDescriptor};
use ros2_client::rcl_interfaces::*;
use ros2_client::service::Server;
use ros2_client::{
    Message, Name, Node, Parameter, ParameterValue, ServiceMapping, ServiceTypeName,
};

use super::qos::default_qos;

pub struct ParameterServices {
    get: Server<GetParametersRequest, GetParametersResponse>,
    get_types: Server<GetParameterTypesRequest, GetParameterTypesResponse>,
    set: Server<SetParametersRequest, SetParametersResponse>,
    set_atomically: Server<SetParametersRequest, SetParametersAtomicallyResponse>,
    list: Server<ListParametersRequest, ListParametersResponse>,
    describe: Server<DescribeParametersRequest, DescribeParametersResponse>,
}

fn server<Req, Resp>(
    node: &mut Node,
    name: &str,
    ty: &str,
) -> Result<Server<Req, Resp>, ros2_client::CreateError>
where
    Req: Message + Clone + 'static,
    Resp: Message + 'static,
{
    let fqn = node.fully_qualified_name();
    node.create_server(
        ServiceMapping::Enhanced,
        &Name::new(&fqn, name).expect("parameter service names are valid"),
        &ServiceTypeName::new("rcl_interfaces", ty),
        default_qos(),
        default_qos(),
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
    pub fn new(node: &mut Node) -> Result<Self, ros2_client::CreateError> {
        Ok(ParameterServices {
            get: server(node, "get_parameters", "GetParameters")?,
            get_types: server(node, "get_parameter_types", "GetParameterTypes")?,
            set: server(node, "set_parameters", "SetParameters")?,
            set_atomically: server(node, "set_parameters_atomically", "SetParametersAtomically")?,
            list: server(node, "list_parameters", "ListParameters")?,
            describe: server(node, "describe_parameters", "DescribeParameters")?,
        })
    }

    /// Serves what has arrived; cheap when nothing has.
    pub fn serve(&self, node: &Node) {
        let value = |name: &str| node.get_parameter(name).unwrap_or(ParameterValue::NotSet);
        answer(&self.get, |r| GetParametersResponse {
            values: r.names.iter().map(|n| value(n).into()).collect(),
        });
        answer(&self.get_types, |r| GetParameterTypesResponse {
            values: r
                .names
                .iter()
                .map(|n| ParameterValue::to_parameter_type_raw(&value(n)))
                .collect(),
        });
        let set_one = |p: raw::Parameter| {
            let Parameter { name, value } = Parameter::from(p);
            node.set_parameter(&name, value)
        };
        answer(&self.set, |r| SetParametersResponse {
            results: r.parameter.into_iter().map(|p| set_one(p).into()).collect(),
        });
        answer(&self.set_atomically, |r| {
            // All or nothing: refuse the lot if any one is refused, before setting any.
            let params: Vec<Parameter> = r.parameter.into_iter().map(Parameter::from).collect();
            let unknown = params.iter().find(|p| !node.has_parameter(&p.name));
            let result = match unknown {
                Some(p) => Err(format!("parameter {} is not declared", p.name)),
                None => params
                    .into_iter()
                    .try_for_each(|p| node.set_parameter(&p.name, p.value)),
            };
            SetParametersAtomicallyResponse {
                result: result.into(),
            }
        });
        answer(&self.list, |r| {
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
        answer(&self.describe, |r| DescribeParametersResponse {
            values: r
                .names
                .iter()
                .map(|n| ParameterDescriptor::from_value(n, &value(n)).into())
                .collect(),
        });
    }
}
