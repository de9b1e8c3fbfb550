//! The launch files (launch_scripts/lander.launch.py, sim.launch.xml): PyPI has no
//! `ros2 launch`, so this checks what can be checked without it: the Python file compiles,
//! the XML parses, and every command line they would run (built by
//! tests/interop/launch_lines.py the way launch_ros builds it) is accepted by the binary.
mod common;

use std::process::Command;

fn lines(dir: &std::path::Path) -> Vec<Vec<String>> {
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
    let out = Command::new(common::venv_python())
        .arg(format!("{root}/tests/interop/launch_lines.py"))
        .arg(dir)
        .output()
        .unwrap();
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
