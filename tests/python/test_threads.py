"""Renders from two Python threads at once are right (the single-threaded pictures) and never
crash; the GIL is released while rendering, so other Python threads run meanwhile."""

import threading
import time

import numpy as np
import pytest

from conftest import HIPPOCAMPI

SIZE = (96, 96)
AZIMUTHS = (0, 40, 80, 120)


def run_threads(targets):
    errors = []

    def guarded(target):
        try:
            target()
        except BaseException as e:  # reported below, with the thread's exception
            errors.append(e)

    threads = [threading.Thread(target=guarded, args=(t,)) for t in targets]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=300)
    assert not any(t.is_alive() for t in threads), "a render thread did not finish (deadlock?)"
    if errors:
        raise errors[0]


@pytest.fixture(scope="module")
def scenes(volclip, ch2_volume, aal_labels):
    return {
        "plain": volclip.Scene(ch2_volume),
        "probe": volclip.Scene(ch2_volume, labels=aal_labels, clips=[volclip.Clip.labels(HIPPOCAMPI, mode="probe")]),
    }


@pytest.fixture(scope="module")
def references(scenes):
    return {(name, az): scene.render(size=SIZE, azimuth=az, elevation=15)
            for name, scene in scenes.items() for az in AZIMUTHS}


def test_one_scene_from_two_threads(scenes, references):
    results = {0: [], 1: []}

    def worker(index):
        def run():
            for repeat in range(3):
                for az in AZIMUTHS[index::2]:
                    results[index].append((az, scenes["plain"].render(size=SIZE, azimuth=az, elevation=15)))
        return run

    run_threads([worker(0), worker(1)])
    assert len(results[0]) + len(results[1]) == 3 * len(AZIMUTHS)
    for index in results:
        for az, rgba in results[index]:
            assert np.array_equal(rgba, references[("plain", az)]), f"thread {index}, azimuth {az}: another picture"


def test_two_scenes_from_two_threads(scenes, references):
    results = []
    lock = threading.Lock()

    def worker(name):
        def run():
            for az in AZIMUTHS:
                rgba = scenes[name].render(size=SIZE, azimuth=az, elevation=15)
                with lock:
                    results.append((name, az, rgba))
        return run

    run_threads([worker("plain"), worker("probe")])
    assert len(results) == 2 * len(AZIMUTHS)
    for name, az, rgba in results:
        assert np.array_equal(rgba, references[(name, az)]), f"{name}, azimuth {az}: another picture"
    # The two scenes are not one picture (a mix-up of scenes would show here).
    assert not np.array_equal(references[("plain", 40)], references[("probe", 40)])


def test_building_and_rendering_at_once(volclip, ch2, aal, references, scenes):
    """One thread loads and builds a clipped scene while another renders."""
    built = {}

    def build():
        vol = volclip.load_volume(str(ch2))
        labels = volclip.load_labels(str(aal))
        scene = volclip.Scene(vol, labels=labels, clips=[volclip.Clip.labels(HIPPOCAMPI, mode="probe")])
        built["probe"] = scene.render(size=SIZE, azimuth=40, elevation=15)

    rendered = []

    def render():
        for az in AZIMUTHS:
            rendered.append((az, scenes["plain"].render(size=SIZE, azimuth=az, elevation=15)))

    run_threads([build, render])
    assert np.array_equal(built["probe"], references[("probe", 40)])
    for az, rgba in rendered:
        assert np.array_equal(rgba, references[("plain", az)])


def test_the_gil_is_released_while_rendering(volclip, ch2_volume):
    """A Python thread keeps running while the main thread renders: with the GIL held for the
    whole render, its longest pause would be about a render's time."""
    scene = volclip.Scene(ch2_volume, tf="mr-translucent")
    scene.render(size=(64, 64))  # the GL context and the upload, before timing
    start = time.perf_counter()
    scene.render(size=(384, 384))
    render_s = time.perf_counter() - start
    assert render_s > 0.02, f"a 384x384 render took {render_s * 1000:.1f} ms: too short to tell"

    stop = threading.Event()
    ticks = []

    def ticker():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    thread = threading.Thread(target=ticker)
    thread.start()
    try:
        time.sleep(0.02)
        for _ in range(3):
            scene.render(size=(384, 384))
    finally:
        stop.set()
        thread.join()
    gaps = np.diff(np.asarray(ticks))
    assert len(gaps) > 10
    assert gaps.max() < 0.5 * render_s, (f"the other thread paused {gaps.max() * 1000:.0f} ms during "
                                         f"renders of {render_s * 1000:.0f} ms: the GIL was held")


def test_reading_a_scene_while_another_thread_rebuilds_it(volclip):
    """warnings, volume, labels and repr read the scene under its mutex: a thread moving a clip
    (each render rebuilds the clip) never makes a reader crash or raise. In a fresh interpreter,
    so that a crash fails this test instead of ending pytest."""
    from conftest import assert_isolated
    assert_isolated("""
        import threading, time
        a = np.zeros((24, 20, 16), np.float32)
        a[6:18, 5:15, 4:12] = 100.0
        vol = volclip.Volume.from_array(a, np.eye(4))
        clip = volclip.Clip.sphere((12, 10, 8), 4, technique="voxel-binary")
        scene = volclip.Scene(vol, clips=[clip])
        errors = []
        stop = time.monotonic() + 2.0

        def guarded(fn):
            def run():
                try:
                    fn()
                except BaseException as e:
                    errors.append(e)
            return run

        def mover():
            k = 0
            while time.monotonic() < stop:
                clip.translate = (k % 5 * 0.5, 0.0, 0.0)
                scene.render(size=(8, 8), renderer="reference")
                k += 1

        def reader():
            while time.monotonic() < stop:
                assert isinstance(scene.warnings, list)
                assert scene.volume is not None
                assert scene.labels is None
                assert "volclip.Scene" in repr(scene)

        threads = [threading.Thread(target=guarded(f)) for f in (mover, reader, reader, reader)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(timeout=120)
        assert not any(t.is_alive() for t in threads), "a thread did not finish (deadlock?)"
        if errors:
            raise errors[0]
    """, timeout=180)
