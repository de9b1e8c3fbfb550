# Sourced by the scripts that run Gymnasium's own Box2D LunarLander-v3 (bench-gym.sh,
# record-gymnasium.sh). `gymnasium_venv ROOT` creates, once, a throwaway venv with PyPI's
# gymnasium==1.4.0, box2d==2.3.10 and pygame (for the import) in ROOT/.build, and prints its
# path. Not the project's venv: neither the tests nor the nodes need Box2D.
gymnasium_venv() {
    local venv="$1/.build/venv-gymnasium-box2d"
    if [ ! -e "$venv/.ready" ]; then
        echo "installing gymnasium==1.4.0 and box2d==2.3.10 into $venv" >&2
        rm -rf "$venv"
        python3 -m venv "$venv"
        "$venv/bin/pip" install --quiet gymnasium==1.4.0 box2d==2.3.10 pygame >&2
        touch "$venv/.ready"
    fi
    echo "$venv"
}
