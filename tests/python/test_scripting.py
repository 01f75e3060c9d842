"""The module as researchers script it (docs/python.md): Ctrl-C stops long renders and meshes
within a second, pictures drawn in bands are the pictures drawn whole, errors name the argument,
wrong types give one-line TypeErrors, real signatures, nibabel both ways, a T1 given as labels
warns, American spellings, and the camera's target and view-up."""

import inspect
import json
import pathlib
import warnings

import numpy as np
import pytest

from conftest import HIPPOCAMPI, assert_isolated, object_pixels, run_python


# ---------------------------------------------------------------- Ctrl-C

# In a fresh interpreter, so that a SIGINT that came too late cannot end pytest itself. A timer
# thread sends SIGINT to the process `delay` seconds into `call()`; printed: the seconds from
# the signal to the KeyboardInterrupt, and how long the call took when it was not interrupted.
_INTERRUPT = """
import json, os, signal, threading, time
import numpy as np, volclip
T = "/usr/share/mricron/templates"

def time_to_interrupt(call, delay):
    sent = []
    def send():
        sent.append(time.monotonic())
        os.kill(os.getpid(), signal.SIGINT)
    timer = threading.Timer(delay, send)
    timer.start()
    try:
        call()
    except KeyboardInterrupt:
        return time.monotonic() - sent[0]
    finally:
        timer.cancel()
    raise AssertionError("the call ended before the signal came")

def timed(call):
    start = time.monotonic()
    call()
    return time.monotonic() - start
"""


def _interrupt_result(code, timeout=300):
    result = run_python(_INTERRUPT + code, timeout=timeout)
    assert result.returncode == 0, f"exit code {result.returncode}\n{result.stderr[-3000:]}"
    return json.loads(result.stdout.strip().splitlines()[-1])


def test_ctrl_c_stops_a_large_render_within_a_second(volclip, ch2):
    # The whole 4096x4096 render's time is estimated from a 1024x1024 one drawn whole: the
    # picture's pixels take about the same time each.
    r = _interrupt_result(f"""
scene = volclip.Scene(volclip.load_volume({str(ch2)!r}))
volclip._volclip._render_band_pixels(0)
whole = timed(lambda: scene.render(size=(1024, 1024))) * 16
volclip._volclip._render_band_pixels(1 << 18)
delay = min(1.0, whole / 4)
latency = time_to_interrupt(lambda: scene.render(size=(4096, 4096)), delay) if whole > 2.5 else None
print(json.dumps({{"whole": whole, "delay": delay, "latency": latency}}))
""")
    if r["latency"] is None:
        pytest.skip(f"this GPU renders 4096x4096 in {r['whole']:.2f} s: too fast to interrupt")
    # Without the bands, the KeyboardInterrupt would come when the render ends.
    assert r["whole"] - r["delay"] > 1.0, r
    assert r["latency"] < 1.0, f"Ctrl-C took {r['latency']:.2f} s to stop a 4096x4096 render: {r}"


def test_ctrl_c_stops_mesh_within_a_second(volclip, aal):
    # Decimated: the quadric decimation takes most of the time (5 s here), in steps of a few
    # thousand collapses.
    r = _interrupt_result(f"""
labels = volclip.load_labels({str(aal)!r})
whole = timed(lambda: volclip.mesh(labels, labels.ids, decimate=0.5))
delay = whole / 2
latency = time_to_interrupt(lambda: volclip.mesh(labels, labels.ids, decimate=0.5), delay)
print(json.dumps({{"whole": whole, "delay": delay, "latency": latency}}))
""")
    assert r["whole"] - r["delay"] > 1.0, f"meshing the AAL labels is too quick to test: {r}"
    assert r["latency"] < 1.0, f"Ctrl-C took {r['latency']:.2f} s to stop mesh(): {r}"


@pytest.fixture
def band_pixels(volclip):
    """Sets the render's band size for a test, and restores it."""
    old = volclip._volclip._render_band_pixels(1 << 18)
    volclip._volclip._render_band_pixels(old)
    yield volclip._volclip._render_band_pixels
    volclip._volclip._render_band_pixels(old)


def test_a_render_just_above_the_banding_threshold_is_banded_and_the_same(
        volclip, ch2_volume, aal_labels, band_pixels):
    # 1030x1030 is above 4 * 2^18 pixels: drawn in bands by default. A cut (the clip program
    # inside the clip's screen rectangle, the plain one outside) and tags, so that every kind
    # of rectangle meets the bands' edges.
    scene = volclip.Scene(ch2_volume, aal_labels, clips=[volclip.Clip.labels(HIPPOCAMPI)],
                          tags=volclip.Tags(labels=HIPPOCAMPI))
    band_pixels(1 << 18)
    banded = scene.render(size=(1030, 1030), azimuth=30, elevation=10)
    bands = volclip._volclip._last_render_bands()
    band_pixels(0)
    whole = scene.render(size=(1030, 1030), azimuth=30, elevation=10)
    assert volclip._volclip._last_render_bands() == 1
    assert bands >= 4, f"the render was drawn in {bands} band(s)"
    assert object_pixels(whole) > 100_000
    assert np.array_equal(banded, whole), \
        f"{np.count_nonzero(np.any(banded != whole, axis=2))} pixels differ"


def test_thin_bands_draw_the_same_picture(volclip, ch2_volume, aal_labels, band_pixels):
    # Bands of 4 rows (the least), an odd size, a probe and an overlay drawn on top.
    scene = volclip.Scene(ch2_volume, aal_labels,
                          clips=[volclip.Clip.labels(HIPPOCAMPI, mode="probe")],
                          overlays=[volclip.Overlay(ch2_volume, style="on-top", threshold=60)])
    band_pixels(0)
    whole = scene.render(size=(203, 157), azimuth=90, elevation=30)
    band_pixels(100)
    banded = scene.render(size=(203, 157), azimuth=90, elevation=30)
    assert volclip._volclip._last_render_bands() == (157 + 3) // 4
    assert object_pixels(whole) > 200
    assert np.array_equal(banded, whole)


# ---------------------------------------------------------------- errors name the argument


def test_an_absent_label_names_the_clip_and_what_is_present(volclip, ch2_volume, aal_labels):
    with pytest.raises(volclip.Error) as e:
        volclip.Scene(ch2_volume, aal_labels, clips=[volclip.Clip.labels([999])])
    message = str(e.value)
    assert message.startswith("clips[0]: label 999 not present"), message
    assert "1-116" in message and "closest present" not in message, message

    # Between present ids: the nearest, with their names.
    ids = np.zeros((8, 8, 8), np.uint8)
    ids[0, 0, :4] = [1, 2, 10, 11]
    labels = volclip.LabelMap.from_array(ids, np.eye(4),
                                         names={1: "a", 2: "b", 10: "j", 11: "k", 5: "e"})
    vol = volclip.Volume.from_array(np.arange(512, dtype=np.float32).reshape(8, 8, 8), np.eye(4))
    with pytest.raises(volclip.Error) as e:
        volclip.Scene(vol, labels, clips=[volclip.Clip.sphere((3, 3, 3), 2),
                                          volclip.Clip.labels([5])])
    message = str(e.value)
    assert message.startswith("clips[1]: label 5 not present"), message
    assert "2 b, 10 j" in message and "names 5 e" in message, message

    with pytest.raises(volclip.Error, match=r"^ids: label 999 not present"):
        volclip.mesh(aal_labels, [999])
    with pytest.raises(volclip.Error, match=r"^fade\.labels: label 999 not present"):
        volclip.Scene(ch2_volume, aal_labels, fade=volclip.Fade([999]))


def test_tags_errors_name_the_tags_argument(volclip, ch2_volume, aal_labels):
    cases = [({"colours": {999: "#ff0000"}}, "tags.colours"),
             ({"opacities": {999: 0.5}}, "tags.opacities"),
             ({"transfer_functions": {999: "mr-translucent"}}, "tags.transfer_functions"),
             ({"labels": [37], "hidden": [38]}, "tags.hidden"),
             ({"labels": [999]}, "tags.labels")]
    for arguments, name in cases:
        with pytest.raises(volclip.Error) as e:
            volclip.Scene(ch2_volume, aal_labels, tags=volclip.Tags(**arguments))
        message = str(e.value)
        assert message.startswith(name + ":") and "styles" not in message, (arguments, message)


def test_label_map_names_say_their_keys_are_ids(volclip):
    with pytest.raises(TypeError) as e:
        volclip.LabelMap.from_array(np.ones((4, 4, 4), np.uint8), np.eye(4), names={"x": "y"})
    assert "names: the keys are label ids" in str(e.value) and "'x'" in str(e.value)
    with pytest.raises(TypeError, match="colours: the keys are label ids"):
        volclip.LabelMap.from_array(np.ones((4, 4, 4), np.uint8), np.eye(4),
                                    colours={"x": "#ff0000"})


# ---------------------------------------------------------------- wrong types


def test_wrong_types_are_one_line_type_errors_naming_the_argument():
    assert_isolated("""
vol = volclip.load_volume(T / "ch2.nii.gz")
labels = volclip.load_labels(T / "aal.nii.gz")
scene = volclip.Scene(vol)
cases = [
    ("load_volume: frame", volclip.load_volume, (T / "ch2.nii.gz",), {"frame": "0"}),
    ("load_volume: path", volclip.load_volume, (123,), {}),
    ("load_labels: allow_outside_data", volclip.load_labels, (T / "aal.nii.gz",),
     {"allow_outside_data": "yes"}),
    ("Scene: volume", volclip.Scene, (np.zeros((4, 4, 4)),), {}),
    ("Scene: step", volclip.Scene, (vol,), {"step": "fine"}),
    ("Scene: smooth", volclip.Scene, (vol,), {"smooth": 2.5}),
    ("Scene: tf", volclip.Scene, (vol,), {"tf": 3}),
    ("Scene.render: azimuth", scene.render, (), {"azimuth": "left"}),
    ("Scene.render: alpha", scene.render, (), {"alpha": "no"}),
    ("Scene.render_turntable: n", scene.render_turntable, (2.5,), {}),
    ("Clip.sphere: radius", volclip.Clip.sphere, ((0, 0, 0), "big"), {}),
    ("Clip.labels: mode", volclip.Clip.labels, ([37],), {"mode": 1}),
    ("Tags: opacity", volclip.Tags, (), {"opacity": "opaque"}),
    ("Fade: resolution", volclip.Fade, ([37],), {"resolution": 64.5}),
    ("Overlay: opacity", volclip.Overlay, (vol,), {"opacity": "half"}),
    ("mesh: smooth", volclip.mesh, (labels, [37]), {"smooth": "a lot"}),
    ("voxelize: kind", volclip.voxelize, (labels, [37]), {"kind": 2}),
    ("Tags: got an unexpected keyword argument 'colr'", volclip.Tags, (), {"colr": {}}),
    ("Clip.scale: expected a number", setattr, (volclip.Clip.sphere((0, 0, 0), 5), "scale", "x"),
     {}),
]
for start, fn, args, kwargs in cases:
    e = expect_raises(TypeError, fn, *args, **kwargs)
    message = str(e)
    assert message.startswith(start), (start, message)
    assert "incompatible function arguments" not in message, message
    if "unexpected" not in start:
        assert "expected" in message and "got" in message, message
""")


def test_signatures_show_the_parameters(volclip):
    def names(fn):
        return list(inspect.signature(fn).parameters)

    assert names(volclip.load_volume) == ["path", "frame", "series", "allow_outside_data"]
    assert names(volclip.Scene.render) == ["self", "size", "azimuth", "elevation", "zoom",
                                           "background", "renderer", "alpha", "target",
                                           "view_up", "frame", "frame_margin"]
    assert names(volclip.Scene)[:3] == ["volume", "labels", "tf"]
    assert inspect.signature(volclip.Scene.render).parameters["size"].default == (512, 512)
    assert names(volclip.Clip.sphere) == ["centre", "radius", "technique", "mode"]
    assert "colours" in names(volclip.Tags) and "width" in names(volclip.Fade)
    assert names(volclip.mesh) == ["labels", "ids", "smooth", "decimate", "progress"]
    # The docstring is the extension's, without pybind11's signature line.
    assert volclip.load_volume.__doc__.lstrip().startswith("Read a volume")


# ---------------------------------------------------------------- nibabel


def test_volumes_and_label_maps_are_arrays_for_numpy_and_nibabel(volclip, nib, ch2, aal,
                                                                 ch2_volume, aal_labels):
    for obj, path, dtype in [(ch2_volume, ch2, np.float32), (aal_labels, aal, np.uint16)]:
        img = nib.load(str(path))
        assert obj.affine.dtype == np.float64 and obj.affine.shape == (4, 4)
        np.testing.assert_allclose(obj.affine, img.affine, atol=1e-4)
        assert obj.shape == img.shape[:3] and obj.dtype == dtype
        data = np.asarray(obj)
        assert data.shape == img.shape[:3] and data.dtype == dtype
        # Integer files: the stored form is exact.
        assert np.array_equal(data, img.get_fdata()), path
        assert np.asarray(obj, dtype=np.float64).dtype == np.float64
        back = obj.to_nibabel()
        assert isinstance(back, nib.Nifti1Image)
        np.testing.assert_allclose(back.affine, img.affine, atol=1e-4)
        assert np.array_equal(back.get_fdata(), img.get_fdata())


def test_scenes_take_nibabel_images_and_paths(volclip, nib, ch2, aal, ch2_volume, aal_labels):
    clips = [volclip.Clip.labels(HIPPOCAMPI, mode="probe")]
    expected = volclip.Scene(ch2_volume, aal_labels, clips=clips).render(size=(96, 96))
    assert object_pixels(expected) > 100
    for volume, labels in [(nib.load(str(ch2)), nib.load(str(aal))),
                           (pathlib.Path(ch2), pathlib.Path(aal))]:
        # A nibabel image has no label table: the clip gives ids.
        picture = volclip.Scene(volume, labels, clips=clips).render(size=(96, 96))
        assert np.array_equal(picture, expected), type(volume).__name__
    zmap = nib.Nifti1Image(np.asarray(nib.load(str(ch2)).dataobj, np.float32) / 50,
                           nib.load(str(ch2)).affine)
    with_overlay = volclip.Scene(pathlib.Path(ch2), overlays=[volclip.Overlay(zmap)])
    assert not np.array_equal(with_overlay.render(size=(96, 96)),
                              volclip.Scene(ch2).render(size=(96, 96)))


def test_a_t1_loaded_as_labels_warns(volclip, nib, ch2, aal, tmp_path):
    with pytest.warns(UserWarning, match="does not look like a label map") as record:
        volclip.load_labels(ch2)
    message = str(record[0].message)
    assert "248 distinct values" in message and "neighbouring voxels" in message, message
    assert "float" not in message, message
    assert record[0].filename == __file__, "the warning does not point at the call"
    img = nib.load(str(ch2))
    as_float = tmp_path / "ch2-float.nii.gz"
    nib.save(nib.Nifti1Image(np.asarray(img.dataobj).astype(np.float32), img.affine), as_float)
    with pytest.warns(UserWarning, match="stored as float32 data"):
        volclip.load_labels(as_float)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        volclip.load_labels(aal)


# ---------------------------------------------------------------- spellings


def test_american_spellings(volclip, ch2_volume, aal_labels):
    british = volclip.Scene(ch2_volume, aal_labels,
                            tags=volclip.Tags(labels=HIPPOCAMPI, colours={37: "#00ff00"}))
    american = volclip.Scene(ch2_volume, aal_labels,
                             tags=volclip.Tags(labels=HIPPOCAMPI, colors={37: "#00ff00"}))
    assert np.array_equal(british.render(size=(64, 64), azimuth=90),
                          american.render(size=(64, 64), azimuth=90))
    sphere = volclip.Clip.sphere(center=(1, 2, 3), radius=4)
    assert "1,2,3" in repr(sphere)
    labels = volclip.LabelMap.from_array(np.ones((4, 4, 4), np.uint8), np.eye(4),
                                         colors={1: (1, 0, 0)})
    assert labels.colors == labels.colours == {1: (1.0, 0.0, 0.0)}
    overlay = volclip.Overlay(ch2_volume, colors="cool", negative_colors="grey")
    assert (overlay.colours, overlay.negative_colours) == ("cool", "grey")
    with pytest.raises(TypeError, match="both colours= and colors="):
        volclip.Tags(colours={37: "#ff0000"}, colors={37: "#ff0000"})
    with pytest.raises(TypeError, match="both centre= and center="):
        volclip.Clip.sphere(centre=(0, 0, 0), center=(0, 0, 0), radius=1)


# ---------------------------------------------------------------- the camera


def test_the_camera_target_and_view_up(volclip, ch2_volume):
    scene = volclip.Scene(ch2_volume)
    front = scene.render(size=(128, 128))
    centre = ch2_volume.world_from_voxel @ np.r_[(np.array(ch2_volume.dims) - 1) / 2, 1]
    assert np.array_equal(scene.render(size=(128, 128), target=tuple(centre[:3])), front)
    # 30 mm to the patient's right, the picture's left seen from the front: looked at, that
    # point comes to the middle, and the head moves to the picture's right...
    moved = scene.render(size=(128, 128), target=tuple(centre[:3] + [30, 0, 0]))
    columns = lambda p: np.nonzero(p[..., :3].max(axis=(0, 2)) > 2)[0]
    assert columns(moved).mean() > columns(front).mean() + 10
    # ... an up of +x (the patient's right, at the picture's left from the front) turns the
    # picture a quarter clockwise.
    turned = scene.render(size=(128, 128), view_up=(1, 0, 0))
    difference = np.abs(turned.astype(int) - np.rot90(front, k=-1).astype(int))
    # Exact on llvmpipe; the turned camera's matrices round otherwise, which a GPU's arithmetic
    # may show as a level here and there.
    assert difference.max() <= 2, difference.max()
    assert not np.array_equal(turned, front)
    with pytest.raises(volclip.Error, match="^view_up: "):
        scene.render(size=(16, 16), view_up=(0, 1, 0))
    # The movie's frames take the camera as render() does (A is 255 there).
    frame = next(iter(scene.frames(turntable=90, duration=1, fps=2, size=(128, 128),
                                   target=tuple(centre[:3] + [30, 0, 0]))))
    assert np.array_equal(frame[..., :3], moved[..., :3])
    assert np.array_equal(scene.render_turntable(2, size=(128, 128), view_up=(1, 0, 0))[0],
                          turned)
