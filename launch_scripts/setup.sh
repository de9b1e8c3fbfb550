#!/usr/bin/env bash
# Idempotent set-up for a fresh machine: installs what the build and the tests need into
# git-ignored folders of this checkout. Nothing needs to be exported by hand afterwards:
# .cargo/config.toml points torch-sys at .libtorch, and build.rs bakes an rpath into binaries.
# PYTHON=... picks the interpreter (CPython 3.10 to 3.13; default python3); LANDER_VENV=...
# the venv's folder (default .venv). `setup.sh rust` sets up only what the Rust build needs
# (libtorch), `setup.sh python` only the venv; no argument: both.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"

say() { printf 'setup: %s\n' "$*" >&2; }
part=${1:-all}
case "$part" in
    all|rust|python) ;;
    *) say "unknown part '$part': setup.sh [rust|python]"; exit 2 ;;
esac
need() {
    command -v "$1" >/dev/null 2>&1 || { say "missing prerequisite '$1': $2"; exit 1; }
}
python=${PYTHON:-python3}
need "$python" "install CPython 3.10 to 3.13 with pip and venv (Debian: apt-get install python3 python3-pip python3-venv python3-dev), or set PYTHON"
need cc "install a C compiler (Debian: apt-get install build-essential)"
need c++ "install a C++ compiler (Debian: apt-get install g++)"
need openssl "install the openssl CLI, which launch_scripts/keystore.sh uses (Debian: apt-get install openssl)"
need pkg-config "install pkg-config, which finds OpenSSL for DDS Security (Debian: apt-get install pkg-config)"
pkg-config --exists openssl || { say "missing prerequisite: OpenSSL's headers, for DDS Security (Debian: apt-get install libssl-dev)"; exit 1; }
need cargo "install the Rust toolchain with rustup"
py_version=$("$python" -c 'import sys; print("%d.%d" % sys.version_info[:2]) if sys.implementation.name == "cpython" else print("not CPython")')
case "$py_version" in
    3.10|3.11|3.12|3.13) ;;
    *) say "$python is $py_version: the ROS 2 Kilted wheels need CPython 3.10 to 3.13 (install one, e.g. apt-get install python3.12, and set PYTHON=python3.12)"; exit 1 ;;
esac
"$python" -m pip --version >/dev/null 2>&1 || { say "missing prerequisite: pip for $python ($python -m ensurepip)"; exit 1; }
"$python" -c 'import venv, ensurepip' 2>/dev/null || { say "missing prerequisite: the venv module for $python (Debian: apt-get install python$py_version-venv)"; exit 1; }

# --- libtorch 2.13.0 (what tch 0.26 expects), CPU half of PyPI's torch wheel -----------------
# download.pytorch.org is not always reachable; the PyPI wheel carries the same libraries.
torch_dir="$root/.libtorch/torch"
if [ "$part" != python ] && { [ "$(cat "$torch_dir/build-version" 2>/dev/null)" != "2.13.0" ] || [ ! -e "$torch_dir/lib/libtorch_cpu.so" ]; }; then
    say "installing libtorch 2.13.0 from PyPI's torch wheel into .libtorch (~540 MB download)"
    rm -rf "$root/.libtorch"
    "$python" -m pip install --quiet --no-deps --no-compile --target "$root/.libtorch" \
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
[ "$part" = python ] || say "libtorch ready in .libtorch/torch"
[ "$part" != rust ] || exit 0

# --- Real ROS 2 (Kilted rclpy on Fast DDS, visualization_msgs) for the interop tests,
# Gymnasium, and in it lander_msgs and the lander_gym package ------------------------------
# PyPI's ros-kilted-* wheels need no ROS install; the build-tool wheels are not declared as
# dependencies, so they are listed here.
venv=${LANDER_VENV:-"$root/.venv"}
venv_wheels=('ros-kilted-rclpy[fastrtps]' ros-kilted-std-msgs ros-kilted-rosgraph-msgs
    ros-kilted-rosidl-default-generators ros-kilted-rosidl-core-generators ros-kilted-ament-cmake
    ros-kilted-ament-cmake-include-directories ros-kilted-ament-cmake-ros-core
    ros-kilted-ament-package ros-kilted-visualization-msgs ros-kilted-sensor-msgs catkin_pkg cmake rosbags safetensors
    gymnasium==1.4.0 tensorboard pillow eclipse-zenoh==1.10.2)
# The interpreter's exact version is part of the stamp: another interpreter rebuilds the venv.
py_full=$("$python" -c 'import sys; print(sys.version.split()[0])')
venv_stamp="$venv/.lander-ros-$( (printf '%s\n' "${venv_wheels[@]}"; echo "$py_full") | sha256sum | cut -c1-16)"
if [ ! -e "$venv_stamp" ]; then
    py_include=$("$python" -c 'import sysconfig; print(sysconfig.get_paths()["include"])')
    [ -e "$py_include/Python.h" ] || { say "missing prerequisite: Python headers in $py_include (Debian: apt-get install python$py_version-dev)"; exit 1; }
    say "installing rclpy (ROS 2 Kilted, Fast DDS) and the rosidl build tools for Python $py_full into $venv (~250 MB)"
    rm -rf "$venv"
    "$python" -m venv "$venv"
    "$venv/bin/pip" install --quiet "${venv_wheels[@]}"
    # The wheels' generator exports hard-code the include dirs of the machine that built them
    # (/opt/python/cpXY-cpXY/...), for whichever interpreter tag.
    numpy_include=$("$venv/bin/python" -c 'import numpy; print(numpy.get_include())')
    find "$venv/share" -name '*rosidl_generator_pyExport*.cmake' -print0 | xargs -0 sed -i -E \
        -e "s|/opt/python/cp3[0-9]+-cp3[0-9]+/include/python3\.[0-9]+|$py_include|g" \
        -e "s|/opt/python/cp3[0-9]+-cp3[0-9]+/lib/python3\.[0-9]+/site-packages/numpy/_core/include|$numpy_include|g"
    touch "$venv_stamp"
fi
build="$root/.build/msgs-$(basename "$venv")"
mkdir -p "$root/.build"
msgs_stamp="$venv/.lander-msgs-$(cat msgs/package.xml msgs/CMakeLists.txt msgs/msg/* msgs/srv/* | sha256sum | cut -c1-16)"
if [ ! -e "$msgs_stamp" ]; then
    say "building lander_msgs (msgs/) into $venv"
    rm -rf "$build" "$venv"/.lander-msgs-*
    AMENT_PREFIX_PATH="$venv" "$venv/bin/cmake" -S msgs -B "$build" -DCMAKE_PREFIX_PATH="$venv" \
        -DCMAKE_INSTALL_PREFIX="$venv" -DPython3_EXECUTABLE="$venv/bin/python" -DBUILD_TESTING=OFF >"$build.log" 2>&1 \
        && AMENT_PREFIX_PATH="$venv" "$venv/bin/cmake" --build "$build" -j 2 >>"$build.log" 2>&1 \
        && "$venv/bin/cmake" --install "$build" >>"$build.log" 2>&1 \
        || { say "building msgs/ failed; the log is $build.log"; tail -n 20 "$build.log" >&2; exit 1; }
    "$venv/bin/python" -c 'from lander_msgs.msg import LanderState, ThrustCommand; from lander_msgs.srv import Label, Reset' \
        || { say "lander_msgs built but does not import"; exit 1; }
    touch "$msgs_stamp"
fi
# Editable: python/ is what the venv imports, so a change there needs no reinstall.
gym_stamp="$venv/.lander-gym-$(sha256sum python/pyproject.toml | cut -c1-16)"
if [ ! -e "$gym_stamp" ]; then
    say "installing lander_gym (python/, editable) into $venv"
    rm -f "$venv"/.lander-gym-*
    "$venv/bin/pip" install --quiet --no-deps -e python \
        || { say "installing python/ (lander_gym) failed"; exit 1; }
    "$venv/bin/python" -c 'import lander_gym' || { say "lander_gym installed but does not import"; exit 1; }
    touch "$gym_stamp"
fi
say "rclpy, lander_msgs and lander_gym ready in $venv (Python $py_full)"
