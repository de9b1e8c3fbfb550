#!/usr/bin/env bash
# Gymnasium's RecordVideo over the topics: lander_gym's env with render_mode="rgb_array" over
# a sim node, wrapped in RecordVideo, flies Gymnasium's heuristic on seed SEED and writes an
# MP4 to OUT_DIR; then the video is read back and compared with `lander render --heuristic`'s
# GIF of the same seed, frame by frame. RecordVideo's moviepy (with its ffmpeg) comes from
# PyPI into a throwaway folder (.build/moviepy), on top of the project's venv. Prints one
# JSON line. Usage: launch_scripts/record-video.sh [SEED] [OUT_DIR]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
seed=${1:-3}
out=${2:-$root/.build/video}
bash launch_scripts/setup.sh >&2
cargo build --release >&2
# shellcheck source=launch_scripts/gymnasium_venv.sh
source launch_scripts/gymnasium_venv.sh
# Without its dependencies' dependencies: a second numpy would shadow the venv's.
moviepy=$(throwaway_target "$root" moviepy --no-deps 'moviepy>=2' imageio imageio-ffmpeg proglog \
    tqdm decorator python-dotenv pillow)
rm -rf "$out" && mkdir -p "$out"
target/release/lander render --heuristic --seed "$seed" --out "$out/render.gif" >/dev/null
# shellcheck source=launch_scripts/isolate.sh
source launch_scripts/isolate.sh
PYTHONPATH="$moviepy" isolated bash -c '
    set -euo pipefail
    target/release/lander sim --no-markers & sim=$!
    trap "kill $sim 2>/dev/null || true" EXIT
    .venv/bin/python launch_scripts/record_video.py "$1" "$2"
' record "$seed" "$out"
