#!/usr/bin/env bash
# Sets up a fresh machine (launch_scripts/setup.sh), then runs every check CI runs: the
# set-up with another CPython (check-pythons.sh), formatting, clippy with warnings as
# errors (on every target: there are no examples or benches), and all unit and integration
# tests. The project's venv (mostly downloads) is made beside the Rust build, which needs
# only libtorch, the other CPython's beside the tests; their logs are in .build/.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
bash launch_scripts/setup.sh rust
mkdir -p .build
bash launch_scripts/setup.sh python >.build/test-venvs.log 2>&1 &
venvs=$!
cargo fmt --check
# Clippy with warnings as errors, as the compiler of this package's own targets in the test
# build (what `cargo clippy` does in a check build): the dependencies are compiled once,
# where `cargo clippy` before the build type-checked all of them a second time.
export RUSTC_WORKSPACE_WRAPPER=clippy-driver CLIPPY_ARGS=-D__CLIPPY_HACKERY__warnings__CLIPPY_HACKERY__
cargo test --release --no-run --message-format=json-render-diagnostics >.build/test-build.json
if ! wait "$venvs"; then
    echo "test: setting up the venvs failed:" >&2
    cat .build/test-venvs.log >&2
    exit 1
fi
cat .build/test-venvs.log >&2
# The set-up with another CPython builds a venv the tests do not use: beside the tests,
# which mostly wait on their nodes, rather than beside the build, which is the long pole.
bash launch_scripts/check-pythons.sh >.build/check-pythons.log 2>&1 &
pythons=$!
# The test binaries, two at a time: most of their time goes on waiting for their nodes
# (discovery, lock-step rounds, a cut link), which a second binary fills. Tests that share
# the machine so already isolate themselves (a network namespace and a domain each). Each
# binary's output is printed whole when it ends, and kept in .build/tests/.
mkdir -p .build/tests
rm -f .build/tests/*
python3 -c '
import json, sys
for line in open(sys.argv[1]):
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m.get("executable") and m["profile"]["test"]:
        print(m["executable"])' .build/test-build.json >.build/tests/binaries
run_binary() {
    local log rc=0
    log=.build/tests/$(basename "$1").log
    "$1" >"$log" 2>&1 || rc=$?
    { echo "     Running $1"; cat "$log"; } | flock .build/tests/print cat
    [ "$rc" = 0 ] || { echo "$1" >>.build/tests/failed; return 1; }
}
export -f run_binary
# shellcheck disable=SC2016
if ! xargs -P 2 -I{} bash -c 'run_binary "$1"' _ {} <.build/tests/binaries; then
    echo "test: failed test binaries:" >&2
    cat .build/tests/failed >&2
    exit 1
fi
cargo test --release --doc
if ! wait "$pythons"; then
    echo "test: the set-up with another CPython failed:" >&2
    cat .build/check-pythons.log >&2
    exit 1
fi
cat .build/check-pythons.log >&2
