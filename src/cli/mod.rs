//! The `lander` subcommands: each family's flags (clap structs) and what runs them, a file
//! per family. `main.rs` parses the command line and calls these; the work itself is the
//! library's (`lander::sim`, `lander::learn`, `lander::ros`, ...).
use anyhow::Result;
use lander::learn::report::EvalReport;
use lander::ros::graph::context::RosEnv;
use lander::ros::graph::rmw::context::Context;

/// Prints a line of the command's output. A reader that went away (`lander eval | head -1`)
/// ends the command quietly instead of a panic about a broken pipe.
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write;
        if let Err(e) = writeln!(std::io::stdout(), $($arg)*) {
            if e.kind() == std::io::ErrorKind::BrokenPipe {
                std::process::exit(0);
            }
            panic!("writing to stdout failed: {e}");
        }
    }};
}

pub mod args;
pub mod bench;
pub mod imitation;
pub mod learn;
pub mod pictures;
pub mod ros_flags;
pub mod router;
pub mod sim;

/// Completes on SIGINT (Ctrl-C) or SIGTERM (what `kill`, systemd and `ros2 launch` send):
/// every long-running subcommand ends cleanly on either.
pub async fn stop_signal() {
    use tokio::signal::unix::{signal, SignalKind};
    match signal(SignalKind::terminate()) {
        Ok(mut term) => tokio::select! {
            _ = tokio::signal::ctrl_c() => {}
            _ = term.recv() => {}
        },
        Err(_) => {
            let _ = tokio::signal::ctrl_c().await;
        }
    }
}

pub fn print_report(what: &str, r: &EvalReport) -> Result<()> {
    let (low, high) = r.landed_interval();
    out!(
        "{what}: {} episodes, mean return {:.1} (std {:.1}), landed {:.0}% (95% interval {:.0}–{:.0}%), crashed {:.0}%, truncated {:.0}%, mean length {:.0}",
        r.episodes,
        r.mean_return,
        r.std_return,
        100.0 * r.landed,
        100.0 * low,
        100.0 * high,
        100.0 * r.crashed,
        100.0 * r.truncated,
        r.mean_length
    );
    out!("{}", serde_json::to_string(r)?);
    Ok(())
}

/// A runtime and a context on the ROS environment's middleware, secured with `enclave`
/// (`--enclave`) when the environment turns security on.
pub fn ros_runtime(enclave: Option<&str>) -> Result<(tokio::runtime::Runtime, Context)> {
    let env = RosEnv::from_env_in(enclave)?;
    Ok((env.runtime()?, env.context()?))
}
