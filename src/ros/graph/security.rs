//! ROS 2 security (SROS2) as rcl reads it: `ROS_SECURITY_ENABLE=true` turns it on,
//! `ROS_SECURITY_STRATEGY=Enforce` makes a missing enclave an error (otherwise, Permissive,
//! a warning and an unsecured participant), `ROS_SECURITY_KEYSTORE` is the keystore, and the
//! enclave is `ROS_SECURITY_ENCLAVE_OVERRIDE`, else `--ros-args --enclave` (`--enclave`),
//! else `/`. The enclave's folder, `KEYSTORE/enclaves/<enclave>`, holds the six files of DDS
//! Security's builtin plugins under the names rmw gives them, which RustDDS loads.
use std::path::{Path, PathBuf};

/// The files of an enclave folder (rmw_dds_common's names).
pub const ENCLAVE_FILES: [&str; 6] = [
    "identity_ca.cert.pem",
    "cert.pem",
    "key.pem",
    "permissions_ca.cert.pem",
    "governance.p7s",
    "permissions.p7s",
];

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SecurityError {
    #[error("ROS_SECURITY_ENABLE is true and ROS_SECURITY_STRATEGY is Enforce, but ROS_SECURITY_KEYSTORE is not set: set it to the keystore's folder")]
    NoKeystore,
    #[error("ROS_SECURITY_STRATEGY is Enforce, and the enclave {enclave} has no {} in {}: make it with `ros2 security create_enclave` or launch_scripts/keystore.sh", missing.join(", "), dir.display())]
    MissingFiles {
        enclave: String,
        dir: PathBuf,
        missing: Vec<&'static str>,
    },
    #[error("an enclave name is a ROS namespace, starting with / and without empty, . or .. parts: got {0:?}")]
    EnclaveName(String),
}

/// How the security variables ask a participant to start.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Security {
    /// `ROS_SECURITY_ENABLE` is not `true`.
    Off,
    /// Secured with the files of this enclave folder.
    Enclave { name: String, dir: PathBuf },
    /// Permissive, and the enclave's files are missing: unsecured, with this warning.
    Unsecured { warning: String },
}

impl Security {
    /// Reads the variables the way rcl does; `enclave` is the `--enclave` argument.
    pub fn parse(
        var: impl Fn(&str) -> Option<String>,
        enclave: Option<&str>,
    ) -> Result<Self, SecurityError> {
        if var("ROS_SECURITY_ENABLE").as_deref() != Some("true") {
            return Ok(Security::Off);
        }
        let enforce = var("ROS_SECURITY_STRATEGY").as_deref() == Some("Enforce");
        let name = var("ROS_SECURITY_ENCLAVE_OVERRIDE")
            .filter(|s| !s.is_empty())
            .or_else(|| enclave.map(str::to_string))
            .unwrap_or_else(|| "/".to_string());
        let relative = enclave_path(&name)?;
        let Some(keystore) = var("ROS_SECURITY_KEYSTORE").filter(|s| !s.is_empty()) else {
            return match enforce {
                true => Err(SecurityError::NoKeystore),
                false => Ok(Security::Unsecured {
                    warning: "ROS_SECURITY_ENABLE is true but ROS_SECURITY_KEYSTORE is not set; \
                              the strategy is Permissive, so this node runs unsecured"
                        .into(),
                }),
            };
        };
        let dir = Path::new(&keystore).join("enclaves").join(relative);
        let missing: Vec<&'static str> = ENCLAVE_FILES
            .into_iter()
            .filter(|f| !dir.join(f).is_file())
            .collect();
        match (missing.is_empty(), enforce) {
            (true, _) => Ok(Security::Enclave { name, dir }),
            (false, true) => Err(SecurityError::MissingFiles {
                enclave: name,
                dir,
                missing,
            }),
            (false, false) => Ok(Security::Unsecured {
                warning: format!(
                    "the enclave {name} has no {} in {}; the strategy is Permissive, so this node runs unsecured",
                    missing.join(", "),
                    dir.display()
                ),
            }),
        }
    }
}

/// The enclave's folder below `KEYSTORE/enclaves` (`/` is the folder itself).
fn enclave_path(name: &str) -> Result<PathBuf, SecurityError> {
    let bad = || SecurityError::EnclaveName(name.to_string());
    let rest = name.strip_prefix('/').ok_or_else(bad)?;
    let parts: Vec<&str> = match rest {
        "" => Vec::new(),
        rest => rest.split('/').collect(),
    };
    if parts
        .iter()
        .any(|p| p.is_empty() || *p == "." || *p == "..")
    {
        return Err(bad());
    }
    Ok(parts.iter().collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(pairs: &[(&str, &str)], enclave: Option<&str>) -> Result<Security, SecurityError> {
        Security::parse(
            |k| {
                pairs
                    .iter()
                    .find(|(n, _)| *n == k)
                    .map(|(_, v)| v.to_string())
            },
            enclave,
        )
    }

    fn keystore(enclave: &str) -> tempfile::TempDir {
        let ks = tempfile::tempdir().unwrap();
        let dir = ks.path().join("enclaves").join(enclave);
        std::fs::create_dir_all(&dir).unwrap();
        for f in ENCLAVE_FILES {
            std::fs::write(dir.join(f), "x").unwrap();
        }
        ks
    }

    #[test]
    fn off_unless_enabled_exactly_as_rcl_reads_it() {
        assert_eq!(parse(&[], Some("/x")), Ok(Security::Off));
        assert_eq!(
            parse(&[("ROS_SECURITY_ENABLE", "1")], None),
            Ok(Security::Off)
        );
        assert_eq!(
            parse(&[("ROS_SECURITY_ENABLE", "TRUE")], None),
            Ok(Security::Off)
        );
    }

    #[test]
    fn the_override_wins_over_the_argument_and_the_argument_over_the_root() {
        let ks = keystore("a/b");
        let root = ks.path().to_str().unwrap();
        let on = [
            ("ROS_SECURITY_ENABLE", "true"),
            ("ROS_SECURITY_KEYSTORE", root),
        ];
        let dir = ks.path().join("enclaves/a/b");
        assert_eq!(
            parse(&on, Some("/a/b")),
            Ok(Security::Enclave {
                name: "/a/b".into(),
                dir: dir.clone()
            })
        );
        let overridden = [on[0], on[1], ("ROS_SECURITY_ENCLAVE_OVERRIDE", "/a/b")];
        assert_eq!(
            parse(&overridden, Some("/other")),
            Ok(Security::Enclave {
                name: "/a/b".into(),
                dir
            })
        );
        // No enclave named: the root enclave, which this keystore lacks.
        assert!(matches!(parse(&on, None), Ok(Security::Unsecured { .. })));
    }

    #[test]
    fn enforce_refuses_what_permissive_warns_of() {
        let ks = keystore("sim");
        let root = ks.path().to_str().unwrap();
        std::fs::remove_file(ks.path().join("enclaves/sim/permissions.p7s")).unwrap();
        let permissive = [
            ("ROS_SECURITY_ENABLE", "true"),
            ("ROS_SECURITY_KEYSTORE", root),
        ];
        let Ok(Security::Unsecured { warning }) = parse(&permissive, Some("/sim")) else {
            panic!("Permissive falls back");
        };
        assert!(warning.contains("permissions.p7s"), "{warning}");
        let enforce = [
            permissive[0],
            permissive[1],
            ("ROS_SECURITY_STRATEGY", "Enforce"),
        ];
        let err = parse(&enforce, Some("/sim")).unwrap_err();
        assert_eq!(
            err,
            SecurityError::MissingFiles {
                enclave: "/sim".into(),
                dir: ks.path().join("enclaves/sim"),
                missing: vec!["permissions.p7s"],
            }
        );
        assert!(err
            .to_string()
            .contains(&ks.path().join("enclaves/sim").display().to_string()));
        assert_eq!(
            parse(&[enforce[0], enforce[2]], Some("/sim")),
            Err(SecurityError::NoKeystore)
        );
    }

    #[test]
    fn enclave_names_are_namespaces() {
        for bad in ["sim", "/a//b", "/a/../b", "/a/"] {
            assert_eq!(
                enclave_path(bad),
                Err(SecurityError::EnclaveName(bad.into())),
                "{bad}"
            );
        }
        assert_eq!(enclave_path("/"), Ok(PathBuf::new()));
        assert_eq!(enclave_path("/a/b"), Ok(PathBuf::from("a/b")));
    }
}
