//! The Python package `lander_gym` (python/, installed into the venv by setup.sh) against the
//! sim node: Gymnasium's API checker, seeded episodes against the core's own, the vector
//! env's autoreset, resend on lost datagrams, and the bad cases. Each test in its own network
//! namespace and DDS domain.
mod common;

use common::{obs, reference_episodes, result_json, run_isolated, with_sim};
use lander::sim::{Action, LanderConfig, LunarLander, Observation};
use serde_json::json;
use serde_json::Value;

fn same(core: Observation, python: &Value, what: &str) {
    assert_eq!(obs(python), core.to_vec(), "{what}");
}

#[test]
fn check_env_passes_for_discrete_and_continuous() {
    let out = run_isolated(
        // check_env makes a second env beside the first: two landers each.
        "\"$LANDER\" sim --namespace /d --landers 2 & d=$!\n\
         \"$LANDER\" sim --namespace /c --continuous --landers 2 & c=$!\n\
         trap 'kill $d $c 2>/dev/null || true' EXIT\n\
         cd \"$INTEROP\" && timeout 120 \"$PY\" gym_check.py",
        71,
    );
    let r = result_json(&out);
    for ns in ["/d", "/c"] {
        assert_eq!(r[ns]["warnings"], serde_json::json!([]), "{ns}: {r}");
    }
    assert_eq!(r["/d"]["action_space"], "Discrete(4)");
    assert!(
        r["/c"]["action_space"]
            .as_str()
            .unwrap()
            .starts_with("Box(-1.0, 1.0, (2,)"),
        "{r}"
    );
}

/// The Python env against Gymnasium itself: every windless recorded Gymnasium episode in
/// tests/fixtures/reference (seeded reset, the recorded actions), flown through
/// `lander_gym` and the sim node over ROS 2, gives Gymnasium's episode bit for bit: every
/// observation equal, every reward within 1e-9, the end on the same step.
#[test]
fn recorded_gymnasium_episodes_replay_bit_for_bit_through_lander_gym() {
    let episodes: Vec<_> = reference_episodes()
        .into_iter()
        .filter(|e| e.wind.is_none())
        .collect();
    let cases: Vec<_> = episodes
        .iter()
        .map(|e| {
            let actions: Vec<_> = e
                .steps
                .iter()
                .map(|s| match s.action {
                    Action::Discrete(a) => json!(a),
                    Action::Continuous(t) => json!(t),
                })
                .collect();
            json!({"seed": e.seed, "continuous": e.continuous, "actions": actions})
        })
        .collect();
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("cases.json");
    std::fs::write(&file, serde_json::to_string(&cases).unwrap()).unwrap();
    let out = run_isolated(
        &format!(
            "\"$LANDER\" sim --namespace /d & d=$!\n\
             \"$LANDER\" sim --namespace /c --continuous & c=$!\n\
             trap 'kill $d $c 2>/dev/null || true' EXIT\n\
             cd \"$INTEROP\" && timeout 120 \"$PY\" gym_fixtures.py {}",
            file.display()
        ),
        76,
    );
    let flown = result_json(&out);
    let flown = flown.as_array().unwrap();
    assert_eq!(episodes.len(), 50);
    assert_eq!(flown.len(), episodes.len());
    for (e, steps) in episodes.iter().zip(flown) {
        let steps = steps.as_array().unwrap();
        let name = format!("seed {} continuous {}", e.seed, e.continuous);
        assert_eq!(steps.len(), e.steps.len(), "{name}");
        for (k, (step, recorded)) in steps.iter().zip(&e.steps).enumerate() {
            let obs: Vec<f64> = step["obs"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            assert_eq!(obs, recorded.obs, "{name}, step {k}");
            let reward = step["reward"].as_f64().unwrap();
            assert!((reward - recorded.reward).abs() <= 1e-9, "{name}, step {k}");
            assert_eq!(step["terminated"], recorded.terminated, "{name}, step {k}");
            assert_eq!(step["truncated"], recorded.truncated, "{name}, step {k}");
        }
    }
}

/// The Python env's episodes are the core's: the first states of seeded resets, a whole
/// seeded episode (observations, rewards, its end), the unseeded episode after it (the one
/// Gymnasium's reset() would give), and an env made with other physics.
fn seeded_episodes_match_the_core(continuous: bool, drop: bool, domain: u16) -> Value {
    let sim = if continuous { "--continuous" } else { "" };
    let flags = format!(
        "{} {}",
        if continuous { "--continuous" } else { "" },
        if drop { "--drop" } else { "" }
    );
    let r = with_sim(sim, "gym_seeds.py", &flags, domain);
    let config = LanderConfig {
        continuous,
        ..Default::default()
    };
    for f in r["first"].as_array().unwrap() {
        let seed = f["seed"].as_u64().unwrap();
        let core = LunarLander::new(config, seed).unwrap();
        same(core.observation(), &f["obs"], &format!("seed {seed}"));
    }
    let e = &r["episode"];
    let mut core = LunarLander::new(config, e["seed"].as_u64().unwrap()).unwrap();
    same(core.observation(), &e["obs"][0], "step 0");
    let actions = e["actions"].as_array().unwrap();
    let mut last = None;
    for (i, a) in actions.iter().enumerate() {
        let action = if continuous {
            let t = obs(a);
            Action::Continuous([t[0] as f64, t[1] as f64])
        } else {
            Action::Discrete(a.as_i64().unwrap())
        };
        let step = core.step(action).unwrap();
        same(
            step.observation,
            &e["obs"][i + 1],
            &format!("step {}", i + 1),
        );
        assert_eq!(
            e["rewards"][i].as_f64().unwrap(),
            step.reward,
            "step {}",
            i + 1
        );
        last = Some(step);
    }
    let last = last.unwrap();
    assert_eq!(e["end"]["terminated"], last.terminated);
    assert_eq!(e["end"]["truncated"], last.truncated);
    assert!(core.is_done());
    let outcome = e["infos"].as_array().unwrap().last().unwrap()["outcome"].clone();
    assert!(outcome == "landed" || outcome == "crashed", "{outcome}");
    assert!(
        r["after_end"].as_str().unwrap().contains("reset()"),
        "{}",
        r["after_end"]
    );
    // reset() after the end: Gymnasium's next unseeded episode.
    same(
        core.reset(None),
        &r["next_obs"],
        "the unseeded next episode",
    );
    // gravity -5 with wind 10: the parameters took effect from that reset.
    let other = LanderConfig {
        continuous,
        gravity: -5.0,
        enable_wind: true,
        wind_power: 10.0,
        ..Default::default()
    };
    let mut core = LunarLander::new(other, 3).unwrap();
    let noop = if continuous {
        Action::Continuous([0.0, 0.0])
    } else {
        Action::Discrete(0)
    };
    let states = r["other_physics"].as_array().unwrap();
    same(core.observation(), &states[0], "other physics, step 0");
    for (i, s) in states.iter().enumerate().skip(1) {
        same(
            core.step(noop).unwrap().observation,
            s,
            &format!("other physics, step {i}"),
        );
    }
    r
}

#[test]
fn seeded_discrete_episodes_match_the_core() {
    let r = seeded_episodes_match_the_core(false, false, 72);
    assert_eq!(r["dropped"]["commands"], 0);
}

/// Every 5th command and every 7th state lost: the env resends, and the episode is still
/// the core's step for step (nothing applied twice, nothing skipped).
#[test]
fn continuous_episodes_survive_lost_datagrams() {
    let r = seeded_episodes_match_the_core(true, true, 73);
    assert!(r["dropped"]["commands"].as_u64().unwrap() > 10, "{r}");
    assert!(r["dropped"]["states"].as_u64().unwrap() > 10, "{r}");
}

/// The cores of three landers after a vector reset with seed 10 (seeds 10, 11, 12), checked
/// against the first observations a script reported.
fn cores_after_seeded_reset(first: &Value) -> Vec<LunarLander> {
    let cores: Vec<LunarLander> = (0..3)
        .map(|i| LunarLander::new(LanderConfig::default(), 10 + i).unwrap())
        .collect();
    for (i, core) in cores.iter().enumerate() {
        same(core.observation(), &first[i], &format!("lander {i}"));
    }
    cores
}

#[test]
fn vector_env_seeds_and_autoresets_like_gymnasium() {
    let r = with_sim("--landers 3", "gym_vector.py", "", 74);
    assert_eq!(r["autoreset_mode"], "AutoresetMode.NEXT_STEP");
    let steps = r["steps"].as_array().unwrap();
    let mut cores = cores_after_seeded_reset(&steps[0]["obs"]);
    let mut episodes = [0u32; 3];
    let mut ended_last_step = [false; 3];
    for (t, s) in steps.iter().enumerate().skip(1) {
        for (i, core) in cores.iter_mut().enumerate() {
            let what = format!("lander {i}, vector step {t}");
            if ended_last_step[i] {
                // Next-step autoreset: the first state of the next (unseeded) episode,
                // reward 0, not ended, and the action not flown.
                same(core.reset(None), &s["obs"][i], &what);
                assert_eq!(s["rewards"][i], 0.0, "{what}");
                assert_eq!(s["terminations"][i], false, "{what}");
                assert_eq!(
                    s["episode_ids"][i].as_u64().unwrap(),
                    steps[t - 1]["episode_ids"][i].as_u64().unwrap() + 1,
                    "{what}"
                );
                episodes[i] += 1;
                ended_last_step[i] = false;
                continue;
            }
            let step = core.step(Action::Discrete(0)).unwrap();
            same(step.observation, &s["obs"][i], &what);
            assert_eq!(s["rewards"][i].as_f64().unwrap(), step.reward, "{what}");
            assert_eq!(s["terminations"][i], step.terminated, "{what}");
            assert_eq!(s["truncations"][i], step.truncated, "{what}");
            ended_last_step[i] = step.terminated || step.truncated;
        }
    }
    assert!(episodes.iter().all(|&n| n >= 1), "{episodes:?}");
}

#[test]
fn bad_cases_are_clear_errors() {
    let out = run_isolated(
        "\"$LANDER\" sim --namespace /d & d=$!\n\
         \"$LANDER\" sim --namespace /c --continuous & c=$!\n\
         \"$LANDER\" sim --namespace /rt --mode real-time & rt=$!\n\
         trap 'kill $d $c $rt 2>/dev/null || true' EXIT\n\
         cd \"$INTEROP\" && timeout 120 \"$PY\" gym_bad.py",
        75,
    );
    let r = result_json(&out);
    let error = |case: &str, kind: &str, says: &str| {
        assert_eq!(r[case]["error"], kind, "{case}: {r}");
        let message = r[case]["message"].as_str().unwrap();
        assert!(message.contains(says), "{case}: {message}");
    };
    error("no_sim", "SimNotFound", "/nobody");
    let waited = r["no_sim"]["seconds"].as_f64().unwrap();
    assert!((1.5..10.0).contains(&waited), "{waited}");
    error("other_action_space", "ActionSpaceMismatch", "continuous");
    error("real_time", "NotLockStep", "real_time");
    error("gravity", "ValueError", "gravity");
    error("render_mode", "ValueError", "'ansi' is not offered");
    error("render_before_reset", "ResetNeeded", "reset()");
    error("vector_missing_lander", "SimNotFound", "/d_0");
    error("step_before_reset", "ResetNeeded", "reset()");
    error("action_7", "ValueError", "not 7");
    error("action_float", "ValueError", "1.5");
    error("action_vector", "ValueError", "integer");
    error("unknown_option", "ValueError", "gravty");
    error("throttle_nan", "ValueError", "finite");
    error("throttle_shape", "ValueError", "shape");
    assert_eq!(r["still_flies"], true, "{r}");
    // From sim_status ("runs in real_time mode"), or sooner from the steps it skipped.
    error("switched_to_real_time", "NotLockStep", "mode");
    assert_eq!(r["clipped"], 1.0, "{r}");
}

/// `render_mode="rgb_array"`: every frame the env returns is the core's picture of that state
/// (what `lander render` draws), the episode's last frame included after the sim has already
/// started the next episode, and so are the vector env's; the camera topic shows the same.
#[test]
fn rgb_array_frames_are_the_cores_pictures() {
    use lander::render::draw;
    let dir = tempfile::tempdir().unwrap();
    let raw = dir.path().join("frames.raw");
    let out = run_isolated(
        &format!(
            "\"$LANDER\" sim --namespace /r & r=$!\n\
             \"$LANDER\" sim --namespace /v --landers 2 & v=$!\n\
             trap 'kill $r $v 2>/dev/null || true' EXIT\n\
             cd \"$INTEROP\" && timeout 120 \"$PY\" gym_render.py {}",
            raw.display()
        ),
        87,
    );
    let r = result_json(&out);
    assert_eq!(r["shapes"], json!([[[400, 600, 3], "uint8"]]), "{r}");
    assert!(r["max_lander_offset_px"].as_f64().unwrap() < 12.0, "{r}");
    assert_eq!(r["topic"]["format"], "png", "{r}");
    assert_eq!(r["topic"]["equals_last_render"], true, "{r}");
    let bytes = std::fs::read(&raw).unwrap();
    let frames: Vec<&[u8]> = bytes.chunks_exact(400 * 600 * 3).collect();
    assert_eq!(frames.len() as u64, r["frames"].as_u64().unwrap());

    let rgb = |pixmap: tiny_skia::Pixmap| -> Vec<u8> {
        pixmap
            .data()
            .chunks_exact(4)
            .flat_map(|px| [px[0], px[1], px[2]])
            .collect()
    };
    let mut core = LunarLander::new(LanderConfig::default(), 3).unwrap();
    let mut expected = vec![rgb(draw(&core.scene(), &[]))];
    for a in r["actions"].as_array().unwrap() {
        let step = core.step(Action::Discrete(a.as_i64().unwrap())).unwrap();
        let scene = core.scene();
        expected.push(rgb(draw(&scene, &scene.flames(&step.thrust))));
    }
    assert!(core.is_done());
    core.reset(None);
    expected.push(rgb(draw(&core.scene(), &[])));
    for seed in [10, 11] {
        let lander = LunarLander::new(LanderConfig::default(), seed).unwrap();
        expected.push(rgb(draw(&lander.scene(), &[])));
    }
    assert_eq!(frames.len(), expected.len());
    for (k, (got, want)) in frames.iter().zip(&expected).enumerate() {
        let differ = got.iter().zip(want).filter(|(a, b)| a != b).count();
        assert_eq!(
            differ,
            0,
            "frame {k} of {}: {differ} bytes differ",
            frames.len()
        );
    }
}

/// Envs that find their own lander: 16 `gym.make` against `lander sim --landers 16` each
/// claim a different one, a 17th is refused naming the holders, `close()` frees a lander, an
/// explicit namespace held by another env is refused, and a SIGKILLed env's lander is freed.
#[test]
fn envs_claim_landers_of_their_own_and_give_them_back() {
    let r = with_sim("--landers 16", "gym_claims.py", "16", 88);
    let mut namespaces: Vec<String> = r["namespaces"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_str().unwrap().to_string())
        .collect();
    namespaces.sort();
    let mut all: Vec<String> = (0..16).map(|i| format!("/lander_{i}")).collect();
    all.sort();
    assert_eq!(namespaces, all, "{r}");
    assert_eq!(r["all_fly"], true, "{r}");
    let extra = r["extra"]["message"]
        .as_str()
        .unwrap_or_else(|| panic!("{r}"));
    assert!(
        extra.contains("every lander of this sim process is taken")
            && extra.contains("/lander_15 by /lander_gym_"),
        "{extra}"
    );
    let explicit = r["explicit_taken"]
        .as_str()
        .unwrap_or_else(|| panic!("{r}"));
    assert!(
        explicit.contains("/lander_1 is claimed by /lander_gym_"),
        "{explicit}"
    );
    assert_eq!(r["after_close"], "/lander_0", "{r}");
    assert_eq!(r["crashed_claimed"], "/lander_0", "{r}");
    assert_eq!(r["crashed_freed"]["namespace"], "/lander_0", "{r}");
}

/// The SB3 vector env's core (`lander_gym.batch`): one message each way per vector step
/// through the batch endpoint, SB3's same-step autoreset, against the core lander by lander.
#[test]
fn batch_landers_autoreset_the_way_sb3_does() {
    let r = with_sim("--landers 3", "gym_batch.py", "", 89);
    let steps = r["steps"].as_array().unwrap();
    let mut cores = cores_after_seeded_reset(&steps[0]["obs"]);
    let mut ends = 0;
    for (t, s) in steps.iter().enumerate().skip(1) {
        for (i, core) in cores.iter_mut().enumerate() {
            let what = format!("lander {i}, vector step {t}");
            let step = core.step(Action::Discrete(0)).unwrap();
            assert_eq!(
                s["rewards"][i].as_f64().unwrap(),
                step.reward as f32 as f64,
                "{what}"
            );
            let done = step.terminated || step.truncated;
            assert_eq!(s["dones"][i], done, "{what}");
            if done {
                // Same-step autoreset: the last observation aside, the next episode's first.
                same(step.observation, &s["terminal"][i], &what);
                assert_eq!(
                    s["truncated"][i],
                    step.truncated && !step.terminated,
                    "{what}"
                );
                same(core.reset(None), &s["obs"][i], &what);
                ends += 1;
            } else {
                same(step.observation, &s["obs"][i], &what);
                assert_eq!(s["terminal"][i], Value::Null, "{what}");
            }
        }
    }
    assert!(ends >= 6, "{ends}");
    let frame = json!([[400, 600, 3], "uint8"]);
    assert_eq!(r["frames"], json!([frame, frame, frame]), "{r}");
    let bad = r["bad_action"].as_str().unwrap_or_else(|| panic!("{r}"));
    assert!(bad.contains("env 1") && bad.contains("not 7"), "{bad}");
}
