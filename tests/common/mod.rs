//! Shared by the integration tests: the recorded Gymnasium episodes shipped as fixtures.
use lander::sim::scenario::RecordedEpisode;

#[allow(dead_code)]
pub fn reference_episodes() -> Vec<RecordedEpisode> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/reference");
    let mut episodes = Vec::new();
    for name in [
        "heuristic-discrete.jsonl",
        "heuristic-continuous.jsonl",
        "random-discrete.jsonl",
    ] {
        let text = std::fs::read_to_string(format!("{dir}/{name}")).expect("fixture exists");
        episodes.extend(RecordedEpisode::parse_jsonl(&text).expect("fixture parses"));
    }
    assert_eq!(episodes.len(), 40);
    episodes
}

/// The project's Python venv with rclpy, rosbags and lander_msgs (launch_scripts/setup.sh).
#[allow(dead_code)]
pub fn venv_python() -> std::path::PathBuf {
    let python = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(".venv/bin/python");
    assert!(
        python.exists(),
        "{} is missing: run launch_scripts/setup.sh",
        python.display()
    );
    python
}
