#!/usr/bin/env bash
# Checks that setup.sh works with a CPython other than the default python3: builds msgs/
# into a throwaway venv with it and imports lander_msgs and lander_gym there, and that an unsupported
# interpreter is refused with a message. Skipped, saying why, where the machine has no
# other interpreter. Called by test.sh (CI).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
say() { printf 'check-pythons: %s\n' "$*" >&2; }
version() { "$1" -c 'import sys; print("%d.%d" % sys.version_info[:2])' 2>/dev/null; }
default=$(version python3)
# Interpreters on PATH, then pyenv's (its shims only answer for the selected version).
candidates=(python3.13 python3.12 python3.11 python3.10 python3.9)
if command -v pyenv >/dev/null 2>&1; then
    candidates+=("$(pyenv root)"/versions/3.*/bin/python)
fi
other="" unsupported=""
for c in "${candidates[@]}"; do
    v=$(version "$c") || continue
    case "$v" in
        "$default") ;;
        3.10|3.11|3.12|3.13) [ -n "$other" ] || other=$c ;;
        *) [ -n "$unsupported" ] || unsupported=$c ;;
    esac
done
if [ -n "$unsupported" ]; then
    if out=$(PYTHON=$unsupported bash launch_scripts/setup.sh 2>&1); then
        say "setup.sh accepted $unsupported ($(version "$unsupported"))"; exit 1
    fi
    grep -q "need CPython 3.10 to 3.13" <<<"$out" || { say "no clear refusal of $unsupported: $out"; exit 1; }
    say "$unsupported ($(version "$unsupported")) is refused: $out"
fi
if [ -z "$other" ]; then
    say "skipped: no CPython 3.10-3.13 other than python3 ($default) on this machine"
    exit 0
fi
venv="$root/.build/venv-check-$(version "$other")"
PYTHON=$other LANDER_VENV=$venv bash launch_scripts/setup.sh
"$venv/bin/python" -c 'import sys; from lander_msgs.msg import LanderState; from lander_msgs.srv import Reset; import lander_gym; print("check-pythons: lander_msgs and lander_gym import in Python", sys.version.split()[0])'
