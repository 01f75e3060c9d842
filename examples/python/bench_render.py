"""A benchmark of the Python module (a program, not a timed test).

(a) `scene.render` in a loop against `volclip bench` on the same scene in the same run: Colin27,
    `mr-default`, the camera orbiting 5 degrees a frame, at 512x512 by default. Both report the
    median frame time as frames per second; the runs alternate (Python, CLI, Python, CLI, ...)
    so that the drifts of a shared machine land on both; printed are the medians of the runs,
    their ratio, and the median of the ratios of each Python run to the CLI run after it.
    The issue's target: scene.render at 95 % or more of volclip bench's fps.
(b) `Volume.from_array` of a 181x217x181 uint8 array (Colin27's grid) in C order, as numpy
    makes arrays: the median of several runs in ms (target: under 50 ms); the same array in
    Fortran order (as nibabel gives NIfTI data) and as float32.

Run from the repository root after the README's set-up:

    PYTHONPATH=build/python /usr/bin/python3 examples/python/bench_render.py \
        [--frames 30] [--size 512] [--runs 3] [--array-runs 9] [--volclip build/bin/volclip]
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

import volclip

CH2 = "/usr/share/mricron/templates/ch2.nii.gz"


def python_fps(scene, frames, size, orbit):
    scene.render(size=size, azimuth=0)  # upload, shader compilation
    times = []
    for k in range(frames):
        start = time.perf_counter()
        scene.render(size=size, azimuth=(k + 1) * orbit)
        times.append(time.perf_counter() - start)
    return 1.0 / statistics.median(times)


def cli_fps(binary, volume, frames, size, orbit):
    with tempfile.TemporaryDirectory() as folder:
        report = os.path.join(folder, "bench.json")
        command = [binary, "bench", "--volume", volume, "--no-vtk", "--frames", str(frames),
                   "--size", f"{size[0]}x{size[1]}", "--orbit", str(orbit), "--json", report]
        subprocess.run(command, check=True, capture_output=True, text=True)
        with open(report) as f:
            rows = json.load(f)["rows"]
    (row,) = [r for r in rows if r["scene"] == "no-clip"]
    return float(row["fps"])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=30, help="timed frames per run (default 30)")
    parser.add_argument("--size", type=int, default=512, help="picture size, square (default 512)")
    parser.add_argument("--runs", type=int, default=3, help="runs of each, alternating (default 3)")
    parser.add_argument("--array-runs", type=int, default=9, help="runs of each from_array (default 9)")
    parser.add_argument("--orbit", type=float, default=5.0, help="azimuth step per frame (default 5, as bench)")
    parser.add_argument("--volume", default=CH2, help="the volume (default Colin27 of mricron-data)")
    parser.add_argument("--volclip", default=os.path.join("build", "bin", "volclip"), help="the volclip program")
    args = parser.parse_args(argv)
    size = (args.size, args.size)

    # (a) frames per second
    scene = volclip.Scene(volclip.load_volume(args.volume))
    py, cli = [], []
    for _ in range(args.runs):
        py.append(python_fps(scene, args.frames, size, args.orbit))
        cli.append(cli_fps(args.volclip, args.volume, args.frames, size, args.orbit))
    scene.close()
    py_fps, cli_median = statistics.median(py), statistics.median(cli)
    print(f"scene           {args.volume} at {size[0]}x{size[1]}, mr-default, orbit {args.orbit:g} deg/frame, "
          f"{args.frames} frames x {args.runs} runs")
    print(f"scene.render    {py_fps:8.2f} fps  (runs: {', '.join(f'{v:.2f}' for v in py)})")
    print(f"volclip bench   {cli_median:8.2f} fps  (runs: {', '.join(f'{v:.2f}' for v in cli)})")
    paired = statistics.median(p / c for p, c in zip(py, cli))
    print(f"ratio           {py_fps / cli_median:8.3f}  (scene.render / volclip bench, of the medians; target >= 0.95)")
    print(f"paired ratio    {paired:8.3f}  (median over the runs of each run's scene.render / the volclip bench run after it)")

    # (b) Volume.from_array
    rng = np.random.default_rng(1)
    base = rng.integers(0, 255, size=(181, 217, 181), dtype=np.uint8)
    affine = np.eye(4)
    arrays = {
        "uint8, C order": np.ascontiguousarray(base),
        "uint8, F order": np.asfortranarray(base),
        "float32, C order": base.astype(np.float32),
    }
    for name, array in arrays.items():
        volclip.Volume.from_array(array, affine)  # warm-up
        times = []
        for _ in range(args.array_runs):
            start = time.perf_counter()
            volclip.Volume.from_array(array, affine)
            times.append(time.perf_counter() - start)
        target = "  (target < 50 ms)" if name == "uint8, C order" else ""
        print(f"from_array      181x217x181 {name:17s} median {statistics.median(times) * 1000:7.1f} ms "
              f"of {args.array_runs}{target}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
