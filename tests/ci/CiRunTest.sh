#!/usr/bin/env bash
# The test of .ci/run itself: the failure of any of its steps must make it exit non-zero, and no
# step after the failed one may run.
#   1. Each step in turn fails, in a copy of .ci/run whose steps are stand-ins that say they ran
#      (scripts/setup.sh, scripts/format.sh, ctest, scripts/sanitize.sh, scripts/fuzz.sh); a test
#      run that passes but skips a test (the README's run or the sanitizer run), finds no tests,
#      or leaves no report fails it too. With no step failing, every step runs, in order, and the run passes.
#   2. A deliberately broken build: a copy of the repository with a compile error in a header
#      that every library includes, run through the real scripts/setup.sh (which installs
#      nothing when the README's set-up has run). The build must fail and the run with it; the
#      sanitizer and fuzzing steps (stand-ins) must not run.
# Usage: CiRunTest.sh SOURCE_DIR WORK_DIR (a folder of the build tree: what a killed run leaves
# behind stays there).
set -uo pipefail

source_dir=$(cd "$1" && pwd)
mkdir -p "$2"
work=$(mktemp -d "$2/run.XXXXXX")
trap 'rm -rf "$work"' EXIT
failures=0

fail() {
    echo "CiRunTest: FAILED: $*"
    failures=$((failures + 1))
}

# A stand-in step: records its name in steps.log and exits with the code that
# $work/<case>/exit-<name> holds (0 without one).
write_stand_in() {
    local path=$1 name=$2
    mkdir -p "$(dirname "$path")"
    cat >"$path" <<EOF
#!/usr/bin/env bash
root=\$(cd "\$(dirname "\$0")/.." && pwd)
echo $name >>"\$root/steps.log"
code=0
[ -f "\$root/exit-$name" ] && code=\$(cat "\$root/exit-$name")
exit "\$code"
EOF
    chmod +x "$path"
}

# A stand-in for ctest: records that it ran and writes the JUnit report .ci/run reads: one test
# that ran, or one skipped, no test at all, or no report, as the case asks.
write_fake_ctest() {
    local root=$1
    mkdir -p "$root/ctest-bin"
    cat >"$root/ctest-bin/ctest" <<'EOF'
#!/usr/bin/env bash
root=$(cd "$(dirname "$0")/.." && pwd)
echo ctest >>"$root/steps.log"
# The folder of --test-dir and the report's name of --output-junit, as ctest takes them.
dir=. report=
while (($#)); do
    case $1 in
    --test-dir) dir=$2; shift ;;
    --output-junit) report=$2; shift ;;
    esac
    shift
done
if [ -n "$report" ] && [ ! -f "$root/no-report" ]; then
    mkdir -p "$dir"
    if [ -f "$root/no-tests" ]; then
        printf '<testsuite tests="0">\n</testsuite>\n' >"$dir/$report"
    else
        status=run
        [ -f "$root/skip-a-test" ] && status=notrun
        printf '<testsuite>\n\t<testcase name="A.Test" classname="A.Test" time="0" status="%s">\n\t</testcase>\n</testsuite>\n' \
            "$status" >"$dir/$report"
    fi
fi
code=0
[ -f "$root/exit-ctest" ] && code=$(cat "$root/exit-ctest")
exit "$code"
EOF
    chmod +x "$root/ctest-bin/ctest"
}

# One case of part 1: .ci/run with stand-ins; prints the steps that ran, returns its exit code.
run_stand_in_case() {
    local root=$1
    mkdir -p "$root/.ci" "$root/scripts"
    cp "$source_dir/.ci/run" "$root/.ci/run"
    for step in setup format sanitize fuzz; do write_stand_in "$root/scripts/$step.sh" "$step"; done
    write_fake_ctest "$root"
    # The stand-in for sanitize.sh runs no ctest: its report is put where the real script
    # writes it, with a skipped test when the case asks for one.
    mkdir -p "$root/build-asan"
    local status=run
    [ -f "$root/sanitizer-skips" ] && status=notrun
    printf '<testsuite>\n\t<testcase name="B.Test" classname="B.Test" time="0" status="%s">\n\t</testcase>\n</testsuite>\n' \
        "$status" >"$root/build-asan/ctest-junit.xml"
    : >"$root/steps.log"
    local code=0
    (cd "$root" && PATH="$root/ctest-bin:$PATH" bash .ci/run >"$root/out.log" 2>&1) || code=$?
    return "$code"
}

expect_case() {
    local name=$1 expected_steps=$2 must_fail=$3 root=$work/$1 code=0
    mkdir -p "$root"
    case $name in
    setup-fails) echo 1 >"$root/exit-setup" ;;
    format-fails) echo 1 >"$root/exit-format" ;;
    ctest-fails) echo 8 >"$root/exit-ctest" ;;
    ctest-skips) touch "$root/skip-a-test" ;;
    ctest-finds-no-tests) touch "$root/no-tests" ;;
    ctest-writes-no-report) touch "$root/no-report" ;;
    sanitizer-run-skips) touch "$root/sanitizer-skips" ;;
    sanitize-fails) echo 1 >"$root/exit-sanitize" ;;
    fuzz-fails) echo 1 >"$root/exit-fuzz" ;;
    esac
    run_stand_in_case "$root" || code=$?
    local steps
    steps=$(tr '\n' ' ' <"$root/steps.log" | sed 's/ $//')
    if [ "$must_fail" = yes ] && [ "$code" -eq 0 ]; then
        fail "$name: .ci/run exited 0; steps that ran: $steps"
    elif [ "$must_fail" = no ] && [ "$code" -ne 0 ]; then
        fail "$name: .ci/run exited $code; output:"
        sed 's/^/    /' "$root/out.log"
    fi
    if [ "$steps" != "$expected_steps" ]; then
        fail "$name: steps that ran: '$steps', expected '$expected_steps'"
    else
        echo "CiRunTest: $name: exit $code, steps: $steps"
    fi
}

expect_case all-pass "setup format ctest sanitize fuzz" no
expect_case setup-fails "setup" yes
expect_case format-fails "setup format" yes
expect_case ctest-fails "setup format ctest" yes
expect_case ctest-skips "setup format ctest" yes
expect_case ctest-finds-no-tests "setup format ctest" yes
expect_case ctest-writes-no-report "setup format ctest" yes
expect_case sanitizer-run-skips "setup format ctest sanitize" yes
expect_case sanitize-fails "setup format ctest sanitize" yes
expect_case fuzz-fails "setup format ctest sanitize fuzz" yes

# Part 2: the repository's own files (tracked, and untracked ones git does not ignore), so that
# the change under test is what is built.
broken=$work/broken
mkdir -p "$broken"
if git -C "$source_dir" rev-parse --is-inside-work-tree >/dev/null 2>&1; then
    (cd "$source_dir" && git ls-files -co --exclude-standard -z |
        while IFS= read -r -d '' file; do [ -e "$file" ] && printf '%s\0' "$file"; done |
        xargs -0 cp --parents -t "$broken")
else
    tar -C "$source_dir" --exclude='./build*' --exclude='./out' -cf - . | tar -C "$broken" -xf -
fi
header=$broken/core/include/volclip/core/Error.h
[ -f "$header" ] || { fail "no $header to break"; exit 1; }
echo '#error "a deliberately broken build (tests/ci/CiRunTest.sh)"' >>"$header"
for step in format sanitize fuzz; do write_stand_in "$broken/scripts/$step.sh" "$step"; done
write_fake_ctest "$broken"
: >"$broken/steps.log"
start=$SECONDS
code=0
(cd "$broken" && PATH="$broken/ctest-bin:$PATH" bash .ci/run >"$broken/out.log" 2>&1) || code=$?
steps=$(tr '\n' ' ' <"$broken/steps.log" | sed 's/ $//')
echo "CiRunTest: broken build: exit $code after $((SECONDS - start)) s, later steps that ran: '${steps}'"
if [ "$code" -eq 0 ]; then
    fail "broken build: .ci/run exited 0"
fi
if ! grep -q 'deliberately broken build' "$broken/out.log"; then
    fail "broken build: the compile error is not in the run's output:"
    tail -n 30 "$broken/out.log" | sed 's/^/    /'
fi
if [ -n "$steps" ]; then
    fail "broken build: steps ran after the build failed: $steps"
fi

if ((failures)); then
    echo "CiRunTest: $failures failure(s)"
    exit 1
fi
echo "CiRunTest: passed"
