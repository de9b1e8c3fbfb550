//! Imitation learning over real topics: the expert node flies, `lander record` writes a
//! rosbag2 bag that PyPI's rosbags reads back message for message, `lander clone` learns
//! from it (the same way twice), and a short DAgger run lands, surviving its expert's death.
mod common;

use common::{result_json, run_isolated};
use lander::ros::graph::msgs::{LanderState, LearnerStats, MarkerArray, SimStatus, ThrustCommand};
use serde::de::DeserializeOwned;

/// Every message of the bag's MCAP file, decoded by this crate, as rosbags prints them.
fn our_messages(mcap: &std::path::Path) -> Vec<String> {
    fn decode<T: DeserializeOwned + serde::Serialize>(data: &[u8]) -> serde_json::Value {
        assert_eq!(&data[..2], &[0x00, 0x01], "little-endian CDR");
        let (m, _) =
            cdr_encoding::from_bytes::<T, byteorder::LittleEndian>(&data[4..]).expect("decodes");
        serde_json::to_value(m).unwrap()
    }
    let bytes = std::fs::read(mcap).unwrap();
    mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| {
            let m = m.unwrap();
            let ty = m.channel.schema.as_ref().unwrap().name.clone();
            let msg = match ty.as_str() {
                "lander_msgs/msg/LanderState" => decode::<LanderState>(&m.data),
                "lander_msgs/msg/ThrustCommand" => decode::<ThrustCommand>(&m.data),
                "lander_msgs/msg/SimStatus" => decode::<SimStatus>(&m.data),
                "lander_msgs/msg/LearnerStats" => decode::<LearnerStats>(&m.data),
                "visualization_msgs/msg/MarkerArray" => decode::<MarkerArray>(&m.data),
                other => panic!("unexpected type {other}"),
            };
            serde_json::json!({ "topic": m.channel.topic, "type": ty, "msg": msg }).to_string()
        })
        .collect()
}

/// Return, length and ending of the discrete heuristic's episode from `seed`, in-process.
fn heuristic_episode(seed: u64) -> (f64, u32, &'static str) {
    use lander::sim::{heuristic::heuristic, LanderConfig, LunarLander, Outcome};
    let mut env = LunarLander::new(LanderConfig::default(), seed).unwrap();
    env.reset(Some(seed));
    let (mut ret, mut outcome) = (0.0, None);
    while !env.is_done() {
        let step = env.step(heuristic(&env.observation(), false)).unwrap();
        ret += step.reward;
        outcome = step.outcome;
    }
    let ending = match outcome {
        Some(Outcome::Landed) => "landed",
        Some(Outcome::Crashed) => "crashed",
        _ => "truncated",
    };
    (ret, env.steps(), ending)
}

#[test]
fn the_expert_flies_record_writes_a_bag_rosbags_reads_and_clone_learns_from_it() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let d = dir.display();
    let clone = |n| {
        format!(
            "timeout 120 \"$LANDER\" clone --demos {d}/demos --policy {d}/bc{n} --csv {d}/bc{n}.csv --epochs 30 --quiet > /dev/null"
        )
    };
    let out = run_isolated(
        &format!(
            "\"$LANDER\" sim --landers 2 & sim=$!\n\
             trap 'kill $sim 2>/dev/null || true' EXIT\n\
             \"$LANDER\" record --landers 2 --out {d}/demos > {d}/record.txt 2> {d}/record.err & rec=$!\n\
             for _ in $(seq 600); do grep -q recording {d}/record.err 2>/dev/null && break; sleep 0.05; done\n\
             timeout 120 \"$LANDER\" expert --pilot --landers 2 --seed 300 --episodes 4 \
                 --episodes-csv {d}/expert.csv > {d}/expert.txt\n\
             \"$LANDER\" sim --namespace /other --no-markers & other=$!\n\
             trap 'kill $sim $other 2>/dev/null || true' EXIT\n\
             timeout 120 \"$LANDER\" learn --namespace /other --total-steps 1000 --steps-per-batch 500 --eval-every 0 \
                 --serve-episodes 1 --policy {d}/p --csv {d}/p.csv --quiet > /dev/null\n\
             kill $other\n\
             kill -INT $rec\n\
             wait $rec\n\
             timeout 120 \"$LANDER\" render --bag {d}/demos --namespace /lander_0 --out {d}/replay.gif > {d}/render.txt\n\
             (cd \"$INTEROP\" && \"$PY\" read_bag.py {d}/demos > {d}/rosbags.txt)\n\
             {}\n{}\n\
             echo RESULT '{{}}'",
            clone(1),
            clone(2)
        ),
        61,
    );
    result_json(&out);
    let read = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap();
    assert!(
        read("expert.txt").starts_with("expert pilot: 4 episodes"),
        "{}",
        read("expert.txt")
    );
    // One row per episode, in seed order, each the episode the core's heuristic flies
    // from that seed.
    let rows: Vec<Vec<String>> = read("expert.csv")
        .lines()
        .map(|l| l.split(',').map(str::to_owned).collect())
        .collect();
    assert_eq!(rows[0], ["seed", "return", "length", "ending"]);
    assert_eq!(rows.len(), 5, "{rows:?}");
    for (row, seed) in rows[1..].iter().zip(300u64..) {
        let (ret, length, ending) = heuristic_episode(seed);
        assert_eq!(row[0], seed.to_string());
        let theirs: f64 = row[1].parse().unwrap();
        assert!(
            (theirs - ret).abs() < 1e-3,
            "seed {seed}: {theirs} vs {ret}"
        );
        assert_eq!(
            (row[2].as_str(), row[3].as_str()),
            (length.to_string().as_str(), ending)
        );
    }
    // Ctrl-C closed the bag: complete, in place, nothing half-written beside it.
    assert!(
        read("record.txt").starts_with("recorded "),
        "{}",
        read("record.txt")
    );
    assert!(!dir.join("demos.partial").exists());

    // rosbags reads every message as this crate wrote it, and the metadata agrees.
    let rosbags = read("rosbags.txt");
    let meta = result_json(&rosbags);
    let mut theirs: Vec<String> = rosbags
        .lines()
        .filter(|l| !l.starts_with("RESULT "))
        // Canonical form (serde_json's), so both sides sort alike.
        .map(|l| {
            serde_json::from_str::<serde_json::Value>(l)
                .unwrap()
                .to_string()
        })
        .collect();
    let mut ours = our_messages(&dir.join("demos/bag_0.mcap"));
    assert!(ours.len() > 1000, "{} messages", ours.len());
    assert_eq!(meta["message_count"], ours.len());
    let topics = meta["topics"].as_object().unwrap();
    for t in ["state", "thrust", "sim_status", "markers"] {
        for i in 0..2 {
            assert!(
                topics.contains_key(&format!("/lander_{i}/{t}")),
                "{topics:?}"
            );
        }
    }
    // The statistics of a learner (flying a sim of its own, so the demonstrations stay the
    // expert's) are in the bag too.
    assert_eq!(
        topics["/lander/learner/stats"][0],
        "lander_msgs/msg/LearnerStats"
    );
    assert!(topics["/lander/learner/stats"][1].as_u64().unwrap() >= 1);
    // A recorded run renders: one frame per marker array of the lander.
    let markers = topics["/lander_0/markers"][1].as_u64().unwrap();
    assert!(
        read("render.txt").contains(&format!("({markers} frames from")),
        "{} vs {markers}",
        read("render.txt")
    );
    theirs.sort();
    ours.sort();
    assert_eq!(theirs.len(), ours.len());
    for (a, b) in theirs.iter().zip(&ours) {
        let (a, b): (serde_json::Value, serde_json::Value) = (
            serde_json::from_str(a).unwrap(),
            serde_json::from_str(b).unwrap(),
        );
        assert_eq!(a, b);
    }

    // Behaviour cloning learnt the expert's actions, the same way from the same seed.
    let csv = read("bc1.csv");
    assert_eq!(csv, read("bc2.csv"), "deterministic for a seed");
    assert_eq!(
        std::fs::read(dir.join("bc1.safetensors")).unwrap(),
        std::fs::read(dir.join("bc2.safetensors")).unwrap()
    );
    let last: Vec<f64> = csv
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    assert_eq!(
        csv.lines().next().unwrap(),
        "epoch,pairs,train_nll,validation_nll,validation_agreement"
    );
    assert!(last[4] > 0.7, "validation agreement with the expert: {csv}");
}

#[test]
fn dagger_over_topics_lands_and_waits_for_an_expert_that_died() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let d = dir.display();
    let out = run_isolated(
        &format!(
            "\"$LANDER\" sim --landers 4 & sim=$!\n\
             \"$LANDER\" expert & expert=$!\n\
             trap 'kill $sim $expert 2>/dev/null || true' EXIT\n\
             timeout 300 \"$LANDER\" dagger --landers 4 --labels 2000,10000 --eval-episodes 4 --quiet \
                 --policy {d}/dg --bag {d}/dg-bag --csv {d}/dg.csv --tensorboard {d}/dg-tb > {d}/dagger.txt 2> {d}/dagger.err & dagger=$!\n\
             for _ in $(seq 1200); do [ \"$(wc -l < {d}/dg.csv 2>/dev/null || echo 0)\" -ge 2 ] && break; sleep 0.05; done\n\
             kill -9 $expert\n\
             sleep 2\n\
             \"$LANDER\" expert & expert=$!\n\
             wait $dagger\n\
             timeout 120 \"$LANDER\" eval --policy {d}/dg --landers 4 --episodes 10 --seed 10000 > {d}/eval.txt\n\
             timeout 120 \"$LANDER\" clone --demos {d}/dg-bag --policy {d}/again --csv {d}/again.csv --epochs 1 --tensorboard {d}/again-tb --quiet > {d}/again.txt\n\
             (cd \"$INTEROP\" && \"$PY\" read_tensorboard.py {d}/dg-tb > {d}/dg-tb.txt && \"$PY\" read_tensorboard.py {d}/again-tb > {d}/again-tb.txt)\n\
             timeout 120 \"$LANDER\" learn --landers 4 --init-from {d}/dg --total-steps 1000 --steps-per-batch 1000 \
                 --eval-every 0 --policy {d}/ft --csv {d}/ft.csv --serve-episodes 1 --quiet > /dev/null\n\
             echo RESULT '{{}}'"
        ),
        62,
    );
    result_json(&out);
    let read = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap();
    let err = read("dagger.err");
    // The dead expert was noticed and waited for; the run went on when it came back.
    assert!(
        err.contains("no answer from the expert's label service /lander/expert/label"),
        "{err}"
    );
    assert!(err.contains("the expert answers again"), "{err}");
    let csv = read("dg.csv");
    let rows: Vec<Vec<String>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_owned).collect())
        .collect();
    assert_eq!(rows.len(), 2, "{csv}");
    assert_eq!(
        (rows[0][1].as_str(), rows[0][2].as_str()),
        ("1.0", "2000"),
        "{csv}"
    );
    assert_eq!(
        (rows[1][1].as_str(), rows[1][2].as_str()),
        ("0.5", "10000"),
        "{csv}"
    );
    // TensorBoard, read by its own reader: each iteration's numbers at its iteration, each
    // clone epoch's at its epoch.
    let tb = |f: &str, tag: &str| common::tensorboard_scalars(&result_json(&read(f)), tag);
    let column = |r: &[String], i: usize| r[i].parse::<f64>().unwrap() as f32 as f64;
    assert_eq!(
        tb("dg-tb.txt", "charts/labels"),
        rows.iter()
            .map(|r| (r[0].parse::<f64>().unwrap(), column(r, 2)))
            .collect::<Vec<_>>()
    );
    let train_nll = csv
        .lines()
        .next()
        .unwrap()
        .split(',')
        .position(|c| c == "train_nll")
        .unwrap();
    assert_eq!(
        tb("dg-tb.txt", "losses/train_nll"),
        rows.iter()
            .map(|r| (r[0].parse::<f64>().unwrap(), column(r, train_nll)))
            .collect::<Vec<_>>()
    );
    assert_eq!(tb("again-tb.txt", "losses/train_nll").len(), 1);
    assert_eq!(tb("again-tb.txt", "losses/train_nll")[0].0, 1.0);
    assert!(dir.join("dg-2000.safetensors").exists() && dir.join("dg-10000.safetensors").exists());
    // The greedy policy lands in a clear majority of seeded episodes.
    let eval = result_json(&format!(
        "RESULT {}",
        read("eval.txt").lines().nth(1).unwrap()
    ));
    assert!(eval["landed"].as_f64().unwrap() >= 0.7, "{eval}");
    // The aggregated dataset is a bag that clone reads: every label is in it.
    assert!(
        read("again.txt").starts_with("cloned 10000 pairs"),
        "{}",
        read("again.txt")
    );
    // REINFORCE from the DAgger policy starts where it is (a fresh policy's first batch
    // returns about −200).
    let ft = read("ft.csv");
    let first_mean: f64 = ft
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .nth(2)
        .unwrap()
        .parse()
        .unwrap();
    assert!(first_mean > 0.0, "{ft}");
}

#[test]
fn the_label_service_answers_rclpy_and_stray_labels_are_dropped_and_counted() {
    use lander::sim::{heuristic::heuristic, Action};
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let d = dir.display();
    let observations = [
        [0.0f32, 0.5, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0],
        [0.3, 0.8, 0.1, -0.1, 0.3, 0.2, 0.0, 0.0],
        [-0.2, 0.1, 0.05, -0.2, -0.1, 0.0, 1.0, 0.0],
    ];
    let json = serde_json::to_string(&observations).unwrap();
    // The stray expert is killed with SIGKILL: once, after SIGTERM, its rclpy node lived on,
    // holding the script's stderr open, and the test waited for ever.
    let out = run_isolated(
        &format!(
            "\"$LANDER\" expert & expert=$!\n\
             trap 'kill $expert 2>/dev/null || true' EXIT\n\
             (cd \"$INTEROP\" && timeout 60 \"$PY\" label_client.py '{json}') > {d}/labels.txt\n\
             kill $expert; wait $expert || true\n\
             \"$LANDER\" sim --landers 2 & sim=$!\n\
             (cd \"$INTEROP\" && exec \"$PY\" stray_expert.py) > {d}/stray.txt & stray=$!\n\
             trap 'kill $sim 2>/dev/null; kill -9 $stray 2>/dev/null || true' EXIT\n\
             timeout 120 \"$LANDER\" dagger --landers 2 --labels 300 --eval-episodes 0 --epochs 2 --quiet \
                 --policy {d}/dg --bag {d}/bag --csv {d}/dg.csv > {d}/dagger.txt\n\
             echo RESULT '{{}}'"
        ),
        63,
    );
    result_json(&out);
    let read = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap();

    // rclpy's default client gets the heuristic's answer in both action spaces, keys back.
    let labels = result_json(&read("labels.txt"));
    assert_eq!(labels["lander"], serde_json::json!([0, 1, 2]));
    assert_eq!(labels["step"], serde_json::json!([0, 10, 20]));
    for (i, obs) in observations.iter().enumerate() {
        let Action::Discrete(a) = heuristic(obs, false) else {
            panic!()
        };
        assert_eq!(labels["action"][i], a, "{labels}");
        let Action::Continuous(t) = heuristic(obs, true) else {
            panic!()
        };
        for k in 0..2 {
            let theirs = labels["throttle"][2 * i + k].as_f64().unwrap();
            assert_eq!(theirs as f32, t[k] as f32, "{labels}");
        }
    }

    // Labels that answer states nobody asked about are dropped and counted, never paired.
    let csv = read("dg.csv");
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let row: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
    let field = |name: &str| row[header.iter().position(|h| *h == name).unwrap()];
    assert_eq!(field("labels"), "300", "{csv}");
    let dropped: u64 = field("labels_dropped").parse().unwrap();
    let unlabelled: u64 = field("unlabelled").parse().unwrap();
    assert!(dropped > 0 && dropped == unlabelled, "{csv}");
}
