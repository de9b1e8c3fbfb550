//! `lander bench sim`: each profile one lander at a time and sixteen box2d landers stepped
//! together, and the last line's figures by name (read by `launch_scripts/bench-sim.sh`).
//! The figures themselves are benchmarks, not asserted.
#[test]
fn bench_sim_prints_every_figure_by_name() {
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_lander"))
        .args(["bench", "sim", "--steps", "3200"])
        .output()
        .unwrap();
    assert!(run.status.success(), "{run:?}");
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(stdout.contains("16 landers stepped together"), "{stdout}");
    let last: serde_json::Value = serde_json::from_str(stdout.lines().last().unwrap()).unwrap();
    for key in ["steps_per_s", "steps_per_s_rapier", "steps_per_s_batch"] {
        let rate = last[key].as_f64().unwrap_or(0.0);
        assert!(rate > 0.0, "{key}: {last}");
    }
}
