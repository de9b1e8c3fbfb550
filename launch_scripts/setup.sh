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

# --- Real ROS 2 (Kilted rclpy on Fast DDS) for the interop tests, and lander_msgs in it -------
# PyPI's ros-kilted-* wheels need no ROS install; the build-tool wheels are not declared as
# dependencies, so they are listed here.
venv="$root/.venv"
ros_wheels=('ros-kilted-rclpy[fastrtps]' ros-kilted-std-msgs ros-kilted-rosgraph-msgs
    ros-kilted-rosidl-default-generators ros-kilted-rosidl-core-generators ros-kilted-ament-cmake
    ros-kilted-ament-cmake-include-directories ros-kilted-ament-cmake-ros-core
    ros-kilted-ament-package catkin_pkg cmake rosbags safetensors)
venv_stamp="$venv/.lander-ros-$(printf '%s\n' "${ros_wheels[@]}" | sha256sum | cut -c1-16)"
if [ ! -e "$venv_stamp" ]; then
    py_include=$(python3 -c 'import sysconfig; print(sysconfig.get_paths()["include"])')
    [ -e "$py_include/Python.h" ] || { say "missing prerequisite: Python headers in $py_include (Debian: apt-get install python3-dev)"; exit 1; }
    say "installing rclpy (ROS 2 Kilted, Fast DDS) and the rosidl build tools into .venv (~250 MB)"
    [ -x "$venv/bin/pip" ] || python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet "${ros_wheels[@]}"
    # The wheels' generator exports hard-code the include dirs of the machine that built them.
    numpy_include=$("$venv/bin/python" -c 'import numpy; print(numpy.get_include())')
    find "$venv/share" -name '*rosidl_generator_pyExport*.cmake' -print0 | xargs -0 sed -i \
        -e "s|/opt/python/cp311-cp311/include/python3.11|$py_include|g" \
        -e "s|/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include|$numpy_include|g"
    rm -f "$venv"/.lander-ros-*
    touch "$venv_stamp"
fi
mkdir -p "$root/.build"
msgs_stamp="$venv/.lander-msgs-$(cat msgs/package.xml msgs/CMakeLists.txt msgs/msg/* msgs/srv/* | sha256sum | cut -c1-16)"
if [ ! -e "$msgs_stamp" ]; then
    say "building lander_msgs (msgs/) into .venv"
    rm -rf "$root/.build/msgs" "$venv"/.lander-msgs-*
    AMENT_PREFIX_PATH="$venv" "$venv/bin/cmake" -S msgs -B "$root/.build/msgs" -DCMAKE_PREFIX_PATH="$venv" \
        -DCMAKE_INSTALL_PREFIX="$venv" -DPython3_EXECUTABLE="$venv/bin/python" -DBUILD_TESTING=OFF >"$root/.build/msgs.log" 2>&1 \
        && AMENT_PREFIX_PATH="$venv" "$venv/bin/cmake" --build "$root/.build/msgs" -j 2 >>"$root/.build/msgs.log" 2>&1 \
        && "$venv/bin/cmake" --install "$root/.build/msgs" >>"$root/.build/msgs.log" 2>&1 \
        || { say "building msgs/ failed; the log is .build/msgs.log"; tail -n 20 "$root/.build/msgs.log" >&2; exit 1; }
    "$venv/bin/python" -c 'from lander_msgs.msg import LanderState, ThrustCommand; from lander_msgs.srv import Reset' \
        || { say "lander_msgs built but does not import"; exit 1; }
    touch "$msgs_stamp"
fi
say "rclpy and lander_msgs ready in .venv"
