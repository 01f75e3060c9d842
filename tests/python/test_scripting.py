"""The module as researchers script it (docs/python.md): Ctrl-C stops long renders and meshes
within a second, pictures drawn in bands are the pictures drawn whole, errors name the
argument, and the camera's target and view-up."""

import json

import numpy as np
import pytest

from conftest import HIPPOCAMPI, object_pixels, run_python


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
