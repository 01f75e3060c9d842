"""Per-label volumes of an atlas in mm³, with a mesh export of the largest labels.

For every label of the label map (default the AAL atlas of mricron-data on Colin27's grid), the
number of voxels and the volume in mm³ (voxels times the voxel volume, |det| of the affine's
3x3) are written to a CSV; the label map is read with nibabel, the names come from the label
table beside it (`volclip.load_labels`). The largest labels are meshed with `volclip.mesh` (the
closed, smoothed surface in world mm) and each is written as a Wavefront OBJ; the CSV gives their
mesh volume too (the signed volume of the closed surface), next to the voxel volume.

Run from the repository root after the README's set-up:

    PYTHONPATH=build/python /usr/bin/python3 examples/python/label_volumes.py [OUT_DIR] \
        [--labels FILE] [--largest N]

Writes OUT_DIR/label-volumes.csv (columns id, name, voxels, volume_mm3, mesh_volume_mm3; the last
only for the meshed labels) and OUT_DIR/label-ID-NAME.obj for the N largest labels (default 3;
OUT_DIR default `out/`).
"""

import argparse
import csv
import os
import re
import sys

import nibabel
import numpy as np

import volclip

AAL = "/usr/share/mricron/templates/aal.nii.gz"


def mesh_volume(vertices, faces):
    """The volume enclosed by a closed, outward triangle mesh: the sum of signed tetrahedra."""
    a, b, c = (vertices[faces[:, i]] for i in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def write_obj(path, vertices, faces, name):
    with open(path, "w") as f:
        f.write(f"# {name}: {len(vertices)} vertices, {len(faces)} triangles, world RAS mm\n")
        f.write(f"o {name}\n")
        np.savetxt(f, vertices, fmt="v %.5f %.5f %.5f")
        np.savetxt(f, faces.astype(np.int64) + 1, fmt="f %d %d %d")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", nargs="?", default="out", help="output folder (default out/)")
    parser.add_argument("--labels", default=AAL, help="label map (default the AAL atlas of mricron-data)")
    parser.add_argument("--largest", type=int, default=3, help="how many of the largest labels to mesh (default 3)")
    args = parser.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)

    image = nibabel.load(args.labels)
    data = np.asarray(image.dataobj)
    voxel_mm3 = abs(np.linalg.det(image.affine[:3, :3]))
    labels = volclip.load_labels(args.labels)  # names from the table beside the file

    counts = np.bincount(data.ravel().astype(np.int64))
    ids = [int(i) for i in np.nonzero(counts)[0] if i != 0]
    largest = sorted(ids, key=lambda i: counts[i], reverse=True)[: args.largest]

    mesh_volumes = {}
    for label in largest:
        vertices, faces = volclip.mesh(labels, [label])
        vertices = np.asarray(vertices, dtype=np.float64)
        faces = np.asarray(faces)
        name = labels.names.get(label, f"label {label}")
        safe = re.sub(r"[^A-Za-z0-9_.-]+", "_", name)
        path = os.path.join(args.out, f"label-{label}-{safe}.obj")
        write_obj(path, vertices, faces, name)
        mesh_volumes[label] = mesh_volume(vertices, faces)
        print(f"{path}: {len(faces)} triangles, {mesh_volumes[label]:.0f} mm3 "
              f"(voxels {counts[label] * voxel_mm3:.0f} mm3)")

    table = os.path.join(args.out, "label-volumes.csv")
    with open(table, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["id", "name", "voxels", "volume_mm3", "mesh_volume_mm3"])
        for label in ids:
            mesh = mesh_volumes.get(label)
            writer.writerow([label, labels.names.get(label, f"label {label}"), int(counts[label]),
                             f"{counts[label] * voxel_mm3:.3f}", "" if mesh is None else f"{mesh:.3f}"])
    print(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
