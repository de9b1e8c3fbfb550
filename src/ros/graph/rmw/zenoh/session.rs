//! Zenoh sessions and the router as rmw_zenoh configures them: its default session config
//! (a peer that finds the others through a router at `tcp/localhost:7447`) and router config
//! (listening on port 7447), `ZENOH_SESSION_CONFIG_URI` / `ZENOH_ROUTER_CONFIG_URI` for a
//! JSON5 file instead, `ZENOH_CONFIG_OVERRIDE` (`key=value;...`) on top, and
//! `ZENOH_ROUTER_CHECK_ATTEMPTS` for how long a session looks for its router.
use std::time::Duration;

use zenoh::{Config, Wait};

/// What rmw_zenoh's default session and router configs (DEFAULT_RMW_ZENOH_SESSION_CONFIG.json5,
/// DEFAULT_RMW_ZENOH_ROUTER_CONFIG.json5) share and set apart from Zenoh's defaults.
const SHARED_CONFIG: &str = r#"{
  scouting: {
    multicast: { enabled: false },
    gossip: { enabled: true, multihop: false, autoconnect: { router: [], peer: ["router", "peer"] } },
  },
  timestamping: { enabled: { router: true, peer: true, client: false }, drop_future_timestamp: false },
  queries_default_timeout: 10000,
  routing: { router: { peers_failover_brokering: true }, peer: { mode: "peer_to_peer" } },
}"#;

/// Where they differ: a session is a peer that finds the others through a router on this
/// host, a router listens on 7447.
const SESSION: [(&str, &str); 3] = [
    ("mode", r#""peer""#),
    ("connect/endpoints", r#"["tcp/localhost:7447"]"#),
    ("listen/endpoints", r#"["tcp/localhost:0"]"#),
];
const ROUTER: [(&str, &str); 2] = [
    ("mode", r#""router""#),
    ("listen/endpoints", r#"["tcp/[::]:7447"]"#),
];

/// rmw_zenoh's default config of one kind.
fn default_config(own: &[(&str, &str)]) -> Config {
    let mut config = Config::from_json5(SHARED_CONFIG).expect("the built-in config parses");
    for (key, value) in own {
        config
            .insert_json5(key, value)
            .expect("the built-in config's keys exist");
    }
    config
}

#[derive(Debug, thiserror::Error)]
pub enum ZenohError {
    #[error("cannot read the Zenoh config {var}={path:?}")]
    ConfigFile {
        var: &'static str,
        path: String,
        #[source]
        source: zenoh::Error,
    },
    #[error("ZENOH_CONFIG_OVERRIDE: {entry:?} is not key=value")]
    OverrideSyntax { entry: String },
    #[error("ZENOH_CONFIG_OVERRIDE: cannot set {key} to {value}")]
    Override {
        key: String,
        value: String,
        #[source]
        source: zenoh::Error,
    },
    #[error("ZENOH_ROUTER_CHECK_ATTEMPTS must be an integer, got {0:?}")]
    CheckAttempts(String),
    #[error("cannot open a Zenoh session")]
    Open(#[source] ros2_client::CreateError),
    #[error("cannot start the Zenoh router")]
    Router(#[source] zenoh::Error),
    #[error("no Zenoh router after {attempts} attempt(s) a second apart (this session connects to {connect}): start one with `lander router`, or set ZENOH_ROUTER_CHECK_ATTEMPTS=-1 to go on without")]
    NoRouter { attempts: u32, connect: String },
    #[error("SROS2 security (ROS_SECURITY_ENABLE=true) is DDS Security: the Zenoh transport has none in this build; unset ROS_SECURITY_ENABLE or use DDS")]
    Secured,
}

/// How a session looks for its router (rmw_zenoh's `ZENOH_ROUTER_CHECK_ATTEMPTS`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RouterCheck {
    /// Unset or 0: wait for it for ever.
    Forever,
    /// Negative: do not look.
    Skip,
    /// Positive: this many tries, a second apart, then an error.
    Attempts(u32),
}

impl RouterCheck {
    pub fn parse(value: Option<&str>) -> Result<Self, ZenohError> {
        let Some(value) = value.map(str::trim).filter(|v| !v.is_empty()) else {
            return Ok(RouterCheck::Forever);
        };
        let n: i64 = value
            .parse()
            .map_err(|_| ZenohError::CheckAttempts(value.to_string()))?;
        Ok(match n {
            0 => RouterCheck::Forever,
            n if n < 0 => RouterCheck::Skip,
            n => RouterCheck::Attempts(u32::try_from(n).unwrap_or(u32::MAX)),
        })
    }
}

/// What a process reads from the environment to open its session.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ZenohEnv {
    pub session_config: Option<String>,
    pub router_config: Option<String>,
    pub overrides: Option<String>,
    pub router_check: RouterCheck,
}

impl ZenohEnv {
    pub fn parse(var: impl Fn(&str) -> Option<String>) -> Result<Self, ZenohError> {
        let set = |k| var(k).filter(|v| !v.trim().is_empty());
        Ok(ZenohEnv {
            session_config: set("ZENOH_SESSION_CONFIG_URI"),
            router_config: set("ZENOH_ROUTER_CONFIG_URI"),
            overrides: set("ZENOH_CONFIG_OVERRIDE"),
            router_check: RouterCheck::parse(var("ZENOH_ROUTER_CHECK_ATTEMPTS").as_deref())?,
        })
    }

    /// The session's config: the file, else rmw_zenoh's default, with the overrides.
    pub fn session_config(&self) -> Result<Config, ZenohError> {
        self.config("ZENOH_SESSION_CONFIG_URI", &self.session_config, &SESSION)
    }

    /// The router's config: the file, else rmw_zenoh's default, with the overrides.
    pub fn router_config(&self) -> Result<Config, ZenohError> {
        self.config("ZENOH_ROUTER_CONFIG_URI", &self.router_config, &ROUTER)
    }

    fn config(
        &self,
        var: &'static str,
        file: &Option<String>,
        default: &[(&str, &str)],
    ) -> Result<Config, ZenohError> {
        let mut config = match file {
            Some(path) => {
                Config::from_file(path.trim()).map_err(|source| ZenohError::ConfigFile {
                    var,
                    path: path.clone(),
                    source,
                })?
            }
            None => default_config(default),
        };
        for entry in self.overrides.iter().flat_map(|o| o.split(';')) {
            let entry = entry.trim();
            if entry.is_empty() {
                continue;
            }
            let (key, value) = entry
                .split_once('=')
                .ok_or_else(|| ZenohError::OverrideSyntax {
                    entry: entry.to_string(),
                })?;
            let (key, value) = (key.trim(), value.trim());
            config
                .insert_json5(key, value)
                .map_err(|source| ZenohError::Override {
                    key: key.to_string(),
                    value: value.to_string(),
                    source,
                })?;
        }
        Ok(config)
    }

    /// A ROS 2 context on a session of domain `domain_id`, after the router check.
    pub fn context(&self, domain_id: u16) -> Result<ros2_client::zenoh::Context, ZenohError> {
        let config = self.session_config()?;
        let connect = config
            .get_json("connect/endpoints")
            .unwrap_or_else(|_| "[]".into());
        let options = ros2_client::zenoh::ContextOptions::new()
            .domain_id(domain_id)
            .zenoh_config(config);
        let context =
            ros2_client::zenoh::Context::with_options(options).map_err(ZenohError::Open)?;
        let has_router = || {
            context
                .session()
                .info()
                .routers_zid()
                .wait()
                .next()
                .is_some()
        };
        let mut tried = 0;
        loop {
            match self.router_check {
                RouterCheck::Skip => return Ok(context),
                _ if has_router() => return Ok(context),
                RouterCheck::Attempts(n) if tried + 1 >= n => {
                    return Err(ZenohError::NoRouter {
                        attempts: n,
                        connect,
                    })
                }
                _ => {}
            }
            if tried == 1 {
                eprintln!("waiting for a Zenoh router (this session connects to {connect}; start one with `lander router`)");
            }
            tried += 1;
            std::thread::sleep(Duration::from_secs(1));
        }
    }

    /// A router, running until the returned session is dropped.
    pub async fn router(&self) -> Result<zenoh::Session, ZenohError> {
        zenoh::open(self.router_config()?)
            .await
            .map_err(ZenohError::Router)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env(pairs: &[(&str, &str)]) -> Result<ZenohEnv, ZenohError> {
        ZenohEnv::parse(|k| {
            pairs
                .iter()
                .find(|(n, _)| *n == k)
                .map(|(_, v)| v.to_string())
        })
    }

    #[test]
    fn the_defaults_are_rmw_zenoh_s_a_peer_that_connects_to_a_router_on_7447() {
        let e = env(&[]).unwrap();
        assert_eq!(e.router_check, RouterCheck::Forever);
        let session = e.session_config().unwrap();
        assert_eq!(
            session.get_json("connect/endpoints").unwrap(),
            r#"["tcp/localhost:7447"]"#
        );
        assert_eq!(session.get_json("mode").unwrap(), r#""peer""#);
        let router = e.router_config().unwrap();
        assert_eq!(router.get_json("mode").unwrap(), r#""router""#);
        assert_eq!(
            router.get_json("listen/endpoints").unwrap(),
            r#"["tcp/[::]:7447"]"#
        );
    }

    #[test]
    fn overrides_apply_on_top_and_bad_ones_are_errors() {
        let e = env(&[(
            "ZENOH_CONFIG_OVERRIDE",
            r#"connect/endpoints=["tcp/10.0.0.1:7447"]; mode="client""#,
        )])
        .unwrap();
        let c = e.session_config().unwrap();
        assert_eq!(
            c.get_json("connect/endpoints").unwrap(),
            r#"["tcp/10.0.0.1:7447"]"#
        );
        assert_eq!(c.get_json("mode").unwrap(), r#""client""#);
        let bad = env(&[("ZENOH_CONFIG_OVERRIDE", "mode")]).unwrap();
        assert!(matches!(
            bad.session_config(),
            Err(ZenohError::OverrideSyntax { .. })
        ));
        let bad = env(&[("ZENOH_CONFIG_OVERRIDE", "mode=\"sometimes\"")]).unwrap();
        assert!(matches!(
            bad.session_config(),
            Err(ZenohError::Override { .. })
        ));
    }

    #[test]
    fn the_router_check_reads_rmw_zenoh_s_values() {
        let check = |v| RouterCheck::parse(Some(v)).unwrap();
        assert_eq!(check("0"), RouterCheck::Forever);
        assert_eq!(check("-1"), RouterCheck::Skip);
        assert_eq!(check("3"), RouterCheck::Attempts(3));
        assert!(matches!(
            RouterCheck::parse(Some("soon")),
            Err(ZenohError::CheckAttempts(_))
        ));
    }

    #[test]
    fn a_missing_or_malformed_config_file_is_an_error_naming_it() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("session.json5");
        std::fs::write(&path, "{ mode: ").unwrap();
        for path in [path.to_str().unwrap(), "/no/such/config.json5"] {
            let e = env(&[("ZENOH_SESSION_CONFIG_URI", path)]).unwrap();
            let err = e.session_config().unwrap_err();
            assert!(err.to_string().contains(path), "{err}");
        }
    }
}
