#!/usr/bin/env bash
# Compare the frame rates of two volclip binaries on a machine whose speed changes from minute
# to minute: the two run `bench` at the same time, each on half the machine, so that a change of
# speed falls on both alike; which starts first alternates. Prints, per row of the bench, each
# pair's fps and the median of new/old.
#
#   bash scripts/compare-bench.sh OLD/bin/volclip NEW/bin/volclip [ROUNDS] -- BENCH ARGS...
#   bash scripts/compare-bench.sh /tmp/old/bin/volclip build/bin/volclip 8 -- --frames 30
#
# VTK's rows (--vs-vtk) cannot be compared so: two processes with VTK windows on one display
# abort. --no-vtk is added to the bench arguments.
set -euo pipefail
old=$(realpath "$1")
new=$(realpath "$2")
rounds=${3:-8}
shift 3
[ "${1:-}" = "--" ] && shift
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for round in $(seq 1 "$rounds"); do
    if [ $((round % 2)) = 1 ]; then order="old new"; else order="new old"; fi
    pids=()
    for which in $order; do
        binary=$old
        [ "$which" = new ] && binary=$new
        "$binary" bench "$@" --no-vtk --json "$out/$which-$round.json" >/dev/null 2>&1 &
        pids+=($!)
    done
    wait "${pids[@]}"
done
OUT=$out ROUNDS=$rounds python3 - <<'PY'
import json, os, statistics
out, rounds = os.environ["OUT"], int(os.environ["ROUNDS"])
rows = {}
for r in range(1, rounds + 1):
    old = json.load(open(f"{out}/old-{r}.json"))["rows"]
    new = json.load(open(f"{out}/new-{r}.json"))["rows"]
    for a, b in zip(old, new):
        rows.setdefault(a["scene"], []).append((a["fps"], b["fps"]))
for scene, pairs in rows.items():
    ratios = [b / a for a, b in pairs]
    print(f"{scene}: old {statistics.median(a for a, _ in pairs):.2f} fps, "
          f"new {statistics.median(b for _, b in pairs):.2f} fps, "
          f"median new/old {statistics.median(ratios):.3f}, "
          f"{sum(abs(x - 1) <= 0.01 for x in ratios)} of {len(ratios)} pairs within 1 %")
PY
