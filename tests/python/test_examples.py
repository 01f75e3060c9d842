"""The scripts of examples/python run, each in its own interpreter, and write what they say."""

import csv
import os
import subprocess
import sys

import numpy as np
import pytest

from conftest import REPO, HIPPOCAMPI, object_pixels, read_png

EXAMPLES = REPO / "examples" / "python"


def run_example(name, *args, timeout=240):
    script = EXAMPLES / name
    assert script.is_file(), f"{script} is missing"
    env = dict(os.environ, MPLBACKEND="Agg")
    result = subprocess.run([sys.executable, str(script), *map(str, args)], capture_output=True, text=True,
                            env=env, timeout=timeout, cwd=REPO)
    assert result.returncode == 0, (f"{name} {' '.join(map(str, args))}: exit code {result.returncode}\n"
                                    f"{result.stdout}\n{result.stderr}")
    return result


@pytest.mark.parametrize("name", ["hippocampi_figure.py", "turntable.py", "label_volumes.py", "bench_render.py"])
def test_every_example_says_what_it_shows_and_how_to_run_it(name):
    import ast
    doc = ast.get_docstring(ast.parse((EXAMPLES / name).read_text()))
    assert doc and "Run" in doc and "PYTHONPATH=build/python" in doc, f"{name}: no docstring saying how to run it"


def test_hippocampi_figure(volclip, ch2, aal, tmp_path):
    run_example("hippocampi_figure.py", tmp_path, "--size", 128)
    picture = read_png(tmp_path / "hippocampi-figure.png")
    assert picture.shape[0] > 100 and picture.shape[1] > 200
    # Something besides the black figure and the white titles: the hippocampi in colour.
    rgb = picture[..., :3].astype(int)
    coloured = np.count_nonzero(rgb.max(axis=2) - rgb.min(axis=2) > 30)
    assert coloured > 200, f"only {coloured} coloured pixels in the figure"


def test_turntable(volclip, ch2, aal, tmp_path):
    run_example("turntable.py", tmp_path, "--frames", 4, "--size", 64)
    frames = sorted(tmp_path.glob("frame-*.png"))
    assert [f.name for f in frames] == [f"frame-{k:03d}.png" for k in range(4)]
    pictures = [read_png(f) for f in frames]
    for p in pictures:
        assert p.shape[:2] == (64, 64)
        assert object_pixels(p) > 200
    # The frames are the preset's scene seen from four sides, each against render(azimuth=k*90).
    scene = volclip.Scene.from_preset("left-hemisphere-cut")
    for k, p in enumerate(pictures):
        expected = scene.render(size=(64, 64), azimuth=k * 90.0, elevation=20.0)
        assert np.array_equal(p[..., :3], expected[..., :3]), f"frame {k} is not the render at azimuth {k * 90}"


def test_label_volumes(volclip, nib, aal, tmp_path):
    run_example("label_volumes.py", tmp_path, "--largest", 2)
    with open(tmp_path / "label-volumes.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    image = nib.load(str(aal))
    data = np.asarray(image.dataobj)
    voxel = abs(np.linalg.det(image.affine[:3, :3]))
    present = sorted(int(i) for i in np.unique(data) if i != 0)
    assert [int(r["id"]) for r in rows] == present
    by_id = {int(r["id"]): r for r in rows}
    assert by_id[37]["name"] == "Hippocampus_L"
    for label in (HIPPOCAMPI + present[:3]):
        assert int(by_id[label]["voxels"]) == np.count_nonzero(data == label)
        assert float(by_id[label]["volume_mm3"]) == pytest.approx(np.count_nonzero(data == label) * voxel, rel=1e-6)

    meshes = sorted(tmp_path.glob("label-*.obj"))
    assert len(meshes) == 2
    largest = sorted(present, key=lambda i: np.count_nonzero(data == i), reverse=True)[:2]
    for label, path in zip(sorted(largest), sorted(meshes, key=lambda p: int(p.name.split("-")[1]))):
        assert path.name.startswith(f"label-{label}-")
        vertices, faces = read_obj(path)
        a, b, c = (vertices[faces[:, i]] for i in range(3))
        volume = np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0
        expected = float(by_id[label]["volume_mm3"])
        assert abs(volume - expected) < 0.05 * expected, f"{path.name}: {volume:.0f} mm3 against {expected:.0f}"
        assert float(by_id[label]["mesh_volume_mm3"]) == pytest.approx(volume, rel=1e-3)


def read_obj(path):
    vertices, faces = [], []
    for line in path.read_text().splitlines():
        parts = line.split()
        if parts and parts[0] == "v":
            vertices.append([float(x) for x in parts[1:4]])
        elif parts and parts[0] == "f":
            faces.append([int(x.split("/")[0]) - 1 for x in parts[1:4]])
    return np.asarray(vertices), np.asarray(faces, dtype=np.int64)


def test_bench_render_runs(volclip, ch2, volclip_binary, tmp_path):
    """The benchmark (not a timed test): it runs and prints both frame rates and the ratio."""
    result = run_example("bench_render.py", "--frames", 3, "--size", 64, "--runs", 1, "--array-runs", 2,
                         "--volclip", volclip_binary)
    out = result.stdout
    assert "scene.render" in out and "volclip bench" in out and "ratio" in out and "from_array" in out
