#!/usr/bin/python3
"""The speed of a cohort (docs/performance.md#cohorts): `volclip batch` in one process against
`volclip.batch.render_cohort` on a LocalCluster of worker processes, for the same pictures, and
what a subject costs (reading, meshing, uploading) against the time per view.

    PYTHONPATH=build/python /usr/bin/python3 scripts/cohort-bench.py [--subjects 12] [--workers 2]
        [--size 512] [--views preset,left,superior] [--binary build/bin/volclip]

The cohort is Colin27 and AAL (mricron-data) under a random affine per subject (rotation up to
15 degrees, scale 0.9-1.1, shift up to 10 mm), written as NIfTI into a temporary folder.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import nibabel as nib
import numpy as np

T = Path("/usr/share/mricron/templates")
PRESET = {
    "volclip_preset": 1,
    "name": "cohort-bench",
    "camera": {"azimuth": 30, "elevation": 20,
               "frame": {"labels": ["Hippocampus_L|Left-Hippocampus", "Hippocampus_R|Right-Hippocampus"]}},
    "clip": {"technique": "depth-peel", "mode": "probe",
             "objects": [{"labels": ["Hippocampus_L|Left-Hippocampus", "Hippocampus_R|Right-Hippocampus"]}]},
    "tags": {"labels": ["Hippocampus_L|Left-Hippocampus", "Hippocampus_R|Right-Hippocampus"]},
}


def make_cohort(folder, count):
    image = nib.load(T / "ch2.nii.gz")
    volume = np.asanyarray(image.dataobj)
    labels = np.asanyarray(nib.load(T / "aal.nii.gz").dataobj).astype(np.uint8)
    table = (T / "aal.nii.txt").read_text()
    rng = np.random.default_rng(1)
    rows = ["subject,volume,labels"]
    for i in range(count):
        angle = np.radians(rng.uniform(-15, 15))
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        move = np.eye(4)
        move[:3, :3] = rng.uniform(0.9, 1.1) * (np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k)
        move[:3, 3] = rng.uniform(-10, 10, size=3)
        affine = move @ image.affine
        subject = f"sub-{i + 1:02d}"
        nib.save(nib.Nifti1Image(volume, affine), folder / f"{subject}_T1w.nii")
        nib.save(nib.Nifti1Image(labels, affine), folder / f"{subject}_dseg.nii")
        (folder / f"{subject}_dseg.txt").write_text(table)
        rows.append(f"{subject},{subject}_T1w.nii,{subject}_dseg.nii")
    (folder / "cohort.csv").write_text("\n".join(rows) + "\n")
    (folder / "preset.json").write_text(json.dumps(PRESET))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--subjects", type=int, default=12)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--size", type=int, default=512)
    parser.add_argument("--views", default="preset,left,superior")
    parser.add_argument("--binary", default=str(Path(__file__).resolve().parents[1] / "build" / "bin" / "volclip"))
    args = parser.parse_args()
    os.environ["VOLCLIP_BINARY"] = args.binary
    import volclip.batch
    from dask.distributed import Client, LocalCluster

    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        make_cohort(folder, args.subjects)
        manifest, preset = folder / "cohort.csv", folder / "preset.json"
        views = args.views.split(",")
        size = f"{args.size}x{args.size}"

        start = time.perf_counter()
        subprocess.run([args.binary, "batch", manifest, "--preset", preset, "--output", folder / "one",
                        "--views", args.views, "--size", size, "--quiet"], check=True, capture_output=True)
        one = time.perf_counter() - start

        # The workers share this machine's cores, as render_cohort's own LocalCluster does.
        os.environ["LP_NUM_THREADS"] = str(max(1, (os.cpu_count() or 1) // args.workers))
        start = time.perf_counter()
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
        startup = time.perf_counter() - start
        start = time.perf_counter()
        result = volclip.batch.render_cohort(manifest, preset, folder / "dask", client=client, views=views,
                                             size=(args.size, args.size))
        dask = time.perf_counter() - start
        client.close()
        cluster.close()
        assert not result.failed, result.failed

        same = all((folder / "one" / s / f"{v}.png").read_bytes() == (folder / "dask" / s / f"{v}.png").read_bytes()
                   for s in result.rendered for v in views)
        records = [json.loads((folder / "one" / s / "subject.json").read_text()) for s in result.rendered]
        prepare = statistics.median(r["prepare_s"] for r in records)
        per_view = statistics.median(r["render_s"] / len(views) for r in records)
        print(json.dumps({
            "subjects": args.subjects, "views": views, "size": size, "workers": args.workers,
            "one_process_s": round(one, 2), "dask_s": round(dask, 2), "dask_startup_s": round(startup, 2),
            "dask_over_one": round(dask / one, 3), "dask_with_startup_over_one": round((dask + startup) / one, 3),
            "subject_prepare_s_median": round(prepare, 3), "view_render_s_median": round(per_view, 3),
            "pictures_identical": same,
        }, indent=2))


if __name__ == "__main__":
    sys.exit(main())
