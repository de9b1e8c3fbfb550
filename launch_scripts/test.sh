#!/usr/bin/env bash
# Sets up a fresh machine (launch_scripts/setup.sh), then runs every check CI runs: the
# set-up with another CPython (check-pythons.sh), formatting, clippy with warnings as
# errors, and all unit and integration tests.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
bash launch_scripts/setup.sh
bash launch_scripts/check-pythons.sh
cargo fmt --check
cargo clippy --release --all-targets -- -D warnings
cargo test --release
