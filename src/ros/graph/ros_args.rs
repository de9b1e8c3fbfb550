//! ROS 2's own command-line arguments, as `ros2 run` and `ros2 launch` pass them:
//! `--ros-args [-r FROM:=TO] [-p NAME:=VALUE] [--params-file FILE] [--log-level LEVEL] [--]`,
//! taken out of the command line and turned into the `lander` flags they mean:
//! - `-r __ns:=NS` → `--namespace NS`, `-r __node:=NAME` → `--node-name NAME`;
//! - `-r FROM:=TO` for a topic or service the subcommand names (its table) → that flag;
//! - `-p NAME:=VALUE` and the `ros__parameters` of `--params-file` entries for this node
//!   (`/**`, `/**/NODE`, `NODE` or `/NS/NODE`) → `--NAME VALUE` (underscores as dashes; a
//!   boolean switch is given when true); files first, then `-p`, the later winning;
//! - `use_sim_time` is accepted and ignored (launch files set it on every node);
//! - `--log-level` (debug, info, warn, error, fatal) → `--quiet` at warn and above where the
//!   subcommand has it.
//!
//! What is malformed or names nothing the subcommand has is an error saying so.
use std::path::{Path, PathBuf};

use yaml_rust2::{Yaml, YamlLoader};

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum RosArgsError {
    #[error("--ros-args: {0} needs an argument")]
    Missing(String),
    #[error("--ros-args: {flag} {value:?} is not of the form NAME:=VALUE")]
    NotAssignment { flag: String, value: String },
    #[error("--ros-args: {0:?} is not a ROS argument this node takes (it takes -r/--remap, -p/--param, --params-file, --log-level)")]
    Unknown(String),
    #[error("--ros-args: log level {0:?} is not one of debug, info, warn, error, fatal")]
    LogLevel(String),
    #[error("--params-file {path}: {reason}")]
    ParamsFile { path: PathBuf, reason: String },
    #[error("--ros-args: `lander {command}` has no parameter {name:?} (no --{flag} flag)")]
    NoParameter {
        command: String,
        name: String,
        flag: String,
    },
    #[error("--ros-args: parameter {name:?} is a switch: give it true or false, not {value:?}")]
    NotBool { name: String, value: String },
    #[error("--ros-args: parameter {name:?} takes one value, not a list or a map")]
    NotScalar { name: String },
    #[error(
        "--ros-args: `lander {command}` has nothing named {from:?} to remap (it has: {names})"
    )]
    NoRemap {
        command: String,
        from: String,
        names: String,
    },
}

/// A parameter's value as YAML gives it.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Bool(bool),
    Integer(i64),
    Real(String),
    Text(String),
    /// A list or a map: no flag takes one.
    Compound,
}

impl Value {
    fn from_yaml(y: &Yaml) -> Self {
        match y {
            Yaml::Boolean(b) => Value::Bool(*b),
            Yaml::Integer(i) => Value::Integer(*i),
            Yaml::Real(r) => Value::Real(r.clone()),
            Yaml::String(s) => Value::Text(s.clone()),
            Yaml::Null => Value::Text(String::new()),
            _ => Value::Compound,
        }
    }

    /// A `-p` value, read as YAML (as rcl does).
    fn parse(text: &str) -> Self {
        match YamlLoader::load_from_str(text) {
            Ok(docs) if docs.len() == 1 => Value::from_yaml(&docs[0]),
            _ => Value::Text(text.to_string()),
        }
    }

    fn text(&self) -> String {
        match self {
            Value::Bool(b) => b.to_string(),
            Value::Integer(i) => i.to_string(),
            Value::Real(r) | Value::Text(r) => r.clone(),
            Value::Compound => String::new(),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum LogLevel {
    Debug,
    Info,
    Warn,
    Error,
    Fatal,
}

/// The `--ros-args` sections of a command line.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RosArgs {
    pub remaps: Vec<(String, String)>,
    pub params: Vec<(String, Value)>,
    pub params_files: Vec<PathBuf>,
    pub log_level: Option<LogLevel>,
    /// The SROS2 enclave (`--enclave`, `-e`).
    pub enclave: Option<String>,
}

fn assignment(flag: &str, value: &str) -> Result<(String, String), RosArgsError> {
    match value.split_once(":=") {
        Some((name, v)) if !name.is_empty() => Ok((name.to_string(), v.to_string())),
        _ => Err(RosArgsError::NotAssignment {
            flag: flag.to_string(),
            value: value.to_string(),
        }),
    }
}

/// Splits the command line into its own arguments and the `--ros-args` sections (each up
/// to `--` or the end).
pub fn split(argv: Vec<String>) -> Result<(Vec<String>, RosArgs), RosArgsError> {
    let mut own = Vec::new();
    let mut ros = RosArgs::default();
    let mut args = argv.into_iter();
    while let Some(arg) = args.next() {
        if arg != "--ros-args" {
            own.push(arg);
            continue;
        }
        while let Some(arg) = args.next() {
            let mut operand = |flag: &str| {
                args.next()
                    .ok_or_else(|| RosArgsError::Missing(flag.to_string()))
            };
            match arg.as_str() {
                "--" => break,
                "-r" | "--remap" => ros.remaps.push(assignment(&arg, &operand(&arg)?)?),
                "-p" | "--param" => {
                    let (name, value) = assignment(&arg, &operand(&arg)?)?;
                    ros.params.push((name, Value::parse(&value)));
                }
                "--params-file" => ros.params_files.push(operand(&arg)?.into()),
                "-e" | "--enclave" => ros.enclave = Some(operand(&arg)?),
                "--log-level" => {
                    let level = operand(&arg)?;
                    // `--log-level LOGGER:=LEVEL` sets one logger's: the node's, here.
                    let level = level.rsplit_once(":=").map_or(level.as_str(), |(_, l)| l);
                    ros.log_level = Some(match level.to_ascii_lowercase().as_str() {
                        "debug" => LogLevel::Debug,
                        "info" => LogLevel::Info,
                        "warn" => LogLevel::Warn,
                        "error" => LogLevel::Error,
                        "fatal" => LogLevel::Fatal,
                        _ => return Err(RosArgsError::LogLevel(level.to_string())),
                    });
                }
                // Logging destinations: the node logs to stderr and /rosout either way.
                "--enable-rosout-logs"
                | "--disable-rosout-logs"
                | "--enable-stdout-logs"
                | "--disable-stdout-logs"
                | "--enable-external-lib-logs"
                | "--disable-external-lib-logs" => {}
                other => return Err(RosArgsError::Unknown(other.to_string())),
            }
        }
    }
    Ok((own, ros))
}

/// Whether a `--params-file` entry's node key applies to the node `namespace/node`.
fn applies(key: &str, namespace: &str, node: &str) -> bool {
    let full = format!("{}/{node}", namespace.trim_end_matches('/'));
    key == "/**" || key == node || key == full || key == format!("/**/{node}")
}

fn flatten(prefix: &str, yaml: &Yaml, out: &mut Vec<(String, Value)>) {
    match yaml {
        Yaml::Hash(map) => {
            for (k, v) in map {
                let key = k
                    .as_str()
                    .map(str::to_string)
                    .unwrap_or_else(|| Value::from_yaml(k).text());
                let name = if prefix.is_empty() {
                    key
                } else {
                    format!("{prefix}.{key}")
                };
                flatten(&name, v, out);
            }
        }
        other => out.push((prefix.to_string(), Value::from_yaml(other))),
    }
}

/// The parameters a ROS parameters file gives the node `namespace/node`, in file order.
pub fn params_file(
    path: &Path,
    namespace: &str,
    node: &str,
) -> Result<Vec<(String, Value)>, RosArgsError> {
    let bad = |reason: String| RosArgsError::ParamsFile {
        path: path.to_path_buf(),
        reason,
    };
    let text = std::fs::read_to_string(path).map_err(|e| bad(e.to_string()))?;
    let docs = YamlLoader::load_from_str(&text).map_err(|e| bad(format!("not YAML: {e}")))?;
    let mut out = Vec::new();
    for doc in &docs {
        let Yaml::Hash(nodes) = doc else {
            return Err(bad(
                "the top level must map node names to their ros__parameters".into(),
            ));
        };
        for (key, entry) in nodes {
            let key = key
                .as_str()
                .ok_or_else(|| bad("a node name is not a string".into()))?;
            let params = &entry["ros__parameters"];
            if params.is_badvalue() {
                return Err(bad(format!("{key:?} has no ros__parameters")));
            }
            if applies(key, namespace, node) {
                flatten("", params, &mut out);
            }
        }
    }
    Ok(out)
}

/// What the subcommand's flags are, as the translation needs them.
pub trait Flags {
    /// `Some(true)` for a switch, `Some(false)` for a flag that takes a value, None when
    /// there is no `--long` flag.
    fn kind(&self, long: &str) -> Option<bool>;
    /// The value to pass for `value` (a flag's own spelling of a choice, e.g.).
    fn spelling(&self, _long: &str, value: String) -> String {
        value
    }
}

/// How one subcommand maps ROS names onto its flags.
pub struct Mapping<'a> {
    pub command: &'a str,
    /// The node's namespace and name before remaps, for `--params-file` keys.
    pub namespace: &'a str,
    pub node: &'a str,
    /// Topic or service names that `-r` may remap, and the flag each sets.
    pub remaps: &'a [(&'a str, &'a str)],
}

/// The `lander` flags that `ros` means for the subcommand `m`.
pub fn to_flags(
    ros: &RosArgs,
    m: &Mapping,
    flags: &impl Flags,
) -> Result<Vec<String>, RosArgsError> {
    let mut out: Vec<String> = Vec::new();
    let (mut namespace, mut node) = (m.namespace.to_string(), m.node.to_string());
    for (from, to) in &ros.remaps {
        match from.as_str() {
            "__ns" => {
                namespace = to.clone();
                out.extend(["--namespace".into(), to.clone()]);
            }
            "__node" | "__name" => {
                node = to.clone();
                out.extend(["--node-name".into(), to.clone()]);
            }
            name => {
                let trimmed = name.trim_start_matches('~').trim_start_matches('/');
                let Some((_, flag)) = m.remaps.iter().find(|(n, _)| *n == trimmed) else {
                    return Err(RosArgsError::NoRemap {
                        command: m.command.to_string(),
                        from: name.to_string(),
                        names: m
                            .remaps
                            .iter()
                            .map(|(n, _)| *n)
                            .collect::<Vec<_>>()
                            .join(", "),
                    });
                };
                out.extend([flag.to_string(), to.clone()]);
            }
        }
    }
    let mut params = Vec::new();
    for path in &ros.params_files {
        params.extend(params_file(path, &namespace, &node)?);
    }
    params.extend(ros.params.iter().cloned());
    for (name, value) in params {
        // Set by launch files for every node; these nodes keep no clocks of their own.
        if name == "use_sim_time" {
            continue;
        }
        let long = name.replace(['_', '.'], "-");
        match (flags.kind(&long), &value) {
            (None, _) => {
                return Err(RosArgsError::NoParameter {
                    command: m.command.to_string(),
                    name,
                    flag: long,
                })
            }
            (_, Value::Compound) => return Err(RosArgsError::NotScalar { name }),
            (Some(true), Value::Bool(true)) => out.push(format!("--{long}")),
            (Some(true), Value::Bool(false)) => {}
            (Some(true), other) => {
                return Err(RosArgsError::NotBool {
                    name,
                    value: other.text(),
                })
            }
            (Some(false), v) => out.extend([format!("--{long}"), flags.spelling(&long, v.text())]),
        }
    }
    if let Some(enclave) = &ros.enclave {
        out.extend(["--enclave".into(), enclave.clone()]);
    }
    if ros.log_level >= Some(LogLevel::Warn) && flags.kind("quiet") == Some(true) {
        out.push("--quiet".into());
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn argv(s: &str) -> Vec<String> {
        s.split_whitespace().map(str::to_string).collect()
    }

    struct SimFlags;

    impl Flags for SimFlags {
        fn kind(&self, long: &str) -> Option<bool> {
            match long {
                "continuous" | "enable-wind" | "quiet" => Some(true),
                "gravity" | "seed" | "namespace" | "node-name" | "state-topic" | "mode" => {
                    Some(false)
                }
                _ => None,
            }
        }

        fn spelling(&self, long: &str, value: String) -> String {
            if long == "mode" {
                value.replace('_', "-")
            } else {
                value
            }
        }
    }

    const SIM: Mapping = Mapping {
        command: "sim",
        namespace: "/lander",
        node: "sim",
        remaps: &[("state", "--state-topic")],
    };

    #[test]
    fn the_ros_args_section_is_taken_out_up_to_the_double_dash() {
        let (own, ros) = split(argv(
            "lander sim --landers 2 --ros-args -r __ns:=/moon -p gravity:=-9.0 -- --seed 3",
        ))
        .unwrap();
        assert_eq!(own, argv("lander sim --landers 2 --seed 3"));
        assert_eq!(ros.remaps, vec![("__ns".into(), "/moon".into())]);
        assert_eq!(
            ros.params,
            vec![("gravity".into(), Value::Real("-9.0".into()))]
        );
        let (own, ros) = split(argv("lander sim")).unwrap();
        assert_eq!((own, ros), (argv("lander sim"), RosArgs::default()));
    }

    #[test]
    fn the_issue_s_command_line_becomes_lander_flags() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("p.yaml");
        std::fs::write(
            &file,
            "/moon/sim2:\n  ros__parameters:\n    enable_wind: true\n    seed: 7\nother:\n  ros__parameters:\n    seed: 99\n",
        )
        .unwrap();
        let line = format!(
            "lander sim --ros-args -r __ns:=/moon -r __node:=sim2 -r state:=obs -p gravity:=-9.0 --params-file {} --log-level debug -p mode:=real_time -p continuous:=false",
            file.display()
        );
        let (own, ros) = split(argv(&line)).unwrap();
        assert_eq!(own, argv("lander sim"));
        assert_eq!(ros.log_level, Some(LogLevel::Debug));
        let flags = to_flags(&ros, &SIM, &SimFlags).unwrap();
        assert_eq!(
            flags,
            argv("--namespace /moon --node-name sim2 --state-topic obs --enable-wind --seed 7 --gravity -9.0 --mode real-time")
        );
        // `ros2 launch ... enclave` and `ros2 run ... --ros-args --enclave` name the enclave.
        let (_, secured) = split(argv("lander sim --ros-args -e /lander/sim")).unwrap();
        assert_eq!(
            to_flags(&secured, &SIM, &SimFlags).unwrap(),
            argv("--enclave /lander/sim")
        );
        let (_, quiet) = split(argv("lander sim --ros-args --log-level lander:=WARN")).unwrap();
        assert_eq!(to_flags(&quiet, &SIM, &SimFlags).unwrap(), argv("--quiet"));
    }

    #[test]
    fn malformed_ros_args_are_clear_errors() {
        let err = |line: &str| split(argv(line)).unwrap_err().to_string();
        assert!(err("lander sim --ros-args -r").contains("-r needs an argument"));
        assert!(err("lander sim --ros-args -p gravity=1").contains("NAME:=VALUE"));
        assert!(err("lander sim --ros-args --enclave").contains("--enclave needs an argument"));
        assert!(err("lander sim --ros-args --security /x").contains("\"--security\""));
        assert!(err("lander sim --ros-args --log-level loud").contains("\"loud\""));
        let flags = |line: &str| {
            let (_, ros) = split(argv(line)).unwrap();
            to_flags(&ros, &SIM, &SimFlags).unwrap_err().to_string()
        };
        assert!(flags("lander sim --ros-args -p colour:=red").contains("no parameter \"colour\""));
        assert!(flags("lander sim --ros-args -p continuous:=3").contains("a switch"));
        assert!(flags("lander sim --ros-args -p seed:=[1,2]").contains("one value"));
        assert!(flags("lander sim --ros-args -r cmd:=x").contains("nothing named \"cmd\""));
        assert!(
            flags("lander sim --ros-args --params-file /nonexistent.yaml")
                .contains("/nonexistent.yaml")
        );
        let dir = tempfile::tempdir().unwrap();
        let bad = dir.path().join("bad.yaml");
        std::fs::write(&bad, "/**:\n  parameters:\n    seed: 1\n").unwrap();
        let e = flags(&format!(
            "lander sim --ros-args --params-file {}",
            bad.display()
        ));
        assert!(e.contains("has no ros__parameters"), "{e}");
    }
}
