#!/usr/bin/env bash
# The unit tests of the libraries that read and turn input into scenes (io, segmentation,
# render core: tests/unit/io, tests/unit/segmentation, RenderCoreTest) built by GCC with
# AddressSanitizer and UndefinedBehaviorSanitizer into build-asan/ and run. Any sanitizer report
# fails its test, and so this script. The GL tests are left out for CI time (docs/robustness.md).
set -euo pipefail
cd "$(dirname "$0")/.."

source scripts/packages.sh
install_missing "${volclip_packages[@]}"

build=build-asan
start=$SECONDS
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=gcc \
    -DCMAKE_CXX_COMPILER=g++ -DVOLCLIP_SANITIZE=ON >/dev/null
# A build folder that git ignores by itself.
echo '*' >"$build/.gitignore"
cmake --build "$build" --target IoTest SegmentationTest RenderCoreTest --parallel "$(nproc)"
echo "sanitize: built in $((SECONDS - start)) s"

# halt_on_error: the first report ends the test. UBSan is built without recovery already.
export ASAN_OPTIONS=halt_on_error=1:strict_string_checks=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1

start=$SECONDS
# Only those three executables are built: the other tests' entries (NOT_BUILT) are left out.
ctest --test-dir "$build" --exclude-regex 'NOT_BUILT|GLTest' --output-on-failure -j2 --timeout 600
echo "sanitize: tested in $((SECONDS - start)) s"
