"""Overlays (issue 31): volclip.Overlay from a path, a Volume, a nibabel image or an array;
Scene(overlays=...) and clip_overlay= (the clip mesh style, formerly overlay=).

The z-map of these tests is made here with nibabel, as tests/support/OverlayTestData.h makes it
for the C++ tests: the MNI 2 mm grid (91 x 109 x 91, affine diag(-2, 2, 2) offset (90, -126,
-72)), a positive Gaussian blob (peak 6, sigma 6 mm) at (40, -20, 50) mm and a negative one at
(-40, -20, 50), NaN outside an ellipsoid mask about (0, -18, 8) with radii (70, 95, 80).

The tests under "Pictures" need the scene library to build overlays and the renderers to draw
them (the overlay parts of scene/ and render/); the others need only the module's bindings.
"""

import json
import warnings

import numpy as np
import pytest

from conftest import assert_isolated, read_png, run_cli

MNI_AFFINE = np.array([[-2.0, 0, 0, 90], [0, 2.0, 0, -126], [0, 0, 2.0, -72], [0, 0, 0, 1]])
MNI_DIMS = (91, 109, 91)
POSITIVE_MM, NEGATIVE_MM, PEAK, SIGMA_MM = (40, -20, 50), (-40, -20, 50), 6.0, 6.0
SIZE = (128, 128)
# A box removing the head above z = 50 mm, the blobs' centres: from above, the cut face shows
# both blobs at their peak.
TOP_CUT = dict(lo=(-100, -130, 50), hi=(100, 100, 100))
TOP_CUT_FLAG = "box:-100,-130,50,100,100,100"
FROM_ABOVE = dict(azimuth=0, elevation=80)


def zmap_data():
    """The z-map's float32 voxels (X, Y, Z), NaN outside the mask."""
    ijk = np.stack(np.meshgrid(*[np.arange(n) for n in MNI_DIMS], indexing="ij")).reshape(3, -1)
    x, y, z = (MNI_AFFINE[:3, :3] @ ijk + MNI_AFFINE[:3, 3:4]).reshape(3, *MNI_DIMS)
    value = np.zeros(MNI_DIMS)
    for (cx, cy, cz), peak in ((POSITIVE_MM, PEAK), (NEGATIVE_MM, -PEAK)):
        squared = (x - cx) ** 2 + (y - cy) ** 2 + (z - cz) ** 2
        value += peak * np.exp(-squared / (2 * SIGMA_MM ** 2))
    mask = (x / 70.0) ** 2 + ((y + 18) / 95.0) ** 2 + ((z - 8) / 80.0) ** 2 <= 1.0
    return np.where(mask, value, np.nan).astype(np.float32)


def voxel_of(world_mm):
    return tuple(int(round(v)) for v in (np.linalg.inv(MNI_AFFINE) @ (*world_mm, 1.0))[:3])


@pytest.fixture(scope="module")
def zmap(nib):
    return nib.Nifti1Image(zmap_data(), MNI_AFFINE)


@pytest.fixture(scope="module")
def zmap_file(nib, zmap, tmp_path_factory):
    path = tmp_path_factory.mktemp("zmap") / "zmap.nii.gz"
    nib.save(zmap, str(path))
    return path


@pytest.fixture(scope="module")
def four_d_file(nib, tmp_path_factory):
    """A small 4D float image whose frame t holds the value t + 1 everywhere."""
    data = np.stack([np.full((4, 5, 6), t + 1.0, np.float32) for t in range(3)], axis=-1)
    path = tmp_path_factory.mktemp("four-d") / "series.nii.gz"
    nib.save(nib.Nifti1Image(data, np.diag([2.0, 2.0, 2.0, 1.0])), str(path))
    return path


# ---------------------------------------------------------------- construction


def test_overlay_of_a_path_names_the_file(volclip, zmap_file):
    for given in (zmap_file, str(zmap_file)):
        o = volclip.Overlay(given)
        assert o.file == str(zmap_file)
        assert o.name == str(zmap_file)
        # The values are the scene's to read: nothing in memory.
        assert o.array() is None and o.dims is None and o.world_from_voxel is None
        assert (o.colours, o.negative_colours) == ("hot", "blue-green")
        assert o.threshold is None
        assert o.opacity == 0.5
        assert o.style == "blend"
        assert o.clipped is True
        assert o.frame is None


def test_overlay_arguments_are_kept(volclip, zmap_file):
    o = volclip.Overlay(zmap_file, colours="red-yellow", negative_colours="cool", threshold=(2, 5),
                        opacity=0.8, style="on-top", clipped=False)
    assert (o.colours, o.negative_colours) == ("red-yellow", "cool")
    assert o.threshold == (2.0, 5.0)
    assert o.opacity == pytest.approx(0.8)
    assert (o.style, o.clipped) == ("on-top", False)
    assert volclip.Overlay(zmap_file, threshold=2.5).threshold == 2.5
    text = repr(o)
    for part in (str(zmap_file), "red-yellow/cool", "threshold 2..5", "on-top", "unclipped"):
        assert part in text, f"{part!r} not in {text!r}"


def test_overlay_of_a_colour_table_file(volclip, zmap_file, tmp_path):
    table = tmp_path / "ramp.csv"
    table.write_text("0,#000000\n1,#ff8000\n")
    assert volclip.Overlay(zmap_file, colours=table).colours == str(table)
    assert volclip.Overlay(zmap_file, negative_colours=str(table)).negative_colours == str(table)


def test_overlay_of_a_nibabel_image_keeps_its_values_and_order(volclip, zmap):
    """x fastest in volclip's memory is nibabel's (i, j, k) array in Fortran order; the affine
    is img.affine (voxel -> RAS mm). A blob lands on its voxel, not a transposed one."""
    o = volclip.Overlay(zmap)
    assert o.dims == MNI_DIMS
    np.testing.assert_array_equal(o.world_from_voxel, MNI_AFFINE)
    values = o.array()
    assert values.dtype == np.float32 and values.shape == MNI_DIMS
    expected = np.asarray(zmap.dataobj)
    np.testing.assert_array_equal(np.isnan(values), np.isnan(expected))
    np.testing.assert_array_equal(values, expected)  # NaN compare equal here (same positions)
    assert values[voxel_of(POSITIVE_MM)] == pytest.approx(PEAK, abs=1e-4)
    assert values[voxel_of(NEGATIVE_MM)] == pytest.approx(-PEAK, abs=1e-4)
    assert np.isnan(values[0, 0, 0]), "the corner of the grid is outside the mask"
    assert o.file is None
    assert o.name.startswith("nibabel image")


def test_overlay_of_a_loaded_nibabel_image_names_its_file(volclip, nib, zmap_file):
    o = volclip.Overlay(nib.load(str(zmap_file)))
    assert o.name == f"nibabel image {zmap_file}"
    np.testing.assert_array_equal(o.array(), zmap_data())


def test_overlay_of_an_array_in_either_order(volclip):
    data = zmap_data()
    c_order = volclip.Overlay(np.ascontiguousarray(data), affine=MNI_AFFINE)
    f_order = volclip.Overlay(np.asfortranarray(data), affine=MNI_AFFINE)
    as_doubles = volclip.Overlay(data.astype(np.float64), affine=MNI_AFFINE)
    for o in (c_order, f_order, as_doubles):
        np.testing.assert_array_equal(o.array(), data)
        np.testing.assert_array_equal(o.world_from_voxel, MNI_AFFINE)
    assert c_order.name == "array"


def test_overlay_of_integer_values(volclip):
    labels = np.arange(4 * 5 * 6, dtype=np.int16).reshape(4, 5, 6) - 60
    o = volclip.Overlay(labels, affine=np.eye(4))
    np.testing.assert_array_equal(o.array(), labels.astype(np.float32))


def test_overlay_of_a_loaded_volume_reads_its_file(volclip, ch2, ch2_volume):
    """Not the Volume's 16-bit stored form: its file, read as --overlay reads it."""
    o = volclip.Overlay(ch2_volume)
    assert o.file == str(ch2)
    assert o.name == f"Volume {ch2}"
    assert o.array() is None


def test_overlay_of_an_array_volume_holds_its_values(volclip):
    data = np.arange(4 * 5 * 6, dtype=np.uint8).reshape(4, 5, 6)
    vol = volclip.Volume.from_array(data, np.eye(4))
    o = volclip.Overlay(vol)
    assert o.file is None
    assert o.name == "Volume array"
    np.testing.assert_array_equal(o.array(), vol.array())


def test_overlay_frames(volclip, nib, four_d_file):
    # A file: the frame is the scene's to read.
    assert volclip.Overlay(four_d_file, frame=2).frame == 2
    # A Volume of a 4D file: the frame it loaded (0 when none was given).
    with pytest.warns(UserWarning, match="frames"):
        first = volclip.load_volume(four_d_file)
    assert volclip.Overlay(first).frame == 0
    assert volclip.Overlay(volclip.load_volume(four_d_file, frame=1)).frame == 1
    # A nibabel image: that frame's values; without frame=, an Error (as for --overlay).
    img = nib.load(str(four_d_file))
    o = volclip.Overlay(img, frame=1)
    assert o.frame == 1
    np.testing.assert_array_equal(o.array(), np.full((4, 5, 6), 2.0, np.float32))
    with pytest.raises(volclip.Error, match="frame"):
        volclip.Overlay(img)
    with pytest.raises(volclip.Error, match="frame 3"):
        volclip.Overlay(img, frame=3)


def test_overlay_of_an_object_with_get_fdata(volclip):
    """Not only nibabel's classes: anything with .get_fdata() and .affine."""

    class Image:
        affine = MNI_AFFINE

        def get_fdata(self):
            return zmap_data().astype(np.float64)

    np.testing.assert_array_equal(volclip.Overlay(Image()).array(), zmap_data())


BAD_ARGUMENTS = [
    # (keyword arguments beside the volume, exception, words the message must hold)
    (dict(colours="hto"), ValueError, ["colours", "hto", "hot"]),
    (dict(negative_colours="blue"), ValueError, ["negative_colours", "blue-green"]),
    (dict(colours=3), TypeError, ["colours"]),
    (dict(threshold=-1), ValueError, ["threshold", ">= 0"]),
    (dict(threshold=(3, 2)), ValueError, ["threshold", "HI must be >= LO"]),
    (dict(threshold=(1, 2, 3)), ValueError, ["threshold", "3 values"]),
    (dict(threshold="2"), TypeError, ["threshold"]),
    (dict(threshold=True), TypeError, ["threshold"]),
    (dict(threshold=(1, None)), TypeError, ["threshold HI"]),
    (dict(threshold=float("nan")), ValueError, ["threshold", "NaN"]),
    (dict(opacity=1.5), ValueError, ["opacity", "0..1"]),
    (dict(opacity=float("nan")), ValueError, ["opacity"]),
    (dict(opacity="half"), TypeError, ["opacity"]),
    (dict(style="over"), ValueError, ["style", "blend", "on-top"]),
    (dict(style=1), TypeError, ["style"]),
    (dict(clipped="no"), TypeError, ["clipped"]),
    (dict(frame=-1), ValueError, ["frame", ">= 0"]),
    (dict(frame=1.5), TypeError, ["frame"]),
    (dict(affine=np.eye(4)), TypeError, ["affine", "numpy array"]),
]


@pytest.mark.parametrize("kwargs, error, words", BAD_ARGUMENTS,
                         ids=[next(iter(k)) + "=" + repr(v)[:12] for k, _, _ in BAD_ARGUMENTS
                              for v in [next(iter(k.values()))]])
def test_bad_arguments_name_the_argument(volclip, zmap_file, kwargs, error, words):
    with pytest.raises(error) as raised:
        volclip.Overlay(zmap_file, **kwargs)
    message = str(raised.value)
    assert "\n" not in message.strip()
    for word in words:
        assert word in message, f"{word!r} not in {message!r}"


def test_bad_sources(volclip, ch2_volume, tmp_path):
    with pytest.raises(FileNotFoundError):
        volclip.Overlay(tmp_path / "missing.nii.gz")
    with pytest.raises(TypeError, match="affine="):
        volclip.Overlay(zmap_data())
    with pytest.raises(TypeError, match="volume: expected a volclip.Volume"):
        volclip.Overlay(42)
    with pytest.raises(volclip.Error, match="frame"):
        volclip.Overlay(ch2_volume, frame=0)
    with pytest.raises(volclip.Error, match="frame"):
        volclip.Overlay(zmap_data(), affine=MNI_AFFINE, frame=0)
    infinite = zmap_data()
    infinite[3, 4, 5] = np.inf
    with pytest.raises(volclip.Error, match=r"voxel \(3, 4, 5\) is infinite"):
        volclip.Overlay(infinite, affine=MNI_AFFINE)
    with pytest.raises(volclip.Error, match="beyond float32"):
        volclip.Overlay(np.full((2, 2, 2), 1e300), affine=np.eye(4))
    with pytest.raises(volclip.Error, match="3D array"):
        volclip.Overlay(np.zeros((2, 2, 2, 2), np.float32), affine=np.eye(4))
    with pytest.raises(volclip.Error, match="affine"):
        volclip.Overlay(zmap_data(), affine=np.zeros((4, 4)))


def test_hostile_arguments_do_not_crash():
    """Odd values in a fresh interpreter: an exception each, never a crash."""
    assert_isolated("""
        a = np.zeros((3, 3, 3), np.float32)
        A = np.eye(4)
        for bad in (np.zeros((3, 3, 3), object), np.zeros((3, 3, 3), complex), np.float32(1.0),
                    np.zeros((0, 3, 3), np.float32), np.zeros((3,), np.float32), [[[1.0]]],
                    None, b"bytes"):
            expect_raises((TypeError, ValueError), volclip.Overlay, bad, affine=A)
        for affine in (np.eye(3), "eye", np.full((4, 4), np.nan), [[1, 2], [3, 4]]):
            expect_raises((TypeError, ValueError), volclip.Overlay, a, affine=affine)
        for threshold in ([], [1], (np.inf, 1), (1, np.nan), {1: 2}, object()):
            expect_raises((TypeError, ValueError), volclip.Overlay, a, affine=A,
                          threshold=threshold)
        for frame in (True, 2 ** 40, "1", -2 ** 40):
            expect_raises((TypeError, ValueError, OverflowError), volclip.Overlay, a, affine=A,
                          frame=frame)
        class Broken:
            affine = "not a matrix"
            def get_fdata(self):
                raise RuntimeError("cannot read")
        expect_raises((RuntimeError,), volclip.Overlay, Broken())
        class NoAffine:
            affine = None
            dataobj = a
        expect_raises((ValueError,), volclip.Overlay, NoAffine())
        for value in (3, [1], object()):
            expect_raises((TypeError,), volclip.Scene, T / "ch2.nii.gz", overlays=value)
        print("ok")
    """)


# ---------------------------------------------------------------- scenes


def test_scene_keeps_its_overlays(volclip, ch2_volume, zmap, zmap_file):
    first, second = volclip.Overlay(zmap_file), volclip.Overlay(zmap, colours="viridis")
    scene = volclip.Scene(ch2_volume, overlays=[first, second])
    assert scene.overlays == [first, second]
    assert scene.overlays[0] is first
    assert "2 overlay(s)" in repr(scene)
    assert volclip.Scene(ch2_volume, overlays=first).overlays == [first]
    assert volclip.Scene(ch2_volume).overlays == []


def test_scene_takes_at_most_four_overlays(volclip, ch2_volume, zmap_file):
    o = volclip.Overlay(zmap_file)
    with pytest.raises(volclip.Error, match="overlays: at most 4"):
        volclip.Scene(ch2_volume, overlays=[o] * 5)
    with pytest.raises(TypeError, match="overlays"):
        volclip.Scene(ch2_volume, overlays=[o, str(o.file)])
    with pytest.raises(TypeError, match="overlays"):
        volclip.Scene(ch2_volume, overlays="zmap.nii.gz")


def test_a_preset_cannot_name_values_in_memory(volclip, ch2_volume, zmap, tmp_path):
    scene = volclip.Scene(ch2_volume, overlays=[volclip.Overlay(zmap)])
    preset = tmp_path / "scene.json"
    with pytest.raises(volclip.Error, match=r"save_preset: overlays\[0\] \(nibabel image "):
        scene.save_preset(preset)
    assert not preset.exists()


# ---------------------------------------------------------------- clip_overlay


@pytest.fixture(scope="module")
def box_clip(volclip):
    return volclip.Clip.box((0, -130, 0), (100, 100, 100))


def test_overlay_keyword_is_deprecated_for_clip_overlay(volclip, ch2_volume, box_clip):
    with pytest.warns(DeprecationWarning, match="clip_overlay=") as record:
        old = volclip.Scene(ch2_volume, clips=[box_clip], overlay="wireframe")
    # The warning points at the call, not into the module.
    assert record[0].filename == __file__
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        new = volclip.Scene(ch2_volume, clips=[box_clip], clip_overlay="wireframe")
        off = volclip.Scene(ch2_volume, clips=[box_clip])
    camera = dict(size=(96, 96), azimuth=-50, elevation=25)
    old_picture, new_picture = old.render(**camera), new.render(**camera)
    np.testing.assert_array_equal(new_picture, old_picture)
    # The style reaches the renderer: a wireframe is drawn (else both could ignore it).
    assert changed_pixels(new_picture, off.render(**camera)) > 50


def test_clip_overlay_keyword_errors(volclip, ch2_volume, zmap_file):
    with pytest.raises(TypeError, match="clip_overlay"):
        volclip.Scene(ch2_volume, clip_overlay="wireframe", overlay="wireframe")
    with pytest.raises(TypeError, match=r"overlays=\[\.\.\.\]"):
        volclip.Scene(ch2_volume, overlay=volclip.Overlay(zmap_file))
    with pytest.raises(TypeError, match="overlays="):
        volclip.Scene(ch2_volume, overlay=[volclip.Overlay(zmap_file)])
    with pytest.raises(volclip.Error, match="clip_overlay wire: expected one of off"):
        volclip.Scene(ch2_volume, clip_overlay="wire")
    with pytest.raises(TypeError, match="clip_overlay"):
        volclip.Scene(ch2_volume, clip_overlay=1)
    with pytest.raises(TypeError, match="unexpected keyword argument 'colourbar'"):
        volclip.Scene(ch2_volume, colourbar=True)


def test_the_scene_docstring_names_the_new_keywords(volclip):
    doc = volclip.Scene.__doc__ + volclip.Scene.__init__.__doc__
    for word in ("overlays", "clip_overlay", "DeprecationWarning"):
        assert word in doc
    assert volclip.Overlay.__doc__.strip()


# ---------------------------------------------------------------- pictures
# These need the overlay parts of the scene library and of the renderers.


def top_cut_scene(volclip, volume, overlays=(), **kwargs):
    return volclip.Scene(volume, clips=[volclip.Clip.box(TOP_CUT["lo"], TOP_CUT["hi"])],
                         overlays=list(overlays), **kwargs)


def top_cut_picture(volclip, volume, overlays=(), **kwargs):
    return top_cut_scene(volclip, volume, overlays, **kwargs).render(size=SIZE, **FROM_ABOVE)


def changed_pixels(a, b):
    """Pixels whose RGB differs by more than 2 levels."""
    difference = np.abs(a[..., :3].astype(int) - b[..., :3].astype(int)).max(axis=2)
    return int(np.count_nonzero(difference > 2))


def coloured_pixels(picture, plain):
    """(pixels turned hot, pixels turned blue-green) against the plain picture: red rising over
    blue by 40 levels (hot's red and yellow), green or blue over red by 40 levels."""
    d = picture[..., :3].astype(int) - plain[..., :3].astype(int)
    hot = np.count_nonzero(d[..., 0] - d[..., 2] > 40)
    blue_green = np.count_nonzero(d[..., 1:].max(axis=2) - d[..., 0] > 40)
    return int(hot), int(blue_green)


@pytest.fixture(scope="module")
def plain_top_cut(volclip, ch2_volume):
    return top_cut_picture(volclip, ch2_volume)


def test_an_overlay_shows_in_the_picture(volclip, ch2_volume, zmap, plain_top_cut):
    """The cut face at z = 50 mm crosses both blobs at their peak: hot (red) on one side,
    blue-green on the other."""
    picture = top_cut_picture(volclip, ch2_volume, [volclip.Overlay(zmap)])
    hot, blue_green = coloured_pixels(picture, plain_top_cut)
    # Measured at 128 x 128: 21 hot, 23 blue-green pixels (each blob about 5 pixels across).
    assert hot > 10, f"the positive blob is not shown ({hot} hot pixels)"
    assert blue_green > 10, f"the negative blob is not shown ({blue_green} blue-green pixels)"


def test_a_nibabel_overlay_is_the_clis(volclip, ch2, ch2_volume, zmap, zmap_file, volclip_binary,
                                       tmp_path, plain_top_cut):
    """Scene(overlays=[Overlay(img)]) against `volclip render --overlay FILE` of the image saved
    by nibabel: the same float32 values (written and read back bit for bit, the affine exact in
    the header's float32) rendered by the same code, so the pictures are equal exactly, as the
    plain scenes of test_cli_agreement are."""
    picture = top_cut_picture(volclip, ch2_volume, [volclip.Overlay(zmap)])
    output = tmp_path / "overlay.png"
    run_cli(volclip_binary, "render", "--volume", ch2, "--overlay", zmap_file,
            "--clip-shape", TOP_CUT_FLAG, "--size", f"{SIZE[0]}x{SIZE[1]}",
            "--azimuth", FROM_ABOVE["azimuth"], "--elevation", FROM_ABOVE["elevation"],
            "--output", output)
    expected = read_png(output)
    np.testing.assert_array_equal(picture[..., :3], expected[..., :3])
    assert sum(coloured_pixels(picture, plain_top_cut)) > 25, "the overlay is not in the picture"


def test_an_overlay_of_a_path_is_that_of_its_image(volclip, ch2_volume, zmap, zmap_file,
                                                   plain_top_cut):
    by_path = top_cut_picture(volclip, ch2_volume, [volclip.Overlay(zmap_file)])
    by_image = top_cut_picture(volclip, ch2_volume, [volclip.Overlay(zmap)])
    np.testing.assert_array_equal(by_path, by_image)
    assert sum(coloured_pixels(by_path, plain_top_cut)) > 25, "the overlay is not in the picture"


def test_overlay_arguments_change_the_picture(volclip, ch2_volume, zmap):
    default = top_cut_picture(volclip, ch2_volume, [volclip.Overlay(zmap)])
    for kwargs in (dict(threshold=1.0), dict(style="on-top"), dict(clipped=False),
                   dict(colours="viridis"), dict(opacity=1.0)):
        other = top_cut_picture(volclip, ch2_volume, [volclip.Overlay(zmap, **kwargs)])
        changed = changed_pixels(other, default)
        # Measured at 128 x 128: 23 (viridis) to 122 (threshold 1) pixels.
        assert changed > 10, f"{kwargs} does not change the picture ({changed} pixels)"


def test_a_lower_threshold_colours_more(volclip, ch2_volume, zmap, plain_top_cut):
    counts = []
    for low in (4.0, 1.0):
        picture = top_cut_picture(volclip, ch2_volume, [volclip.Overlay(zmap, threshold=(low, 6.0))])
        counts.append(sum(coloured_pixels(picture, plain_top_cut)))
    assert counts[1] > counts[0] > 0, f"coloured pixels at thresholds 4 and 1: {counts}"


def test_a_saved_preset_keeps_the_overlays(volclip, ch2_volume, zmap_file, tmp_path,
                                           plain_top_cut):
    """save_preset writes the overlay (its file); from_preset renders the
    same picture (the preset code of the scene library carries them)."""
    overlay = volclip.Overlay(zmap_file, threshold=(2, 6), colours="red-yellow")
    scene = top_cut_scene(volclip, ch2_volume, [overlay])
    picture = scene.render(size=SIZE, **FROM_ABOVE)
    preset = tmp_path / "overlay.json"
    scene.save_preset(preset)
    # Paths may be written relative to the preset: its name is there.
    assert zmap_file.name in json.dumps(json.loads(preset.read_text()))
    again = volclip.Scene.from_preset(preset).render(size=SIZE, **FROM_ABOVE)
    np.testing.assert_array_equal(again, picture)
    assert sum(coloured_pixels(picture, plain_top_cut)) > 25, "the overlay is not in the picture"
