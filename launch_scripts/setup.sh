#!/usr/bin/env bash
# Idempotent set-up for a fresh machine: installs what the build and the tests need into
# git-ignored folders of this checkout. Nothing needs to be exported by hand afterwards:
# .cargo/config.toml points torch-sys at .libtorch, and build.rs bakes an rpath into binaries.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"

say() { printf 'setup: %s\n' "$*" >&2; }
need() {
    command -v "$1" >/dev/null 2>&1 || { say "missing prerequisite '$1': $2"; exit 1; }
}
need python3 "install CPython 3.11 with pip (Debian: apt-get install python3 python3-pip python3-venv)"
need cc "install a C compiler (Debian: apt-get install build-essential)"
need c++ "install a C++ compiler (Debian: apt-get install g++)"
need cargo "install the Rust toolchain with rustup"
python3 -m pip --version >/dev/null 2>&1 || { say "missing prerequisite: pip for python3 (python3 -m ensurepip)"; exit 1; }

# --- libtorch 2.13.0 (what tch 0.26 expects), CPU half of PyPI's torch wheel -----------------
# download.pytorch.org is not always reachable; the PyPI wheel carries the same libraries.
torch_dir="$root/.libtorch/torch"
if [ "$(cat "$torch_dir/build-version" 2>/dev/null)" != "2.13.0" ] || [ ! -e "$torch_dir/lib/libtorch_cpu.so" ]; then
    say "installing libtorch 2.13.0 from PyPI's torch wheel into .libtorch (~540 MB download)"
    rm -rf "$root/.libtorch"
    python3 -m pip install --quiet --no-deps --no-compile --target "$root/.libtorch" \
        torch==2.13.0 nvidia-cuda-runtime==13.0.96 nvidia-cuda-cupti==13.0.85
    # The CUDA half: torch-sys links torch_cuda whenever it exists, and its cuBLAS/cuDNN
    # dependencies are not in these wheels.
    (cd "$torch_dir/lib" && rm -f libtorch_cuda.so libtorch_cuda_linalg.so libc10_cuda.so \
        libtorch_nvshmem.so libcaffe2_nvrtc.so libtorch_python.so)
    # libtorch.so only pulls in libtorch_cuda.so, but torch-sys always passes -ltorch:
    # an empty library with that soname satisfies the linker and the loader.
    echo 'void lander_cpu_only(void){}' | cc -x c -shared -fPIC -Wl,-soname,libtorch.so \
        -o "$torch_dir/lib/libtorch.so" -
    # The wheel's CUDA runtime libraries must sit where libtorch_cpu.so's loader finds them.
    for lib in "$root"/.libtorch/nvidia/cu13/lib/*.so* "$root"/.libtorch/nvidia/*/lib/*.so*; do
        [ -e "$lib" ] && ln -sf "$lib" "$torch_dir/lib/"
    done
    echo 2.13.0 >"$torch_dir/build-version"
    # Drop what the build never reads (Python sources, headers of other projects stay).
    rm -rf "$root/.libtorch/torch/_inductor" "$root/.libtorch/torch/testing" "$root/.libtorch/bin"
fi
say "libtorch ready in .libtorch/torch"
