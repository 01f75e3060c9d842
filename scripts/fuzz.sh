#!/usr/bin/env bash
# Fuzz the readers (docs/robustness.md): install clang and libFuzzer when missing, build the
# harnesses of tests/fuzz into build-fuzz/ (clang, ASan + UBSan), and run each for
# FUZZ_SECONDS (default 60), two at a time. Exits non-zero when any of them finds a crash, a
# sanitizer report, a hang or a memory blow-up, and names the input that reproduces it.
# The corpora grow in build-fuzz/fuzz-corpus/ from run to run; seeds are in build-fuzz/fuzz-seeds/.
set -euo pipefail
cd "$(dirname "$0")/.."

source scripts/packages.sh
# libclang-rt-14-dev has libFuzzer (libclang_rt.fuzzer-x86_64.a); llvm-14 the symbolizer that
# puts file names and lines in the reports.
install_missing "${volclip_packages[@]}" clang libclang-rt-14-dev llvm-14

seconds=${FUZZ_SECONDS:-60}
parallel=${FUZZ_PARALLEL:-2}
build=build-fuzz

start=$SECONDS
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang \
    -DCMAKE_CXX_COMPILER=clang++ -DVOLCLIP_FUZZ=ON -DVOLCLIP_BUILD_TESTS=OFF >/dev/null
# A build folder that git ignores by itself.
echo '*' >"$build/.gitignore"
cmake --build "$build" --target fuzzers --parallel "$(nproc)"
echo "fuzz: built in $((SECONDS - start)) s"

# Fuzzer and the largest input it makes (bytes): a little above the largest seed; small inputs
# run faster, and every header and table format fits.
targets=(
    "NiftiFuzzer 4096"
    "NrrdFuzzer 4096"
    "MetaImageFuzzer 4096"
    "MghFuzzer 4096"
    "MeshFuzzer 4096"
    "SurfaceFuzzer 4096"
    "LabelTableFuzzer 8192"
    "PresetFuzzer 4096"
    "DicomFuzzer 12288"
)

symbolizer=/usr/lib/llvm-14/bin/llvm-symbolizer
if [ -x "$symbolizer" ]; then export ASAN_SYMBOLIZER_PATH=$symbolizer; fi
# Leaks inside GDCM's JPEG codecs on damaged streams are the library's (tests/fuzz/lsan.supp).
export LSAN_OPTIONS="suppressions=$PWD/tests/fuzz/lsan.supp:print_suppressions=0"
# A harness's input is at most a few KB: no reader needs 512 MB for one, so a single allocation
# above that is a header that was believed (libFuzzer reports it as a crash, malloc-limit).
# -timeout: one input taking 10 s is a hang. Leaks are reported too (LeakSanitizer).
fuzz_flags=(-max_total_time="$seconds" -rss_limit_mb=2048 -malloc_limit_mb=512 -timeout=10
    -use_value_profile=1 -print_final_stats=1)

logs=$build/fuzz-logs
rm -rf "$logs"
mkdir -p "$logs"

run_fuzzer() {
    local name=$1 max_len=$2
    local corpus=$build/fuzz-corpus/$name artifacts=$build/fuzz-artifacts/$name/
    mkdir -p "$corpus" "$artifacts"
    local status=0
    "$build/bin/$name" "${fuzz_flags[@]}" -max_len="$max_len" -artifact_prefix="$artifacts" \
        "$corpus" "$build/fuzz-seeds/$name" >"$logs/$name.log" 2>&1 || status=$?
    echo "$status" >"$logs/$name.status"
}

start=$SECONDS
echo "fuzz: ${#targets[@]} fuzzers, $seconds s each, $parallel at a time"
for target in "${targets[@]}"; do
    while (($(jobs -rp | wc -l) >= parallel)); do wait -n || true; done
    # shellcheck disable=SC2086 # name and max_len are two words on purpose
    run_fuzzer $target &
done
wait

failed=0
for target in "${targets[@]}"; do
    name=${target%% *}
    status=$(cat "$logs/$name.status")
    runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$logs/$name.log" | grep -o '[0-9]*$' || true)
    if [ "$status" = 0 ]; then
        echo "fuzz: $name: ok, ${runs:-?} inputs"
        continue
    fi
    failed=1
    echo "fuzz: $name FAILED (exit $status); the end of $logs/$name.log:"
    tail -n 60 "$logs/$name.log" | sed 's/^/    /'
    reproducer=$(grep -o 'Test unit written to .*' "$logs/$name.log" | tail -n 1 | cut -d' ' -f5-)
    if [ -n "$reproducer" ]; then
        echo "fuzz: $name: reproducer $reproducer"
        echo "fuzz: run it again with: $build/bin/$name $reproducer"
    fi
done
echo "fuzz: fuzzed in $((SECONDS - start)) s"
exit "$failed"
