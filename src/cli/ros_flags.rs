//! `--ros-args`, as `ros2 run` and `ros2 launch` pass it, turned into the subcommands' own
//! flags: each node subcommand's ROS identity (node name, remappable names) and how its
//! flags read from clap.
use anyhow::{Context, Result};
use clap::{CommandFactory, FromArgMatches};
use lander::ros::graph::ros_args::{self, Flags, Mapping, RosArgs};

/// A node subcommand's ROS identity: its node name by default, and the names `-r` remaps.
pub fn ros_mapping(command: &str) -> Option<Mapping<'_>> {
    let (node, remaps): (&str, &[(&str, &str)]) = match command {
        "sim" => (
            "sim",
            &[
                ("state", "--state-topic"),
                ("thrust", "--command-topic"),
                ("sim_status", "--status-topic"),
                ("reset", "--reset-service"),
                ("markers", "--markers-topic"),
                ("image/compressed", "--image-topic"),
                ("render", "--render-service"),
            ],
        ),
        "learn" => ("learner", &[("lander/learner/stats", "--stats-topic")]),
        "control" => ("controller", &[]),
        "eval" => ("evaluator", &[]),
        "expert" => ("expert", &[("lander/expert/label", "--label-service")]),
        "dagger" => ("dagger", &[("lander/expert/label", "--label-service")]),
        "record" => ("recorder", &[]),
        _ => return None,
    };
    Some(Mapping {
        command,
        namespace: "/lander",
        node,
        remaps,
    })
}

/// A subcommand's flags, read from clap.
pub struct ClapFlags<'a>(pub &'a clap::Command);

impl ClapFlags<'_> {
    pub fn arg(&self, long: &str) -> Option<&clap::Arg> {
        self.0.get_arguments().find(|a| {
            a.get_long() == Some(long) || a.get_all_aliases().is_some_and(|all| all.contains(&long))
        })
    }
}

impl Flags for ClapFlags<'_> {
    fn kind(&self, long: &str) -> Option<bool> {
        self.arg(long)
            .map(|a| matches!(a.get_action(), clap::ArgAction::SetTrue))
    }

    /// ROS parameters spell choices with underscores (`real_time`), the flags with dashes.
    fn spelling(&self, long: &str, value: String) -> String {
        let choices = self
            .arg(long)
            .map(|a| a.get_possible_values())
            .unwrap_or_default();
        let dashed = value.replace('_', "-");
        if !choices.iter().any(|c| c.matches(&value, false))
            && choices.iter().any(|c| c.matches(&dashed, false))
        {
            dashed
        } else {
            value
        }
    }
}

/// The command line, with a `--ros-args` section (as `ros2 run` and `ros2 launch` pass it)
/// turned into the flags it means, placed right after the subcommand: they are checked even
/// when `--help` follows, and flags given outside `--ros-args` win over them.
pub fn command_line<Cli: CommandFactory + FromArgMatches>() -> Result<Cli> {
    let (mut argv, ros) = ros_args::split(std::env::args().collect())?;
    let mut command = Cli::command().mut_subcommands(|s| s.args_override_self(true));
    if ros != RosArgs::default() {
        let name = argv.get(1).cloned().unwrap_or_default();
        let mapping = ros_mapping(&name)
            .with_context(|| format!("--ros-args: `lander {name}` is not a node"))?;
        let sub = command
            .find_subcommand(&name)
            .expect("every mapped name is a subcommand");
        let flags = ros_args::to_flags(&ros, &mapping, &ClapFlags(sub))?;
        argv.splice(2..2, flags);
    }
    let matches = command
        .try_get_matches_from_mut(argv)
        .unwrap_or_else(|e| e.exit());
    Ok(Cli::from_arg_matches(&matches)?)
}
