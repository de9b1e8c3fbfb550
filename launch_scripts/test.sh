#!/usr/bin/env bash
# Sets up a fresh machine (launch_scripts/setup.sh), then runs every check CI runs: the
# set-up with another CPython (check-pythons.sh), formatting, clippy with warnings as
# errors, and all unit and integration tests. The venvs (mostly downloads) are made beside
# the Rust build, which needs only libtorch; their logs are in .build/.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
bash launch_scripts/setup.sh rust
mkdir -p .build
(bash launch_scripts/setup.sh python && bash launch_scripts/check-pythons.sh) >.build/test-venvs.log 2>&1 &
venvs=$!
cargo fmt --check
cargo clippy --release --all-targets -- -D warnings
cargo test --release --no-run
if ! wait "$venvs"; then
    echo "test: setting up the venvs failed:" >&2
    cat .build/test-venvs.log >&2
    exit 1
fi
cat .build/test-venvs.log >&2
cargo test --release
