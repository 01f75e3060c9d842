#!/usr/bin/env bash
# Install the Debian 12 packages volclip needs (only those missing), then configure and build
# Release with Ninja into build/. Safe to run again: it only does what is left to do.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
    cmake ninja-build g++ pkg-config zlib1g-dev
    libvtk9-dev libopenmesh-dev libglfw3-dev libglm-dev libopencv-dev libimgui-dev
    libepoxy-dev libegl-dev libgl-dev libegl1 libegl-mesa0 libgl1-mesa-dri
    nlohmann-json3-dev libcli11-dev libgtest-dev libbenchmark-dev
    xvfb xauth libxtst-dev mricron-data
)
missing=()
for package in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed" ||
        missing+=("$package")
done
if ((${#missing[@]})); then
    echo "setup: installing ${missing[*]}"
    sudo=""
    if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
    $sudo apt-get update -q
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

werror=OFF
if [ "${CI:-}" = "true" ]; then werror=ON; fi
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DVOLCLIP_WERROR="$werror"
cmake --build build --parallel "$(nproc)"
