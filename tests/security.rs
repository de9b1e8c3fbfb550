//! ROS 2 security (SROS2) over a real graph: keystores made by launch_scripts/keystore.sh,
//! a secured sim and learner, and everyone who may not steer a lander: an unsecured rclpy
//! participant, a learner whose certificate another CA signed, an enclave allowed only to
//! read states. Then the environment's mistakes: Enforce without the enclave, Permissive
//! without it, a corrupt permissions document, an expired certificate.
mod common;

use common::{result_json, run_isolated};

const KEYSTORE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/launch_scripts/keystore.sh");

/// Runs `script` isolated on `domain` in a fresh folder (`$d`, the working directory), with
/// `$ks` the keystore script; the folder and what the script printed.
fn in_a_folder(script: &str, domain: u16) -> (tempfile::TempDir, String) {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path().display();
    let out = run_isolated(
        &format!("d={d}; cd $d; ks=\"{KEYSTORE}\"\n{script}"),
        domain,
    );
    (tmp, out)
}

#[test]
fn a_secured_graph_trains_and_no_one_else_steers_or_listens() {
    let (tmp, out) = in_a_folder(
        "\
             bash $ks create ks && bash $ks enclave ks /lander/sim /lander/learner /lander/watcher\n\
             bash $ks permissions ks /lander/watcher --subscribe 'rt/lander_*/state' --subscribe 'rt/lander_*/sim_status'\n\
             bash $ks create other && bash $ks enclave other /lander/learner\n\
             export ROS_SECURITY_ENABLE=true ROS_SECURITY_STRATEGY=Enforce ROS_SECURITY_KEYSTORE=$d/ks\n\
             \"$LANDER\" sim --landers 2 --enclave /lander/sim 2> sim.err & sim=$!\n\
             trap 'kill $sim 2>/dev/null || true' EXIT\n\
             (cd \"$INTEROP\" && env -u ROS_SECURITY_ENABLE timeout 120 \"$PY\" unsecured_listener.py $d/ready $d/stop > $d/listener.txt) & listener=$!\n\
             for _ in $(seq 300); do [ -e ready ] && break; sleep 0.1; done\n\
             timeout 120 \"$LANDER\" learn --landers 2 --enclave /lander/learner --total-steps 2000 --max-steps 2000 \
                 --steps-per-batch 1000 --eval-every 0 --policy p --csv p.csv --serve-episodes 1 --quiet > learn.txt\n\
             s=0; ROS_SECURITY_KEYSTORE=$d/other timeout 5 \"$LANDER\" eval --policy p --landers 2 --episodes 2 \
                 --enclave /lander/learner > foreign.txt 2> foreign.err || s=$?; echo $s > foreign.status\n\
             s=0; timeout 5 \"$LANDER\" eval --policy p --landers 2 --episodes 2 --enclave /lander/watcher \
                 --interface per-lander > watcher.txt 2> watcher.err || s=$?; echo $s > watcher.status\n\
             timeout 30 \"$LANDER\" eval --policy p --landers 2 --episodes 2 --enclave /lander/learner > allowed.txt\n\
             touch stop; wait $listener\n\
             echo RESULT '{}'",
        94,
    );
    result_json(&out);
    let read = |f: &str| std::fs::read_to_string(tmp.path().join(f)).unwrap();
    // The secured pair trained, checkpointed and served.
    assert!(tmp.path().join("p.safetensors").exists());
    assert!(read("p.csv").lines().count() >= 3, "{}", read("p.csv"));
    assert!(
        read("learn.txt").contains("served"),
        "{}",
        read("learn.txt")
    );
    // Through the sim's batch endpoint, which a secured sim announces seconds late.
    assert!(
        read("learn.txt").contains("2 landers in 1 sim, through the batch endpoint"),
        "{}",
        read("learn.txt")
    );
    // The unsecured participant saw no writer, heard no state and reached no reader.
    let heard = result_json(&read("listener.txt"));
    assert_eq!(heard["states"], 0, "{heard}");
    assert_eq!(heard["command_readers"], 0, "{heard}");
    // Another CA's learner and the read-only enclave flew no episode; the allowed one did.
    assert_eq!(
        read("foreign.status").trim(),
        "124",
        "{}",
        read("foreign.err")
    );
    // The read-only enclave is refused a lander's reset and command endpoints before it
    // sends anything.
    let refused = read("watcher.err");
    assert!(!read("watcher.status").trim().starts_with('0'), "{refused}");
    assert!(
        refused.contains(
            "not allowed by security: Not allowed to create the topic rq/lander_0/resetRequest"
        ),
        "{refused}"
    );
    assert!(
        !read("watcher.txt").contains("mean_return"),
        "{}",
        read("watcher.txt")
    );
    assert!(
        read("allowed.txt").contains("mean_return"),
        "{}",
        read("allowed.txt")
    );
}

#[test]
fn security_mistakes_are_clear_errors_or_warnings() {
    let (tmp, out) = in_a_folder(
        "\
             bash $ks create ks && bash $ks enclave ks /good /corrupt\n\
             echo garbage > ks/enclaves/corrupt/permissions.p7s\n\
             # An expired identity, signed by the keystore's CA.\n\
             mkdir -p ks/enclaves/expired ca && touch ca/index.txt\n\
             cp -P ks/enclaves/good/*.cert.pem ks/enclaves/good/governance.p7s ks/enclaves/expired/\n\
             openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:prime256v1 -out ks/enclaves/expired/key.pem 2>/dev/null\n\
             openssl req -new -key ks/enclaves/expired/key.pem -subj '/CN=\\/expired' -out expired.csr\n\
             printf '[ca]\\ndefault_ca=d\\n[d]\\ndatabase=ca/index.txt\\nnew_certs_dir=ca\\nserial=ca/serial\\npolicy=p\\ndefault_md=sha256\\n[p]\\ncommonName=supplied\\n' > ca.cnf\n\
             echo 01 > ca/serial\n\
             openssl ca -batch -config ca.cnf -cert ks/public/ca.cert.pem -keyfile ks/private/ca.key.pem \
                 -startdate 20200101000000Z -enddate 20200201000000Z -in expired.csr -out ks/enclaves/expired/cert.pem 2>/dev/null\n\
             cp ks/enclaves/good/permissions.p7s ks/enclaves/expired/\n\
             export ROS_SECURITY_ENABLE=true ROS_SECURITY_KEYSTORE=$d/ks\n\
             run() { name=$1; shift; s=0; timeout ${T:-10} \"$@\" > $name.out 2> $name.err || s=$?; echo $s > $name.status; }\n\
             ROS_SECURITY_STRATEGY=Enforce run missing \"$LANDER\" sim --enclave /nobody\n\
             ROS_SECURITY_STRATEGY=Enforce run nokeystore env -u ROS_SECURITY_KEYSTORE \"$LANDER\" sim\n\
             T=3 ROS_SECURITY_STRATEGY=Permissive run permissive \"$LANDER\" sim --enclave /nobody\n\
             ROS_SECURITY_STRATEGY=Enforce run corrupt \"$LANDER\" sim --enclave /corrupt\n\
             ROS_SECURITY_STRATEGY=Enforce run expired \"$LANDER\" sim --enclave /expired\n\
             ROS_SECURITY_STRATEGY=Enforce run override env ROS_SECURITY_ENCLAVE_OVERRIDE=/nobody \"$LANDER\" sim --enclave /good\n\
             echo RESULT '{}'",
        95,
    );
    result_json(&out);
    let read = |f: &str| std::fs::read_to_string(tmp.path().join(f)).unwrap();
    let ks = tmp.path().join("ks/enclaves");
    for (case, says) in [
        ("missing", ks.join("nobody").display().to_string()),
        ("nokeystore", "ROS_SECURITY_KEYSTORE is not set".into()),
        ("corrupt", ks.join("corrupt").display().to_string()),
        ("expired", ks.join("expired").display().to_string()),
        ("override", ks.join("nobody").display().to_string()),
    ] {
        let (status, err) = (
            read(&format!("{case}.status")),
            read(&format!("{case}.err")),
        );
        // A clear error, quickly: neither a panic nor the timeout.
        assert!(
            !["0", "124"].contains(&status.trim()),
            "{case}: {status} {err}"
        );
        assert!(err.contains(&says), "{case}: {err}");
        assert!(!err.contains("panicked"), "{case}: {err}");
    }
    // Permissive: a warning naming what is missing, then the sim runs (until the timeout).
    let err = read("permissive.err");
    assert!(err.contains("runs unsecured"), "{err}");
    assert!(
        err.contains(&ks.join("nobody").display().to_string()),
        "{err}"
    );
    assert_eq!(read("permissive.status").trim(), "124", "{err}");
}
