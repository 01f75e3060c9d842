"""The API contract of docs/python.md: names, docstrings, arrays in and out, `_repr_png_`,
turntables, `info`, voxelize, clip transforms."""

import json
import pydoc

import numpy as np
import pytest

from conftest import HIPPOCAMPI, assert_rgb_close, object_pixels, read_png, run_cli

# The names of the contract (issue 21); every one must exist and have a docstring.
FUNCTIONS = ["load_volume", "load_labels", "mesh", "voxelize", "info", "show_movie"]
CLASSES = ["Volume", "LabelMap", "Clip", "Tags", "Fade", "Overlay", "Scene", "Error"]
METHODS = {
    "Volume": ["from_array", "from_nibabel", "array"],
    "LabelMap": ["from_array"],
    "Clip": ["labels", "mesh", "sphere", "box", "cylinder", "plane"],
    "Scene": ["render", "render_turntable", "render_movie", "frames", "from_preset", "save_preset",
              "close", "_repr_png_"],
    "Overlay": ["array"],
}
PROPERTIES = {
    "Volume": ["dims", "spacing", "world_from_voxel"],
    "LabelMap": ["ids", "names"],
    "Clip": ["translate", "rotate", "scale"],
    "Overlay": ["name", "file", "colours", "negative_colours", "threshold", "opacity", "style",
                "clipped", "frame", "dims", "world_from_voxel"],
    "Scene": ["overlays"],
}


def test_every_name_of_the_contract_exists(volclip):
    missing = [n for n in FUNCTIONS + CLASSES if not hasattr(volclip, n)]
    missing += [f"{c}.{m}" for c, ms in [*METHODS.items(), *PROPERTIES.items()] for m in ms
                if not hasattr(getattr(volclip, c, None), m)]
    assert not missing, f"missing from the module: {missing}"


def test_every_public_name_has_a_docstring(volclip):
    assert (volclip.__doc__ or "").strip(), "the module has no docstring"
    undocumented = [n for n in FUNCTIONS + CLASSES if not (getattr(volclip, n).__doc__ or "").strip()]
    for cls, names in [*METHODS.items(), *PROPERTIES.items()]:
        for name in names:
            if not (getattr(getattr(volclip, cls), name).__doc__ or "").strip():
                undocumented.append(f"{cls}.{name}")
    # And whatever else the module exports.
    for name in dir(volclip):
        if name.startswith("_"):
            continue
        obj = getattr(volclip, name)
        if callable(obj) and not (obj.__doc__ or "").strip() and name not in undocumented:
            undocumented.append(name)
    assert not undocumented, f"no docstring: {undocumented}"


def test_help_reads_well(volclip):
    text = pydoc.render_doc(volclip, renderer=pydoc.plaintext)
    for name in FUNCTIONS + CLASSES:
        assert name in text
    # Signatures with argument names, not pybind11's arg0, arg1.
    assert "arg0" not in text, "help(volclip) shows unnamed arguments (arg0): add py::arg names"


def test_the_docstrings_say_what_is_copied(volclip):
    doc = volclip.Volume.from_array.__doc__.lower()
    assert "cop" in doc or "conver" in doc, "Volume.from_array's docstring does not say what is copied"


def test_error_is_a_value_error(volclip):
    assert issubclass(volclip.Error, ValueError)


# ---------------------------------------------------------------- arrays


@pytest.mark.parametrize("dtype", ["uint8", "int8", "uint16", "int16", "int32", "uint32", "float32", "float64"])
@pytest.mark.parametrize("order", ["C", "F"])
def test_from_array_keeps_values_and_shape(volclip, dtype, order):
    rng = np.random.default_rng(7)
    a = np.asarray(rng.integers(0, 100, size=(13, 7, 5)), dtype=dtype, order=order)
    affine = np.array([[0, 0, 2.0, -5], [0, 1.5, 0, 3], [-1.0, 0, 0, 7], [0, 0, 0, 1]])
    vol = volclip.Volume.from_array(a, affine)
    assert tuple(vol.dims) == (13, 7, 5)
    out = np.asarray(vol.array())
    assert out.shape == (13, 7, 5)
    if np.issubdtype(a.dtype, np.integer):
        np.testing.assert_array_equal(out.astype(np.float64), a.astype(np.float64))
    else:
        # Floats are quantized to 16 bits over their range.
        np.testing.assert_allclose(out.astype(np.float64), a.astype(np.float64), atol=np.ptp(a) / 65535.0)
    np.testing.assert_allclose(np.asarray(vol.world_from_voxel), affine)
    # Spacing: the lengths of the affine's columns.
    np.testing.assert_allclose(np.asarray(vol.spacing, float), np.linalg.norm(affine[:3, :3], axis=0))


def test_from_array_of_a_strided_view(volclip):
    a = np.arange(20 * 18 * 16, dtype=np.int16).reshape(20, 18, 16)
    view = a[::2, 1::3, ::-1]
    vol = volclip.Volume.from_array(view, np.eye(4))
    np.testing.assert_array_equal(np.asarray(vol.array()), view)


def test_from_array_is_independent_of_the_array_afterwards_or_says_so(volclip):
    a = np.ones((8, 8, 8), np.float32)
    vol = volclip.Volume.from_array(a, np.eye(4))
    a[:] = 5
    out = np.asarray(vol.array())
    if not np.all(out == 1):
        doc = volclip.Volume.from_array.__doc__.lower()
        assert "shar" in doc or "no copy" in doc or "without a copy" in doc, \
            "the volume changed with the array, and the docstring does not say that it shares it"


def test_c_and_fortran_order_render_alike(volclip, ch2, nib):
    data = np.asarray(nib.load(str(ch2)).dataobj)
    affine = nib.load(str(ch2)).affine
    c = volclip.Scene(volclip.Volume.from_array(np.ascontiguousarray(data), affine)).render(size=(64, 64), azimuth=20)
    f = volclip.Scene(volclip.Volume.from_array(np.asfortranarray(data), affine)).render(size=(64, 64), azimuth=20)
    assert np.array_equal(c, f)
    assert object_pixels(c) > 500


def test_render_size_is_width_by_height(volclip, ch2_volume):
    rgba = volclip.Scene(ch2_volume).render(size=(80, 48))
    assert rgba.shape == (48, 80, 4) and rgba.dtype == np.uint8
    assert rgba.flags.c_contiguous


def test_alpha_is_the_accumulated_opacity(volclip, ch2_volume):
    rgba = volclip.Scene(ch2_volume).render(size=(64, 64), background=(1, 1, 1))
    assert rgba[0, 0, 3] == 0, "a corner ray meets nothing, yet its alpha is not 0"
    assert rgba[32, 32, 3] > 200, "the ray through the head's centre is not opaque"
    assert rgba[0, 0, :3].tolist() == [255, 255, 255], "the background is not in the picture"


# ---------------------------------------------------------------- Jupyter, turntables


def test_repr_png_is_the_render(volclip, ch2_volume):
    scene = volclip.Scene(ch2_volume)
    png = scene._repr_png_()
    assert isinstance(png, bytes) and png.startswith(b"\x89PNG\r\n\x1a\n")
    picture = read_png(png)
    rendered = scene.render()
    assert picture.shape[:2] == rendered.shape[:2]
    assert_rgb_close(picture, rendered, 60.0, what="_repr_png_ against render()")


def test_repr_png_shows_the_rendered_background_and_alpha_false_gives_rgb(volclip, ch2_volume):
    scene = volclip.Scene(ch2_volume)
    rgba = scene.render(size=(64, 48), background=(0.2, 0.4, 0.6))
    assert (rgba[0, 0, :3] == [51, 102, 153]).all() and rgba[0, 0, 3] == 0, \
        "render()'s A is the accumulated opacity: 0 on the background"
    picture = read_png(scene._repr_png_())
    assert (picture[..., 3] == 255).all(), "the notebook's picture is opaque"
    assert (picture[..., :3] == rgba[..., :3]).all()
    rgb = scene.render(size=(64, 48), background=(0.2, 0.4, 0.6), alpha=False)
    assert rgb.shape == (48, 64, 3) and rgb.dtype.name == "uint8"
    assert (rgb == rgba[..., :3]).all()


def test_version_is_the_programs(volclip, volclip_binary):
    assert isinstance(volclip.__version__, str) and volclip.__version__.count(".") == 2
    assert run_cli(volclip_binary, "--version").stdout.strip() == "volclip " + volclip.__version__


def test_repr_png_after_a_render_has_its_size(volclip, ch2_volume):
    scene = volclip.Scene(ch2_volume)
    rendered = scene.render(size=(80, 60), azimuth=45)
    picture = read_png(scene._repr_png_())
    assert picture.shape[:2] == (60, 80)
    assert_rgb_close(picture, rendered, 60.0, what="_repr_png_ after render(size=(80, 60), azimuth=45)")


@pytest.mark.parametrize("n", [1, 4, 7])
def test_render_turntable(volclip, ch2_volume, aal_labels, n):
    scene = volclip.Scene(ch2_volume, labels=aal_labels, clips=[volclip.Clip.box((0, -130, 0), (100, 100, 100))])
    frames = scene.render_turntable(n, size=(64, 48), elevation=10)
    assert len(frames) == n
    for k, frame in enumerate(frames):
        assert frame.shape == (48, 64, 4) and frame.dtype == np.uint8
        expected = scene.render(size=(64, 48), azimuth=k * 360.0 / n, elevation=10)
        assert np.array_equal(frame, expected), f"frame {k} of {n} is not render(azimuth={k * 360.0 / n})"
    if n > 1:
        assert not np.array_equal(frames[0], frames[1])


# ---------------------------------------------------------------- info, voxelize, clips


def test_info_has_the_keys_of_the_cli(volclip, volclip_binary, ch2, aal):
    for path in (ch2, aal):
        cli = json.loads(run_cli(volclip_binary, "info", "--json", path).stdout.strip().splitlines()[0])
        info = volclip.info(str(path))
        assert isinstance(info, dict)
        assert set(info) == set(cli), f"keys {sorted(info)} against the CLI's {sorted(cli)}"
        assert list(info["dims"]) == cli["dims"]
        np.testing.assert_allclose(np.asarray(info["world_from_voxel"], float).ravel(), cli["world_from_voxel"])


def test_voxelize_kinds(volclip, ch2_volume, aal_labels, nib, aal):
    truth = np.isin(np.asarray(nib.load(str(aal)).dataobj), HIPPOCAMPI)
    binary = np.asarray(volclip.voxelize(aal_labels, HIPPOCAMPI, like=ch2_volume, kind="binary").array())
    assert set(np.unique(binary).tolist()) <= {0, 255}
    assert np.array_equal(binary == 255, truth)
    distance = volclip.voxelize(aal_labels, HIPPOCAMPI, like=ch2_volume)  # kind="distance"
    d = np.asarray(distance.array())
    assert tuple(distance.dims) == tuple(ch2_volume.dims)
    inside = d > 128
    agree = np.count_nonzero(inside == truth) / truth.size
    assert agree > 0.999
    assert d[truth].mean() > 128 > d[~truth].mean()


def test_clip_transform_is_settable_and_moves_the_clip(volclip, ch2_volume):
    camera = dict(size=(64, 64), azimuth=-50, elevation=25)
    clip = volclip.Clip.box((0, -130, 0), (100, 100, 100))
    np.testing.assert_allclose(np.asarray(clip.translate, float), (0, 0, 0))
    np.testing.assert_allclose(np.asarray(clip.rotate, float), (0, 0, 0))
    assert float(clip.scale) == 1.0
    before = volclip.Scene(ch2_volume, clips=[clip]).render(**camera)
    clip.translate = (-40, 0, 0)
    clip.rotate = (0, 0, 10)
    clip.scale = 0.8
    np.testing.assert_allclose(np.asarray(clip.translate, float), (-40, 0, 0))
    np.testing.assert_allclose(np.asarray(clip.rotate, float), (0, 0, 10))
    assert float(clip.scale) == pytest.approx(0.8)
    after = volclip.Scene(ch2_volume, clips=[clip]).render(**camera)
    assert not np.array_equal(before, after)
    # Setting the transform back restores the picture.
    clip.translate, clip.rotate, clip.scale = (0, 0, 0), (0, 0, 0), 1.0
    assert np.array_equal(volclip.Scene(ch2_volume, clips=[clip]).render(**camera), before)


def test_clip_shapes_render_as_the_cli(volclip, ch2, ch2_volume, volclip_binary, tmp_path):
    """sphere, cylinder and plane, each against the CLI's --clip-shape / --clip-plane."""
    cases = [
        (volclip.Clip.sphere((-30, 40, 30), 30), ["--clip-shape", "sphere:-30,40,30,30"]),
        (volclip.Clip.cylinder((0, 0, 0), 25, "z"), ["--clip-shape", "cylinder:0,0,0,25,z"]),
        (volclip.Clip.plane((0, 0, 0), (-1, 0, 0)), ["--clip-plane", "0,0,0,-1,0,0"]),
    ]
    for i, (clip, flags) in enumerate(cases):
        rgba = volclip.Scene(ch2_volume, clips=[clip]).render(size=(96, 96), azimuth=40, elevation=20)
        out = tmp_path / f"shape{i}.png"
        run_cli(volclip_binary, "render", "--volume", ch2, *flags, "--size", "96x96", "--azimuth", 40,
                "--elevation", 20, "--output", out)
        assert_rgb_close(rgba, read_png(out), 60.0, what=" ".join(flags))
