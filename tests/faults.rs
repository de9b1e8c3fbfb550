//! Faults a long training run meets: the learner killed (`kill -9`) at random moments while
//! it checkpoints, and SIGINT / SIGTERM to the learner, the sim and the recorder. Each test
//! in its own network namespace and DDS domain.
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
    let demos = lander::ros::bag::read_demos(&dir.join("bag"), ActorKind::Categorical).unwrap();
    assert!(!demos.observations.is_empty());
}
