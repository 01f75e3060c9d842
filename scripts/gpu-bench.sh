#!/usr/bin/env bash
# The benchmarks on a machine with a GPU, in one run of at most 8 minutes, for
# docs/performance.md: `bench --clip`, `bench --table1 --compositor raycast` and the 360-frame
# movie (`bench --movie 360`: rendered alone and with H.264 encoding beside it) at 1024x1024
# (headless EGL on the GPU's device), and `bench --viewer` at 1024x1024 where a display renders
# on the GPU. Needs nothing beyond the README's set-up (the packages; it builds when needed, and
# installs nothing: such machines may have no network).
#
#   bash scripts/gpu-bench.sh OUTDIR
#
# OUTDIR gets gpu.txt (the GPU, its driver), each benchmark's table (.txt) and JSON, and
# summary.txt: the rows' frames per second, the GL renderer each ran on, and what could not run
# and why.
set -uo pipefail
out=${1:?usage: scripts/gpu-bench.sh OUTDIR}
cd "$(dirname "$0")/.."
mkdir -p "$out"
out=$(realpath "$out")
start=$SECONDS
summary=$out/summary.txt
: >"$summary"
note() { echo "$*" | tee -a "$summary"; }

if [ ! -x build/bin/volclip ]; then
    note "gpu-bench: building build/bin/volclip"
    cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DVOLCLIP_BUILD_TESTS=OFF \
        -DVOLCLIP_PYTHON=OFF >"$out/build.log" 2>&1 &&
        cmake --build build --target volclip --parallel "$(nproc)" >>"$out/build.log" 2>&1 ||
        { note "gpu-bench: the build failed (see build.log)"; exit 1; }
fi
volclip=build/bin/volclip

if command -v nvidia-smi >/dev/null 2>&1; then
    nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader >"$out/gpu.txt"
else
    echo "no nvidia-smi" >"$out/gpu.txt"
fi
note "gpu: $(cat "$out/gpu.txt")"

# One benchmark: NAME, a time limit (s), the bench flags.
run() {
    local name=$1 limit=$2
    shift 2
    local status=0
    timeout "$limit" "$volclip" bench "$@" --json "$out/$name.json" >"$out/$name.txt" \
        2>"$out/$name.err" || status=$?
    if [ "$status" -ne 0 ]; then
        note "$name: failed (exit $status): $(head -c 300 "$out/$name.err")"
        return
    fi
    /usr/bin/python3 - "$out/$name.json" "$name" >>"$summary" <<'PY'
import json, sys
data = json.load(open(sys.argv[1]))
print(f"{sys.argv[2]}: {data.get('machine', {}).get('gl_renderer', '?')}")
for row in data.get("rows", []):
    extra = f" ratio {row['ratio']:.3f}" if "ratio" in row else ""
    print(f"  {row['scene']:<28} {row.get('compositor', ''):<8} {row['size'][0]}x{row['size'][1]}"
          f"  {row['fps']:8.1f} fps{extra}")
PY
}

run clip 150 --clip --size 1024x1024 --no-vtk --frames 60
run table1 150 --table1 --compositor raycast --size 1024x1024 --no-vtk --frames 60
run movie 120 --movie 360 --size 1024x1024 --no-vtk --frames 60

# The viewer needs a window: Xvfb renders with Mesa's llvmpipe, not the GPU (the NVIDIA driver
# draws only on its own X server, and its EGL has no surface on Xvfb's). So bench --viewer runs
# here only on a display whose GL renderer is the GPU.
renderer=""
if [ -n "${DISPLAY:-}" ] && command -v glxinfo >/dev/null 2>&1; then
    renderer=$(glxinfo 2>/dev/null | sed -n 's/^OpenGL renderer string: //p')
fi
if [ -n "$renderer" ] && ! grep -qi "llvmpipe\|softpipe" <<<"$renderer"; then
    run viewer 150 --viewer --size 1024x1024
else
    note "viewer: not run: no display renders on the GPU here (DISPLAY='${DISPLAY:-}'," \
        "renderer '${renderer:-none}'); Xvfb would measure llvmpipe, not the GPU"
fi
note "gpu-bench: $((SECONDS - start)) s"
