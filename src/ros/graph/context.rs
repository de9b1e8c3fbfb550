//! A context that honours the ROS 2 environment, which ros2-client does not read itself:
//! `RMW_IMPLEMENTATION` (DDS or Zenoh, rmw/middleware.rs), `ROS_DOMAIN_ID`,
//! `ROS_AUTOMATIC_DISCOVERY_RANGE`, `ROS_LOCALHOST_ONLY`, the `ROS_SECURITY_*` variables with
//! the enclave (security.rs), and over Zenoh rmw_zenoh's `ZENOH_*` (rmw/zenoh/session.rs).
use std::net::{IpAddr, Ipv4Addr};
use std::path::PathBuf;

use rustdds::{DomainParticipantBuilder, DomainParticipantSecurityConfigFiles};

use super::rmw::context::Context;
use super::rmw::middleware::{Middleware, UnknownRmw};
use super::rmw::zenoh::session::{ZenohEnv, ZenohError};
use super::security::{Security, SecurityError};

#[derive(Debug, thiserror::Error)]
pub enum EnvError {
    #[error("ROS_DOMAIN_ID must be an integer in 0..=232, got {0:?}")]
    DomainId(String),
    #[error(
        "ROS_AUTOMATIC_DISCOVERY_RANGE must be SUBNET, LOCALHOST, OFF or SYSTEM_DEFAULT, got {0:?}"
    )]
    DiscoveryRange(String),
    #[error(transparent)]
    Security(#[from] SecurityError),
    #[error(transparent)]
    Rmw(#[from] UnknownRmw),
    #[error(transparent)]
    Zenoh(#[from] ZenohError),
}

/// Why the middleware did not start.
#[derive(Debug, thiserror::Error)]
pub enum StartError {
    #[error("cannot start a DDS participant on domain {domain}")]
    Participant {
        domain: u16,
        #[source]
        source: rustdds::dds::CreateError,
    },
    #[error("cannot start a secured DDS participant on domain {domain} with the enclave {enclave} (the files in {}): are they a keystore's, signed by its CA and valid today?", dir.display())]
    SecuredParticipant {
        domain: u16,
        enclave: String,
        dir: PathBuf,
        #[source]
        source: rustdds::dds::CreateError,
    },
    #[error("cannot start ROS 2 on the DDS participant")]
    Context(#[source] ros2_client::CreateError),
    #[error(transparent)]
    Zenoh(#[from] ZenohError),
}

/// How far discovery and data may reach.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DiscoveryRange {
    /// Every interface (ROS 2's default).
    Subnet,
    /// Loopback only: nothing leaves the host.
    Localhost,
    /// ROS 2's "no discovery"; RustDDS cannot confine a participant to its process, so this
    /// is loopback only as well.
    Off,
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RosEnv {
    pub middleware: Middleware,
    pub domain_id: u16,
    pub range: DiscoveryRange,
    pub security: Security,
    /// Read (and checked) whatever the middleware: a bad `ZENOH_*` is an error either way.
    pub zenoh: ZenohEnv,
}

impl RosEnv {
    /// Reads the environment the way rcl does, for a process given no `--enclave`.
    pub fn from_env() -> Result<Self, EnvError> {
        Self::from_env_in(None)
    }

    /// Reads the environment the way rcl does; `enclave` is the `--enclave` argument.
    pub fn from_env_in(enclave: Option<&str>) -> Result<Self, EnvError> {
        Self::parse(|k| std::env::var(k).ok(), enclave)
    }

    pub fn parse(
        var: impl Fn(&str) -> Option<String>,
        enclave: Option<&str>,
    ) -> Result<Self, EnvError> {
        let domain_id = match var("ROS_DOMAIN_ID").filter(|s| !s.trim().is_empty()) {
            None => 0,
            Some(s) => s
                .trim()
                .parse::<u16>()
                .ok()
                .filter(|d| *d <= 232)
                .ok_or(EnvError::DomainId(s))?,
        };
        let range = match var("ROS_AUTOMATIC_DISCOVERY_RANGE").filter(|s| !s.trim().is_empty()) {
            Some(s) => match s.trim().to_ascii_uppercase().as_str() {
                "SUBNET" => DiscoveryRange::Subnet,
                "LOCALHOST" => DiscoveryRange::Localhost,
                "OFF" => DiscoveryRange::Off,
                "SYSTEM_DEFAULT" => DiscoveryRange::Subnet,
                _ => return Err(EnvError::DiscoveryRange(s)),
            },
            // The deprecated switch, honoured when the new one is not set.
            None if var("ROS_LOCALHOST_ONLY").is_some_and(|s| s.trim() == "1") => {
                DiscoveryRange::Localhost
            }
            None => DiscoveryRange::Subnet,
        };
        let security = Security::parse(&var, enclave)?;
        let middleware = Middleware::parse(var("RMW_IMPLEMENTATION").as_deref())?;
        if middleware == Middleware::Zenoh && security != Security::Off {
            return Err(ZenohError::Secured.into());
        }
        Ok(RosEnv {
            middleware,
            domain_id,
            range,
            security,
            zenoh: ZenohEnv::parse(&var)?,
        })
    }

    /// The runtime a node of this middleware runs on: one thread for DDS; for Zenoh, whose
    /// blocking calls refuse a current-thread runtime, one worker thread beside the caller.
    pub fn runtime(&self) -> std::io::Result<tokio::runtime::Runtime> {
        match self.middleware {
            Middleware::Dds => tokio::runtime::Builder::new_current_thread(),
            Middleware::Zenoh => {
                let mut builder = tokio::runtime::Builder::new_multi_thread();
                builder.worker_threads(1);
                builder
            }
        }
        .enable_all()
        .build()
    }

    /// The middleware's context: a DDS participant (a Permissive fall-back warns on
    /// stderr, as rcl does), or a Zenoh session that has found its router.
    pub fn context(&self) -> Result<Context, StartError> {
        match self.middleware {
            Middleware::Dds => self.dds_context().map(Context::Dds),
            Middleware::Zenoh => Ok(Context::Zenoh(
                self.zenoh.context(self.domain_id)?,
                Default::default(),
            )),
        }
    }

    fn dds_context(&self) -> Result<ros2_client::dds::Context, StartError> {
        let mut builder = DomainParticipantBuilder::new(self.domain_id);
        if self.range != DiscoveryRange::Subnet {
            builder = builder.with_only_networks([IpAddr::V4(Ipv4Addr::LOCALHOST)]);
        }
        let domain = self.domain_id;
        if let Security::Unsecured { warning } = &self.security {
            eprintln!("warning: {warning}");
        }
        let participant = match &self.security {
            Security::Off | Security::Unsecured { .. } => builder
                .build()
                .map_err(|source| StartError::Participant { domain, source }),
            Security::Enclave { name, dir } => builder
                .builtin_security(
                    DomainParticipantSecurityConfigFiles::with_ros_default_names(
                        dir,
                        // sros2's keys are not encrypted.
                        String::new(),
                    ),
                )
                .build()
                .map_err(|source| StartError::SecuredParticipant {
                    domain,
                    enclave: name.clone(),
                    dir: dir.clone(),
                    source,
                }),
        }?;
        ros2_client::dds::Context::from_domain_participant(participant).map_err(StartError::Context)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env(pairs: &[(&str, &str)]) -> Result<RosEnv, EnvError> {
        RosEnv::parse(
            |k| {
                pairs
                    .iter()
                    .find(|(n, _)| *n == k)
                    .map(|(_, v)| v.to_string())
            },
            None,
        )
    }

    #[test]
    fn defaults_are_domain_0_on_the_subnet() {
        assert_eq!(
            env(&[]).unwrap(),
            RosEnv {
                middleware: Middleware::Dds,
                domain_id: 0,
                range: DiscoveryRange::Subnet,
                security: Security::Off,
                zenoh: ZenohEnv::parse(|_| None).unwrap(),
            }
        );
    }

    #[test]
    fn range_wins_over_localhost_only() {
        let e = env(&[
            ("ROS_AUTOMATIC_DISCOVERY_RANGE", "subnet"),
            ("ROS_LOCALHOST_ONLY", "1"),
        ]);
        assert_eq!(e.unwrap().range, DiscoveryRange::Subnet);
        let e = env(&[("ROS_LOCALHOST_ONLY", "1"), ("ROS_DOMAIN_ID", "42")]).unwrap();
        assert_eq!((e.domain_id, e.range), (42, DiscoveryRange::Localhost));
        let e = env(&[("ROS_AUTOMATIC_DISCOVERY_RANGE", "OFF")]).unwrap();
        assert_eq!(e.range, DiscoveryRange::Off);
    }

    #[test]
    fn bad_values_are_errors() {
        assert!(matches!(
            env(&[("ROS_DOMAIN_ID", "233")]),
            Err(EnvError::DomainId(_))
        ));
        assert!(matches!(
            env(&[("ROS_DOMAIN_ID", "x")]),
            Err(EnvError::DomainId(_))
        ));
        assert!(matches!(
            env(&[("ROS_AUTOMATIC_DISCOVERY_RANGE", "LAN")]),
            Err(EnvError::DiscoveryRange(_))
        ));
    }

    #[test]
    fn rmw_implementation_chooses_the_middleware_and_zenoh_refuses_security() {
        let e = env(&[("RMW_IMPLEMENTATION", "rmw_zenoh_cpp")]).unwrap();
        assert_eq!(e.middleware, Middleware::Zenoh);
        assert!(matches!(
            env(&[("RMW_IMPLEMENTATION", "rmw_opendds_cpp")]),
            Err(EnvError::Rmw(_))
        ));
        assert!(matches!(
            env(&[
                ("RMW_IMPLEMENTATION", "rmw_zenoh_cpp"),
                ("ROS_SECURITY_ENABLE", "true")
            ]),
            Err(EnvError::Zenoh(ZenohError::Secured))
        ));
    }
}
