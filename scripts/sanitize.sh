#!/usr/bin/env bash
# The unit tests, GL unit tests included, built by GCC with AddressSanitizer and
# UndefinedBehaviorSanitizer into build-asan/ and run, the GL tests on llvmpipe where there is no
# GPU. Any sanitizer report, a leak included, fails its test, and so this script
# (docs/robustness.md).
set -euo pipefail
cd "$(dirname "$0")/.."

source scripts/packages.sh
install_missing "${volclip_packages[@]}"

build=build-asan
start=$SECONDS
# -O1 and line tables only (-g1): what the sanitizers' reports need (functions, files, lines),
# at about half the compile time of -O2 -g on the 2-core CI machine.
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=gcc \
    -DCMAKE_CXX_COMPILER=g++ -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DVOLCLIP_SANITIZE=ON >/dev/null
# A build folder that git ignores by itself.
echo '*' >"$build/.gitignore"
# Every unit test executable, GL tests included (the target unit-tests, tests/CMakeLists.txt);
# not the CLI tests, which run the release binary, nor CiRunTest. And the program, for a viewer
# session under Xvfb (below).
cmake --build "$build" --target unit-tests volclip --parallel "$(nproc)"
echo "sanitize: built in $((SECONDS - start)) s"

# halt_on_error: the first report ends the test. UBSan is built without recovery already.
# Leak checking is on (LeakSanitizer, ASan's default on Linux).
export ASAN_OPTIONS=halt_on_error=1:strict_string_checks=1:detect_leaks=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1

# The label must select tests of every unit test executable: a label lost on the way would
# leave a whole executable out of this run without a word.
selected=$(ctest --test-dir "$build" -N -V --label-regex '^unit$' |
    sed -n 's|.*Test command: [^ ]*/\([^/ ]*\) .*|\1|p; s|.*Test command: [^ ]*/\([^/ ]*\)$|\1|p' | sort -u)
while read -r executable; do
    if ! grep -qx "$executable" <<<"$selected"; then
        echo "sanitize: no test of $executable carries the label unit"
        exit 1
    fi
done <"$build/unit-test-executables.txt"
echo "sanitize: $(wc -l <"$build/unit-test-executables.txt") unit test executables"

start=$SECONDS
# The unit tests (label `unit`). Left out: the test of memory limits, which lowers RLIMIT_DATA,
# where AddressSanitizer's own allocations cannot run (it skips itself in this build, and CI
# counts a skip as a failure). No test found is an error, not a pass.
ctest --test-dir "$build" --label-regex '^unit$' \
    --exclude-regex 'DataLargerThanTheMemoryAllowedIsRefusedBeforeAllocating' \
    --no-tests=error --output-on-failure -j2 --output-junit ctest-junit.xml
echo "sanitize: tested in $((SECONDS - start)) s"

# The viewer's threads (the interface, the render thread, the worker, llvmpipe's): a scripted
# session with drags, a scene change during a drag and a quit while a frame renders
# (tests/viewer/threads-session.sh), first under AddressSanitizer and UndefinedBehaviorSanitizer,
# Mesa's driver kept loaded as for the GL tests (tests/CMakeLists.txt)...
start=$SECONDS
driver=$(ls /usr/lib/*/dri/swrast_dri.so 2>/dev/null | head -1)
VOLCLIP_SESSION_PRELOAD="$(g++ -print-file-name=libasan.so)${driver:+:$driver}" \
    bash tests/viewer/threads-session.sh "$build/bin/volclip" "$build/viewer-session"
echo "sanitize: viewer session (ASan, UBSan) in $((SECONDS - start)) s"

# ... then under ThreadSanitizer, with the viewer's tests (the session's worker: AppGLTest; the
# input queue: its suites in AppTest, tests/unit/app): any data race in volclip's code fails.
# Reports inside the uninstrumented libraries (Mesa's llvmpipe, VTK and TBB) are suppressed
# (tests/viewer/tsan.supp says why).
tsan=build-tsan
start=$SECONDS
cmake -S . -B "$tsan" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=gcc \
    -DCMAKE_CXX_COMPILER=g++ -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DVOLCLIP_TSAN=ON -DVOLCLIP_PYTHON=OFF \
    >/dev/null
echo '*' >"$tsan/.gitignore"
cmake --build "$tsan" --target volclip AppGLTest AppTest --parallel "$(nproc)"
echo "sanitize: ThreadSanitizer build in $((SECONDS - start)) s"
start=$SECONDS
export TSAN_OPTIONS="halt_on_error=1:suppressions=$PWD/tests/viewer/tsan.supp"
"$tsan/tests/AppTest" --gtest_filter='InputQueueTest.*:DragRenderSizeTest.*'
"$tsan/tests/AppGLTest"
bash tests/viewer/threads-session.sh "$tsan/bin/volclip" "$tsan/viewer-session"
echo "sanitize: ThreadSanitizer runs in $((SECONDS - start)) s"
