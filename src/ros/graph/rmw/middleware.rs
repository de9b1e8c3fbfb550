//! Which middleware a process speaks, chosen as ROS 2 users choose it: `RMW_IMPLEMENTATION`.

/// The two wire protocols one binary speaks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Middleware {
    /// DDS (RustDDS), which Fast DDS and Cyclone DDS peers (rclpy, ros2 CLI) talk to.
    Dds,
    /// rmw_zenoh's protocol over a Zenoh session (ros2-client's Zenoh backend).
    Zenoh,
}

/// The RMW implementations this build can stand in for.
pub const KNOWN: [&str; 4] = [
    "rmw_fastrtps_cpp",
    "rmw_fastrtps_dynamic_cpp",
    "rmw_cyclonedds_cpp",
    "rmw_zenoh_cpp",
];

#[derive(Debug, thiserror::Error, PartialEq)]
#[error("RMW_IMPLEMENTATION={:?} is not one this build speaks: use one of {} (unset: DDS)", .0, KNOWN.join(", "))]
pub struct UnknownRmw(pub String);

impl std::fmt::Display for Middleware {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Middleware::Dds => "DDS",
            Middleware::Zenoh => "Zenoh",
        })
    }
}

impl Middleware {
    /// `RMW_IMPLEMENTATION`'s value: unset, empty or a DDS implementation is DDS,
    /// `rmw_zenoh_cpp` is Zenoh.
    pub fn parse(rmw_implementation: Option<&str>) -> Result<Self, UnknownRmw> {
        match rmw_implementation.map(str::trim) {
            None | Some("") => Ok(Middleware::Dds),
            Some("rmw_zenoh_cpp") => Ok(Middleware::Zenoh),
            Some(name) if KNOWN.contains(&name) => Ok(Middleware::Dds),
            Some(name) => Err(UnknownRmw(name.to_string())),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unset_and_the_dds_implementations_are_dds_and_zenoh_is_zenoh() {
        assert_eq!(Middleware::parse(None), Ok(Middleware::Dds));
        assert_eq!(Middleware::parse(Some(" ")), Ok(Middleware::Dds));
        assert_eq!(
            Middleware::parse(Some("rmw_cyclonedds_cpp")),
            Ok(Middleware::Dds)
        );
        assert_eq!(
            Middleware::parse(Some("rmw_zenoh_cpp")),
            Ok(Middleware::Zenoh)
        );
    }

    #[test]
    fn an_unknown_implementation_is_an_error_naming_the_known_ones() {
        let e = Middleware::parse(Some("rmw_connextdds")).unwrap_err();
        assert!(e.to_string().contains("rmw_connextdds"), "{e}");
        assert!(e.to_string().contains("rmw_zenoh_cpp"), "{e}");
    }
}
