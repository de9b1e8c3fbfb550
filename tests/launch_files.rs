//! The launch files (launch_scripts/lander.launch.py, sim.launch.xml): PyPI has no
//! `ros2 launch`, so this checks what can be checked without it: the Python file compiles,
//! the XML parses, and every command line they would run (built by
//! tests/interop/launch_lines.py the way launch_ros builds it) is accepted by the binary.
mod common;

use std::process::Command;

/// The command lines, `ros2 launch` run with `RMW_IMPLEMENTATION=rmw` (None: unset).
fn lines_over(dir: &std::path::Path, rmw: Option<&str>) -> Vec<Vec<String>> {
    let root = env!("CARGO_MANIFEST_DIR");
    let compiled = Command::new(common::venv_python())
        .args([
            "-m",
            "py_compile",
            &format!("{root}/launch_scripts/lander.launch.py"),
        ])
        .status()
        .unwrap();
    assert!(compiled.success(), "lander.launch.py compiles");
    let mut launch = Command::new(common::venv_python());
    launch
        .arg(format!("{root}/tests/interop/launch_lines.py"))
        .arg(dir)
        .env_remove("RMW_IMPLEMENTATION");
    if let Some(rmw) = rmw {
        launch.env("RMW_IMPLEMENTATION", rmw);
    }
    let out = launch.output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

fn lines(dir: &std::path::Path) -> Vec<Vec<String>> {
    lines_over(dir, None)
}

/// Runs a launch command line with `--help` before its `--ros-args`: the ROS arguments are
/// still turned into flags and checked, then the help is printed instead of starting DDS.
fn accepted(line: &[String]) -> (bool, String) {
    let ros = line.iter().position(|a| a == "--ros-args").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_lander"))
        .args(&line[1..ros])
        .arg("--help")
        .args(&line[ros..])
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn every_node_of_the_launch_files_is_accepted_by_the_binary() {
    let dir = tempfile::tempdir().unwrap();
    let lines = lines(dir.path());
    let commands: Vec<&str> = lines.iter().map(|l| l[1].as_str()).collect();
    assert_eq!(
        commands,
        ["sim", "learn", "sim"],
        "the sim and learner of lander.launch.py, the sim of sim.launch.xml"
    );
    for line in &lines {
        assert!(line[0].ends_with("target/release/lander"), "{line:?}");
        let (ok, stderr) = accepted(line);
        assert!(ok, "{line:?}: {stderr}");
    }
    // Each node names its SROS2 enclave.
    for (line, enclave) in lines
        .iter()
        .zip(["/lander/sim", "/lander/learner", "/lander/sim"])
    {
        let at = line
            .iter()
            .position(|a| a == "--enclave")
            .expect("an enclave");
        assert_eq!(line[at + 1], enclave, "{line:?}");
    }
    // The check can fail: a parameter the node does not have is refused.
    let mut bad = lines[1].clone();
    bad.extend(["-p".into(), "gravity:=-5.0".into()]);
    let (ok, stderr) = accepted(&bad);
    assert!(
        !ok && stderr.contains("`lander learn` has no parameter \"gravity\""),
        "{stderr}"
    );
}

/// Over Zenoh lander.launch.py starts a router first, and the binary takes its command line.
#[test]
fn over_zenoh_the_launch_file_starts_a_router_the_binary_accepts() {
    let dir = tempfile::tempdir().unwrap();
    let lines = lines_over(dir.path(), Some("rmw_zenoh_cpp"));
    let commands: Vec<&str> = lines.iter().map(|l| l[1].as_str()).collect();
    assert_eq!(commands, ["router", "sim", "learn", "sim"]);
    assert_eq!(lines[0].len(), 2, "the router is no node: {:?}", lines[0]);
    assert!(
        lines[0][0].ends_with("target/release/lander"),
        "{:?}",
        lines[0]
    );
    // The binary under test (the launch file's may be another build's, or none).
    let help = Command::new(env!("CARGO_BIN_EXE_lander"))
        .args([&lines[0][1], "--help"])
        .output()
        .unwrap();
    assert!(help.status.success(), "{help:?}");
}
