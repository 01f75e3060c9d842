"""Structure volumes: `volclip info --labels FILE --volumes` and LabelMap.volumes() against
truths that do not come from volclip (a sphere's 4/3 pi r^3, nibabel's voxel counts)."""

import json
import math
import subprocess

import numpy as np

from conftest import HIPPOCAMPI, run_cli


def info_volumes(binary, path):
    result = run_cli(binary, "info", "--labels", str(path), "--volumes", "--json")
    assert result.returncode == 0, result.stderr
    return {row["id"]: row for row in json.loads(result.stdout)["volumes"]}


def sphere_labels(radius_mm, spacing_mm, label=5):
    """A ball of `radius_mm` about the origin on a grid of `spacing_mm` voxels, and its affine."""
    half = int(math.ceil(radius_mm / min(spacing_mm))) + 2
    axes = [np.arange(-half, half + 1) * s for s in spacing_mm]
    x, y, z = np.meshgrid(*axes, indexing="ij")
    ball = (x * x + y * y + z * z <= radius_mm * radius_mm).astype(np.uint8) * label
    affine = np.diag(list(spacing_mm) + [1.0])
    affine[:3, 3] = [-half * s for s in spacing_mm]
    return ball, affine


def test_a_sphere_of_radius_20_mm_on_a_1_mm_grid_measures_33_5_ml(volclip_binary, nib, tmp_path):
    ball, affine = sphere_labels(20.0, (1.0, 1.0, 1.0))
    path = tmp_path / "sphere.nii.gz"
    nib.save(nib.Nifti1Image(ball, affine), str(path))
    row = info_volumes(volclip_binary, path)[5]
    exact_ml = 4.0 / 3.0 * math.pi * 20.0 ** 3 / 1000.0  # 33.51 mL
    assert abs(row["ml"] - exact_ml) <= 0.02 * exact_ml, row
    assert row["voxels"] == int(np.count_nonzero(ball))


def test_volumes_use_the_voxel_volume_of_an_anisotropic_sheared_grid(volclip, volclip_binary, nib,
                                                                     tmp_path):
    ball, affine = sphere_labels(12.0, (0.8, 1.1, 2.5))
    affine[0, 1] = 0.3  # a shear: the voxel volume is |det|, not the product of the spacings
    path = tmp_path / "sheared.nii.gz"
    nib.save(nib.Nifti1Image(ball, affine), str(path))
    # The affine as stored (NIfTI's sform is float32), in double as volclip computes it.
    stored = nib.load(str(path)).affine
    voxel_ml = abs(np.linalg.det(stored[:3, :3])) / 1000.0
    assert not math.isclose(voxel_ml, np.prod(np.linalg.norm(stored[:3, :3], axis=0)) / 1000.0,
                            rel_tol=1e-3)
    row = info_volumes(volclip_binary, path)[5]
    assert row["voxels"] == int(np.count_nonzero(ball))
    assert math.isclose(row["ml"], row["voxels"] * voxel_ml, rel_tol=1e-9)
    from_python = volclip.load_labels(str(path)).volumes()
    assert list(from_python) == [5]
    assert math.isclose(from_python[5], row["ml"], rel_tol=1e-12)


def test_the_aal_hippocampi_agree_with_nibabel(volclip, volclip_binary, nib, aal):
    image = nib.load(str(aal))
    ids = np.asarray(image.dataobj)
    voxel_ml = abs(np.linalg.det(image.affine[:3, :3])) / 1000.0
    rows = info_volumes(volclip_binary, aal)
    python = volclip.load_labels(str(aal)).volumes()
    for label, name in zip(HIPPOCAMPI, ["Hippocampus_L", "Hippocampus_R"]):
        count = int(np.count_nonzero(ids == label))
        assert rows[label]["name"] == name
        assert rows[label]["voxels"] == count
        assert math.isclose(rows[label]["ml"], count * voxel_ml, rel_tol=1e-9)
        assert math.isclose(python[label], count * voxel_ml, rel_tol=1e-9)
    assert sorted(rows) == sorted(int(v) for v in np.unique(ids) if v != 0)


def test_labels_that_are_not_a_label_map_are_refused_naming_the_file(volclip_binary, nib, tmp_path):
    path = tmp_path / "fractional.nii.gz"
    nib.save(nib.Nifti1Image(np.full((4, 4, 4), 0.5, np.float32), np.eye(4)), str(path))
    result = subprocess.run([str(volclip_binary), "info", "--labels", str(path), "--volumes"],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    assert result.stdout == ""
    assert str(path) in result.stderr and "not a label map" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
