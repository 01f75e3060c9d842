#!/usr/bin/env bash
# Install the Debian 12 packages volclip needs (only those missing), then configure and build
# Release with Ninja into build/. Safe to run again: it only does what is left to do.
set -euo pipefail
cd "$(dirname "$0")/.."

source scripts/packages.sh
install_missing "${volclip_packages[@]}"

werror=OFF
if [ "${CI:-}" = "true" ]; then werror=ON; fi
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DVOLCLIP_WERROR="$werror"
cmake --build build --parallel "$(nproc)"
