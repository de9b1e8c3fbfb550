#!/usr/bin/env bash
# Sets up a fresh machine (launch_scripts/setup.sh), then runs every check CI runs: the
# set-up with another CPython (check-pythons.sh), formatting, clippy with warnings as
# errors (on every target: there are no examples or benches), and all unit and integration
# tests. The venvs (mostly downloads) are made beside the Rust build, which needs only
# libtorch; their logs are in .build/.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
bash launch_scripts/setup.sh rust
mkdir -p .build
(bash launch_scripts/setup.sh python && bash launch_scripts/check-pythons.sh) >.build/test-venvs.log 2>&1 &
venvs=$!
cargo fmt --check
# Clippy with warnings as errors, as the compiler of this package's own targets in the test
# build (what `cargo clippy` does in a check build): the dependencies are compiled once,
# where `cargo clippy` before the build type-checked all of them a second time.
export RUSTC_WORKSPACE_WRAPPER=clippy-driver CLIPPY_ARGS=-D__CLIPPY_HACKERY__warnings__CLIPPY_HACKERY__
cargo test --release --no-run
if ! wait "$venvs"; then
    echo "test: setting up the venvs failed:" >&2
    cat .build/test-venvs.log >&2
    exit 1
fi
cat .build/test-venvs.log >&2
cargo test --release
