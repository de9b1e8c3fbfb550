# Sourced by the scripts that run Gymnasium's own Box2D LunarLander-v3 (bench-gym.sh,
# bench-sim.sh, compare-gymnasium.sh, record-gymnasium.sh, bench-sb3.sh) or PyPI packages
# beside the project's venv (record-video.sh). Throwaway venvs in ROOT/.build,
# made once; not the project's venv: neither the tests nor the nodes need Box2D or envpool.

# `throwaway_venv ROOT NAME PACKAGE...`: the venv ROOT/.build/NAME with PACKAGE... from
# PyPI; prints its path.
throwaway_venv() {
    local venv="$1/.build/$2"
    shift 2
    if [ ! -e "$venv/.ready" ]; then
        echo "installing $* into $venv" >&2
        rm -rf "$venv"
        python3 -m venv "$venv"
        "$venv/bin/pip" install --quiet "$@" >&2
        touch "$venv/.ready"
    fi
    echo "$venv"
}

# `throwaway_target ROOT NAME PIP_ARGS...`: PyPI packages installed by the project venv's pip
# into the folder ROOT/.build/NAME (once), to put on PYTHONPATH beside the venv (e.g.
# record-video.sh's moviepy, bench-sb3.sh's torch); prints its path.
throwaway_target() {
    local target="$1/.build/$2" pip="$1/.venv/bin/pip"
    shift 2
    if [ ! -e "$target/.ready" ]; then
        echo "installing $* into $target" >&2
        rm -rf "$target"
        "$pip" install --quiet --target "$target" "$@" >&2
        touch "$target/.ready"
    fi
    echo "$target"
}

# PyPI's gymnasium==1.4.0, box2d==2.3.10 and pygame (for the import).
gymnasium_venv() {
    throwaway_venv "$1" venv-gymnasium-box2d gymnasium==1.4.0 box2d==2.3.10 pygame
}

# PyPI's envpool (its C++ LunarLander-v3, for speed comparisons only; ~1 GB with the
# assets it pulls in).
envpool_venv() {
    throwaway_venv "$1" venv-envpool envpool
}
