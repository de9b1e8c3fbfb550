#!/usr/bin/env bash
# Starts the sim node (/lander/sim) for your own ROS 2 tools on this host. Discovery stays on
# this machine unless you say otherwise (ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET). Every
# argument goes to `lander sim` (see `lander sim --help`), e.g. --mode real-time --continuous.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
export ROS_AUTOMATIC_DISCOVERY_RANGE=${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}
[ -x "$root/target/release/lander" ] || (cd "$root" && bash launch_scripts/setup.sh && cargo build --release)
exec "$root/target/release/lander" sim "$@"
