//! Shared by the integration tests: the recorded Gymnasium episodes shipped as fixtures.
use lander::sim::scenario::RecordedEpisode;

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
