//! Faults a long training run meets: the learner killed (`kill -9`) at random moments while
//! it checkpoints; SIGINT / SIGTERM to the learner, the sim and the recorder; a flood; two
//! hosts over a link that is cut, or slow and lossy. Each test in its own network namespace
//! and DDS domain.
mod common;

use common::{result_json, run_isolated};
use lander::learn::checkpoint;
use lander::learn::policy::ActorKind;

const LEARN: &str = "\"$LANDER\" learn --landers 4 --total-steps 100000000 --steps-per-batch 20 \
                     --checkpoint-every 1 --eval-every 0 --quiet";

/// 50 times: start the learner (resuming once there is a checkpoint), let it train and save
/// a few checkpoints, `kill -9` it 0–90 ms later. A checkpoint that did not load would make
/// the next `--resume` fail at once instead of being killed. Then one more resumed run,
/// stopped with SIGTERM, continues from where the last kill left the checkpoint.
#[test]
fn checkpoints_survive_kill_9_during_saves_and_resume_continues() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path().display();
    let out = run_isolated(
        &format!(
            "\"$LANDER\" sim --landers 4 --no-markers & sim=$!\n\
             trap 'kill $sim 2>/dev/null || true' EXIT\n\
             rows() {{ cat {d}/p.csv 2>/dev/null | wc -l; }}\n\
             for i in $(seq 50); do\n\
                 resume=''; [ -e {d}/p.safetensors ] && resume=--resume\n\
                 before=$(rows)\n\
                 {LEARN} --policy {d}/p --csv {d}/p.csv $resume > /dev/null 2> {d}/err-$i & learner=$!\n\
                 for _ in $(seq 1000); do [ $(rows) -gt $((before + 1)) ] && break; sleep 0.01; done\n\
                 sleep 0.0$((RANDOM % 10))\n\
                 kill -9 $learner 2>/dev/null || true\n\
                 status=0; wait $learner 2>/dev/null || status=$?\n\
                 mid_save=0; [ -e {d}/p.safetensors.tmp ] && mid_save=1\n\
                 echo \"$i $status $mid_save\" >> {d}/kills\n\
             done\n\
             cp {d}/p.safetensors {d}/after-kills.safetensors\n\
             {LEARN} --policy {d}/p --csv {d}/p.csv --resume > /dev/null 2> {d}/err-last & learner=$!\n\
             before=$(rows)\n\
             for _ in $(seq 1000); do [ $(rows) -gt $((before + 3)) ] && break; sleep 0.01; done\n\
             kill -TERM $learner\n\
             status=0; wait $learner || status=$?\n\
             echo RESULT \"{{\\\"last_status\\\": $status}}\""
        ),
        81,
    );
    let dir = tmp.path();
    let kills = std::fs::read_to_string(dir.join("kills")).unwrap();
    let mut mid_save = 0;
    for line in kills.lines() {
        let f: Vec<&str> = line.split(' ').collect();
        let err = std::fs::read_to_string(dir.join(format!("err-{}", f[0]))).unwrap_or_default();
        assert_eq!(f[1], "137", "run {} was not killed but ended: {err}", f[0]);
        mid_save += f[2].parse::<u32>().unwrap();
    }
    assert_eq!(kills.lines().count(), 50);
    // How many of the kills fell inside a save (between its temporary file's creation and
    // the rename); reported, not asserted: where they fall is up to the scheduler.
    eprintln!("{mid_save} of 50 kills interrupted a save");
    let r = result_json(&out);
    assert_eq!(r["last_status"], 0, "SIGTERM: {r}");
    let (_, after_kills) = checkpoint::load(&dir.join("after-kills")).unwrap();
    let (learner, last) = checkpoint::load(&dir.join("p")).unwrap();
    assert_eq!(learner.actor.kind, ActorKind::Categorical);
    assert!(
        after_kills.progress.updates >= 50,
        "{:?}",
        after_kills.progress
    );
    assert!(
        last.progress.updates > after_kills.progress.updates
            && last.progress.env_steps > after_kills.progress.env_steps,
        "the resumed run went on: {:?} after {:?}",
        last.progress,
        after_kills.progress
    );
}

/// SIGINT and SIGTERM: `lander learn` saves the last update's policy and exits 0 (and a
/// resumed run continues from it), `lander record` closes its bag, `lander sim` exits 0.
#[test]
fn sigint_and_sigterm_end_learn_record_and_sim_cleanly() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path().display();
    let out = run_isolated(
        &format!(
            "\"$LANDER\" sim --landers 4 --no-markers & sim=$!\n\
             \"$LANDER\" record --landers 4 --out {d}/bag > {d}/record.txt 2>&1 & record=$!\n\
             trap 'kill $sim $record 2>/dev/null || true' EXIT\n\
             rows() {{ cat {d}/p.csv 2>/dev/null | wc -l; }}\n\
             stop() {{\n\
                 before=$(rows)\n\
                 for _ in $(seq 1000); do [ $(rows) -gt $((before + 3)) ] && break; sleep 0.01; done\n\
                 kill -$1 $learner; status=0; wait $learner || status=$?\n\
             }}\n\
             {LEARN} --policy {d}/p --csv {d}/p.csv > {d}/int.txt 2>&1 & learner=$!\n\
             stop INT; int=$status\n\
             cp {d}/p.safetensors {d}/after-int.safetensors\n\
             {LEARN} --policy {d}/p --csv {d}/p.csv --resume > {d}/term.txt 2>&1 & learner=$!\n\
             stop TERM; term=$status\n\
             kill -TERM $record; record_status=0; wait $record || record_status=$?\n\
             kill -TERM $sim; sim_status=0; wait $sim || sim_status=$?\n\
             echo RESULT \"{{\\\"int\\\": $int, \\\"term\\\": $term, \\\"record\\\": $record_status, \\\"sim\\\": $sim_status}}\""
        ),
        82,
    );
    let r = result_json(&out);
    let dir = tmp.path();
    let log = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap_or_default();
    assert_eq!(r["int"], 0, "{}", log("int.txt"));
    assert_eq!(r["term"], 0, "{}", log("term.txt"));
    assert_eq!(r["record"], 0, "{}", log("record.txt"));
    assert_eq!(r["sim"], 0, "{r}");
    let (_, after_int) = checkpoint::load(&dir.join("after-int")).unwrap();
    let (_, after_term) = checkpoint::load(&dir.join("p")).unwrap();
    assert!(after_int.progress.updates >= 2, "{:?}", after_int.progress);
    assert!(after_term.progress.updates > after_int.progress.updates);
    // The CSV has a row for every update the checkpoint counts: nothing logged was lost.
    let rows = log("p.csv").lines().count() as u64 - 1;
    assert!(rows >= after_term.progress.updates, "{rows} rows");
    // The bag was closed: renamed from its .partial folder, and readable.
    assert!(!dir.join("bag.partial").exists());
    let demos =
        lander::ros::bags::reader::read_demos(&dir.join("bag"), ActorKind::Categorical).unwrap();
    assert!(!demos.observations.is_empty());
}

/// A flood (issue 13): an rclpy node commands one lander of a sim process as fast as it can
/// publish (up to 20k/s) for 5 s while the learner trains on the other. The sim's memory
/// stays bounded, the flood is refused and counted, training goes on, both exit cleanly.
#[test]
fn a_flood_at_one_lander_leaves_the_sim_bounded_and_the_other_training() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path().display();
    let out = run_isolated(
        &format!(
            "\"$LANDER\" sim --landers 2 --no-markers & sim=$!\n\
             trap 'kill $sim 2>/dev/null || true' EXIT\n\
             rss() {{ awk '/^VmRSS/ {{print $2}}' /proc/$sim/status; }}\n\
             rows() {{ cat {d}/p.csv 2>/dev/null | wc -l; }}\n\
             \"$LANDER\" learn --namespace /lander_1 --total-steps 100000000 --steps-per-batch 1000 \
                 --eval-every 0 --quiet --policy {d}/p --csv {d}/p.csv > {d}/learn.txt 2>&1 & learner=$!\n\
             for _ in $(seq 1000); do [ $(rows) -gt 3 ] && break; sleep 0.01; done\n\
             rss_before=$(rss); rows_before=$(rows)\n\
             (cd \"$INTEROP\" && timeout 60 \"$PY\" flood.py /lander_0 5 20000 > {d}/flood.txt)\n\
             rss_after=$(rss); rows_after=$(rows)\n\
             kill -TERM $learner; learner_status=0; wait $learner || learner_status=$?\n\
             kill -TERM $sim; sim_status=0; wait $sim || sim_status=$?\n\
             echo RESULT \"{{\\\"rss_before\\\": $rss_before, \\\"rss_after\\\": $rss_after, \
                 \\\"rows_before\\\": $rows_before, \\\"rows_after\\\": $rows_after, \
                 \\\"learner\\\": $learner_status, \\\"sim\\\": $sim_status}}\""
        ),
        83,
    );
    let r = result_json(&out);
    let dir = tmp.path();
    let flood = result_json(&std::fs::read_to_string(dir.join("flood.txt")).unwrap());
    eprintln!("flood: {flood}; sim and training: {r}");
    assert_eq!(r["learner"], 0, "{r}");
    assert_eq!(r["sim"], 0, "{r}");
    let sent = flood["sent"].as_u64().unwrap();
    assert!(sent > 5_000, "{flood}");
    // Best effort: what the sim's socket could not take is dropped before it; the rest is
    // refused and counted.
    assert!(flood["refused"].as_u64().unwrap() > 1_000, "{flood}");
    let (before, after) = (
        r["rss_before"].as_u64().unwrap(),
        r["rss_after"].as_u64().unwrap(),
    );
    assert!(after < before + 50_000, "sim RSS {before} kB -> {after} kB");
    assert!(
        r["rows_after"].as_u64().unwrap() > r["rows_before"].as_u64().unwrap() + 2,
        "the other lander trained on: {r}"
    );
}

/// The sims' counters (sim_counters.py): every command the sims took answered the state
/// it was paired with. Nothing was refused but the repeats of an answered command (a resend
/// after a lost or late datagram), which are answered again.
fn assert_every_command_paired(c: &serde_json::Value) {
    for refused in [
        "rejected_future",
        "rejected_other_episode",
        "rejected_invalid_action",
        "rejected_malformed",
    ] {
        assert_eq!(c[refused], 0, "{c}");
    }
    assert_eq!(c["rejected_stale"], c["commands_repeated"], "{c}");
}

/// Two hosts and a cut link (issue 13): the sim in this test's namespace, the learner in a
/// second one, joined by a veth pair with addresses of their own (10.77.0.1 and .2) inside
/// the test's private namespace, discovery over the subnet. Training works over the link;
/// the link is cut for 10 s mid-training and restored: neither process crashes, the learner
/// says within about a second that the landers went silent and within 2 s of the link's
/// return that they are back, training goes on, no command is refused across the gap (the
/// sims' counters), and SIGTERM still ends it with a checkpoint of its last update.
#[test]
fn training_over_a_link_survives_a_10_s_cut() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path().display();
    let out = run_isolated(
        &format!(
            "if [ \"$(ip -o link | wc -l)\" != 1 ]; then echo 'RESULT \"skipped: not in a private network namespace\"'; exit 0; fi\n\
             unshare --net sleep 600 & host_b=$!\n\
             sim='' learner=''\n\
             trap 'kill $host_b $sim $learner 2>/dev/null || true' EXIT\n\
             sleep 0.2\n\
             ip link add lander_a type veth peer name lander_b\n\
             ip link set lander_b netns $host_b\n\
             ip addr add 10.77.0.1/24 dev lander_a; ip link set lander_a up\n\
             nsenter -t $host_b -n sh -c 'ip link set lo up; ip addr add 10.77.0.2/24 dev lander_b; ip link set lander_b up'\n\
             export ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET\n\
             \"$LANDER\" sim --landers 4 --no-markers > {d}/sim.txt 2>&1 & sim=$!\n\
             stamp() {{ while IFS= read -r line; do echo \"$(date +%s.%N) $line\"; done; }}\n\
             mkfifo {d}/learn.fifo; stamp < {d}/learn.fifo > {d}/learn.txt &\n\
             nsenter -t $host_b -n \"$LANDER\" learn --landers 4 --total-steps 100000000 --steps-per-batch 1000 \
                 --eval-every 0 --quiet --policy {d}/p --csv {d}/p.csv > {d}/learn.fifo 2>&1 & learner=$!\n\
             rows() {{ cat {d}/p.csv 2>/dev/null | wc -l; }}\n\
             for _ in $(seq 3000); do [ $(rows) -gt 3 ] && break; sleep 0.01; done\n\
             before_cut=$(rows)\n\
             cut=$(date +%s.%N); ip link set lander_a down\n\
             sleep 10\n\
             during_cut=$(rows)\n\
             restored=$(date +%s.%N); ip link set lander_a up\n\
             for _ in $(seq 3000); do [ $(rows) -gt $((during_cut + 3)) ] && break; sleep 0.01; done\n\
             after=$(rows)\n\
             kill -TERM $learner; learner_status=0; wait $learner || learner_status=$?\n\
             sleep 0.6  # a sim_status after the last command\n\
             (cd \"$INTEROP\" && timeout 60 \"$PY\" sim_counters.py /lander 4 > {d}/counters.txt)\n\
             alive=0; kill -0 $sim && alive=1\n\
             kill -TERM $sim; sim_status=0; wait $sim || sim_status=$?\n\
             echo RESULT \"{{\\\"cut\\\": $cut, \\\"restored\\\": $restored, \\\"before_cut\\\": $before_cut, \
                 \\\"during_cut\\\": $during_cut, \\\"after\\\": $after, \\\"sim_alive\\\": $alive, \\\"sim\\\": $sim_status, \\\"learner\\\": $learner_status}}\""
        ),
        84,
    );
    let r = result_json(&out);
    if r.is_string() {
        eprintln!("{r}");
        return;
    }
    let dir = tmp.path();
    let learn = std::fs::read_to_string(dir.join("learn.txt")).unwrap();
    common::assert_survived_cut(&learn, &r, 2.0);
    assert_eq!(r["sim"], 0, "{r}");
    let rows = |k: &str| r[k].as_u64().unwrap();
    let (_, saved) = checkpoint::load(&dir.join("p")).unwrap();
    assert!(
        saved.progress.updates >= rows("after") - 1,
        "{:?}",
        saved.progress
    );
    let c = result_json(&std::fs::read_to_string(dir.join("counters.txt")).unwrap());
    assert_every_command_paired(&c);
    assert!(c["commands_applied"].as_u64().unwrap() > 1000, "{c}");
}

/// A slow, lossy link (issue 13): the same two hosts joined instead through
/// `launch_scripts/lossy_link.py`, which holds every frame 5 ms and drops 2% of them each way
/// (netem's `delay 5ms loss 2%`; this kernel has no sch_netem). Lock-step training still
/// completes and checkpoints; frames were really lost; every command the sim took answered
/// the state it was paired with.
#[test]
fn training_completes_over_a_link_with_5_ms_delay_and_2_percent_loss() {
    let tmp = tempfile::tempdir().unwrap();
    let out = run_isolated(
        &format!(
            "if [ \"$(ip -o link | wc -l)\" != 1 ]; then echo 'RESULT \"skipped: not in a private network namespace\"'; exit 0; fi\n\
             if [ ! -c /dev/net/tun ]; then echo 'RESULT \"skipped: no /dev/net/tun for the TAP devices\"'; exit 0; fi\n\
             bash {}/launch_scripts/over_link.sh 2000 5 0.02 {}",
            env!("CARGO_MANIFEST_DIR"),
            tmp.path().display()
        ),
        85,
    );
    let r = result_json(&out);
    if r.is_string() {
        eprintln!("{r}");
        return;
    }
    eprintln!("{r}");
    assert_eq!(r["learner"], 0, "{r}");
    assert!(r["steps"].as_u64().unwrap() >= 2000, "{r}");
    let link = &r["link"];
    for way in ["a_to_b", "b_to_a"] {
        assert!(link[way]["forwarded"].as_u64().unwrap() > 500, "{r}");
        assert!(link[way]["dropped"].as_u64().unwrap() > 0, "{r}");
    }
    let c = &r["sim"];
    assert_every_command_paired(c);
    let (_, saved) = checkpoint::load(&tmp.path().join("p")).unwrap();
    assert!(saved.progress.env_steps >= 2000, "{:?}", saved.progress);
}
