//! The REP-2011 type hashes (`RIHS01_…`) of the interfaces the project's nodes publish and
//! serve. rmw_zenoh puts a type's hash in every key expression and liveliness token, and an
//! rmw_zenoh node receives only from the hash it was built with; ros2-client 0.12 knows the
//! hashes of a few ROS interfaces only, and names every other type with an all-zero one.
//!
//! The hashes are rosidl's (`rosidl_generator_type_description`), as the interface packages
//! install them in `share/<package>/<msg|srv>/<Name>.json`: those of `lander_msgs` from
//! `msgs/`, the others from ROS 2 Kilted's wheels. `tests/zenoh.rs` checks every row against
//! those files, so a changed `.msg` fails there until its row is updated.

use ros2_client::ServiceTypeName;

/// (ROS type name, its hash): every interface a node of the project publishes or serves.
pub const TYPE_HASHES: &[(&str, &str)] = &[
    (
        "lander_msgs/msg/LanderState",
        "RIHS01_3ec2189b6ea2a952c8ee6afe183fc303a2b9965eec8f8c0d03faa5727ae2d167",
    ),
    (
        "lander_msgs/msg/LanderStates",
        "RIHS01_13caeba6704aa038f618c3411b3aa34188438e7bd7362a913a403147a2c83b63",
    ),
    (
        "lander_msgs/msg/LearnerStats",
        "RIHS01_75d879ce2b4deb8920435c96a2a0573e6f83ab8ac77ec51d4c101217de4b3955",
    ),
    (
        "lander_msgs/msg/SimStatus",
        "RIHS01_5d0284967bd49a99f3a25f6147ff2111126a8b1ecab8c7759f166f969d7f1621",
    ),
    (
        "lander_msgs/msg/ThrustCommand",
        "RIHS01_1d2dd2f2cd6c51b2de506daef370afb7b7c070abc57cd26260ac94781530846a",
    ),
    (
        "lander_msgs/msg/ThrustCommands",
        "RIHS01_4767512663f6821c741ed5c58d8ee8e9e913f2bdc3e3e6cc1f68d8b55e1dc2b8",
    ),
    (
        "lander_msgs/srv/Claim",
        "RIHS01_653a896e6dc097a2e18b5582b5299a72375dba87590597ee4f62b6b5d9bad582",
    ),
    (
        "lander_msgs/srv/Label",
        "RIHS01_7ca5e697ae39db3ccbb39cf9904fc0ed77771f8a1610dcbac8eeebb484be90a1",
    ),
    (
        "lander_msgs/srv/Render",
        "RIHS01_e157171547975356fbbbe9b598e47167e09f684115a492ae41f64d4ab57041da",
    ),
    (
        "lander_msgs/srv/Reset",
        "RIHS01_7d0cc29ae0d938aac0fe1c90ee457ca806c0d505fafe2f16177e971b6949f82b",
    ),
    (
        "rosgraph_msgs/msg/Clock",
        "RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564",
    ),
    (
        "sensor_msgs/msg/CompressedImage",
        "RIHS01_15640771531571185e2efc8a100baf923961a4d15d5569652e6cb6691e8e371a",
    ),
    (
        "visualization_msgs/msg/MarkerArray",
        "RIHS01_86cb8800b6fb05b5eff1abd7a56f62a5641d3ae9a1c29e78e67e704f1d067dcf",
    ),
    (
        "rcl_interfaces/srv/DescribeParameters",
        "RIHS01_845b484d71eb0673dae682f2e3ba3c4851a65a3dcfb97bddd82c5b57e91e4cff",
    ),
    (
        "rcl_interfaces/srv/GetParameterTypes",
        "RIHS01_da199c878688b3e530bdfe3ca8f74cb9fa0c303101e980a9e8f260e25e1c80ca",
    ),
    (
        "rcl_interfaces/srv/GetParameters",
        "RIHS01_bf9803d5c74cf989a5de3e0c2e99444599a627c7ff75f97b8c05b01003675cbc",
    ),
    (
        "rcl_interfaces/srv/ListParameters",
        "RIHS01_3e6062bfbb27bfb8730d4cef2558221f51a11646d78e7bb30a1e83afac3aad9d",
    ),
    (
        "rcl_interfaces/srv/SetParameters",
        "RIHS01_56eed9a67e169f9cb6c1f987bc88f868c14a8fc9f743a263bc734c154015d7e0",
    ),
    (
        "rcl_interfaces/srv/SetParametersAtomically",
        "RIHS01_0e192ef259c07fc3c07a13191d27002222e65e00ccec653ca05e856f79285fcd",
    ),
];

/// The interface has no row in [`TYPE_HASHES`].
#[derive(Debug, thiserror::Error)]
#[error("no type hash for {0}: add its row to src/ros/graph/rmw/zenoh/type_hash.rs from share/<package>/<msg|srv>/<Name>.json")]
pub struct UnknownType(pub String);

/// The hash of a type by its DDS name, `package::msg::dds_::Name_` (or `srv`).
pub fn type_hash(dds_type: &str) -> Result<&'static str, UnknownType> {
    let ros_name = match dds_type.split("::").collect::<Vec<_>>()[..] {
        [package, kind, "dds_", name] => format!("{package}/{kind}/{}", name.trim_end_matches('_')),
        _ => dds_type.to_owned(),
    };
    TYPE_HASHES
        .iter()
        .find(|(known, _)| *known == ros_name)
        .map(|(_, hash)| *hash)
        .ok_or(UnknownType(ros_name))
}

/// A service type's DDS name, as rmw_zenoh's keys carry it: `package::srv::dds_::Name_`.
pub fn dds_service_type(service: &ServiceTypeName) -> String {
    format!(
        "{}::srv::dds_::{}_",
        service.package_name(),
        service.type_name()
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros::graph::msgs;

    #[test]
    fn every_interface_the_nodes_name_has_a_hash() {
        let messages = [
            msgs::LanderState::type_name(),
            msgs::LanderStates::type_name(),
            msgs::LearnerStats::type_name(),
            msgs::SimStatus::type_name(),
            msgs::ThrustCommand::type_name(),
            msgs::ThrustCommands::type_name(),
            msgs::Clock::type_name(),
            msgs::CompressedImage::type_name(),
            msgs::MarkerArray::type_name(),
        ];
        for m in messages {
            assert!(type_hash(&m.dds_msg_type()).is_ok(), "{m:?}");
        }
        for s in [
            msgs::reset_service_type(),
            msgs::claim_service_type(),
            msgs::render_service_type(),
            msgs::label_service_type(),
        ] {
            assert!(type_hash(&dds_service_type(&s)).is_ok(), "{s:?}");
        }
    }

    #[test]
    fn an_unknown_type_is_named_in_the_error() {
        assert_eq!(
            type_hash("lander_msgs::srv::dds_::Reset_").unwrap(),
            "RIHS01_7d0cc29ae0d938aac0fe1c90ee457ca806c0d505fafe2f16177e971b6949f82b"
        );
        let error = type_hash("lander_msgs::msg::dds_::Nope_").unwrap_err();
        assert!(
            error.to_string().contains("lander_msgs/msg/Nope"),
            "{error}"
        );
    }

    #[test]
    fn every_hash_is_well_formed() {
        for (name, hash) in TYPE_HASHES {
            let hex = hash.strip_prefix("RIHS01_").unwrap_or_default();
            assert!(
                hex.len() == 64 && hex.bytes().all(|b| b.is_ascii_hexdigit()),
                "{name}"
            );
        }
    }
}
