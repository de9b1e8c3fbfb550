//! `lander render`: the GIF decodes, has one frame per state of the episode (steps + 1),
//! and the lander's pixels sit where the simulator says the lander is.
use std::process::Command;

use glam::DVec2;
use lander::render::{to_pixels, LANDER};
use lander::sim::heuristic::heuristic;
use lander::sim::scene::Scene;
use lander::sim::{LanderConfig, LunarLander};

/// The part of a pixel-space polygon inside the image's top edge (y ≥ 0): the lander starts
/// at the top of the screen, partly above it, as in Gymnasium.
fn clip_to_top(p: &[DVec2]) -> Vec<DVec2> {
    let mut out = Vec::new();
    for i in 0..p.len() {
        let (u, v) = (p[i], p[(i + 1) % p.len()]);
        if u.y >= 0.0 {
            out.push(u);
        }
        if (u.y >= 0.0) != (v.y >= 0.0) {
            out.push(u + (v - u) * (-u.y / (v.y - u.y)));
        }
    }
    out
}

/// Area and centroid of the visible part of a polygon (shoelace), in pixels.
fn area_centroid(points: &[DVec2]) -> (f64, DVec2) {
    let p: Vec<DVec2> = points
        .iter()
        .map(|&q| {
            let (x, y) = to_pixels(q);
            DVec2::new(x as f64, y as f64)
        })
        .collect();
    let p = clip_to_top(&p);
    if p.len() < 3 {
        return (0.0, DVec2::ZERO);
    }
    let (mut a, mut c) = (0.0f64, DVec2::ZERO);
    for i in 0..p.len() {
        let (u, v) = (p[i], p[(i + 1) % p.len()]);
        let cross = u.perp_dot(v);
        a += cross;
        c += (u + v) * cross;
    }
    (a.abs() / 2.0, c / (3.0 * a))
}

/// Where the lander's colour should be centred: body and legs, weighted by area.
fn expected_centroid(scene: &Scene) -> DVec2 {
    let parts = std::iter::once(&scene.body[..]).chain(scene.legs.iter().map(|l| &l[..]));
    let (mut total, mut sum) = (0.0, DVec2::ZERO);
    for part in parts {
        let (a, c) = area_centroid(part);
        if a > 0.0 {
            total += a;
            sum += c * a;
        }
    }
    sum / total
}

#[test]
fn the_gif_has_a_frame_per_state_and_the_lander_where_the_state_says() {
    let dir = tempfile::tempdir().unwrap();
    let gif = dir.path().join("heuristic.gif");
    let out = Command::new(env!("CARGO_BIN_EXE_lander"))
        .args(["render", "--heuristic", "--seed", "3", "--out"])
        .arg(&gif)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8(out.stdout).unwrap();
    let report: serde_json::Value = serde_json::from_str(stdout.lines().last().unwrap()).unwrap();
    let steps = report[0]["steps"].as_u64().unwrap() as usize;

    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut decoder = options
        .read_info(std::fs::File::open(&gif).unwrap())
        .unwrap();
    assert_eq!((decoder.width(), decoder.height()), (600, 400));
    let mut frames = Vec::new();
    while let Some(frame) = decoder.read_next_frame().unwrap() {
        assert_eq!(frame.delay, 2, "50 fps");
        frames.push(frame.buffer.to_vec());
    }
    assert_eq!(frames.len(), steps + 1);

    // The same episode in-process: the scene of every state.
    let mut env = LunarLander::new(LanderConfig::default(), 3).unwrap();
    env.reset(Some(3));
    let mut scenes = vec![env.scene()];
    while !env.is_done() {
        env.step(heuristic(&env.observation(), false)).unwrap();
        scenes.push(env.scene());
    }
    assert_eq!(scenes.len(), frames.len());
    for k in [0, steps / 2, steps] {
        let (mut n, mut sum) = (0.0, DVec2::ZERO);
        for (i, px) in frames[k].chunks_exact(4).enumerate() {
            if px[..3] == LANDER {
                n += 1.0;
                sum += DVec2::new((i % 600) as f64 + 0.5, (i / 600) as f64 + 0.5);
            }
        }
        let expected = expected_centroid(&scenes[k]);
        let error = (sum / n - expected).length();
        assert!(
            error < 2.0,
            "frame {k}: lander centroid {} px from {expected}",
            error
        );
    }
}

#[test]
fn a_policy_of_the_other_action_space_is_refused_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let learner = lander::learn::reinforce::Reinforce::new(
        lander::learn::policy::ActorKind::Gaussian,
        Default::default(),
        0,
    );
    let policy = dir.path().join("gaussian");
    lander::learn::checkpoint::save(&learner, 0, &Default::default(), &policy).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_lander"))
        .args(["render", "--policy"])
        .arg(&policy)
        .arg("--out")
        .arg(dir.path().join("x.gif"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        stderr.contains("gaussian") && stderr.contains("add --continuous"),
        "{stderr}"
    );
    assert!(!dir.path().join("x.gif").exists());
}

/// `lander render ... | head -1` used to end in a panic ("failed printing to stdout: Broken
/// pipe") once the reader had gone.
#[test]
fn regression_a_closed_pipe_ends_the_command_quietly() {
    let dir = tempfile::tempdir().unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_lander"))
        .args(["render", "--heuristic", "--episodes", "2", "--out"])
        .arg(dir.path().join("a.gif"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success() && !stderr.contains("panicked"),
        "{stderr}"
    );
}
