"""Input hostile to the bindings raises, and never crashes the interpreter.

Each case runs in a fresh interpreter (conftest.assert_isolated), so that a crash (a signal)
fails that case instead of ending pytest. Bad values raise `volclip.Error` (a ValueError), bad
types `TypeError`, missing files `FileNotFoundError` naming the file; every message is one line.
Where the contract allows either of two outcomes (a NaN volume may be refused or rendered), the
case accepts both and checks what comes out.
"""

import pytest

from conftest import assert_isolated

# A small volume, its affine and a scene, defined in each case that needs them.
SMALL = """
        vol_array = np.zeros((24, 20, 16), np.float32)
        vol_array[6:18, 5:15, 4:12] = 100.0
        affine = np.diag([1.0, 1.0, 1.0, 1.0])
        vol = volclip.Volume.from_array(vol_array, affine)
"""

CASES = {
    # --- arrays of the wrong shape
    "2d-array": """
        expect_raises((volclip.Error, TypeError), volclip.Volume.from_array, np.zeros((8, 8), np.float32), np.eye(4))
    """,
    "4d-array": """
        expect_raises((volclip.Error, TypeError), volclip.Volume.from_array, np.zeros((8, 8, 8, 3), np.float32), np.eye(4))
    """,
    "0d-and-empty-arrays": """
        expect_raises((volclip.Error, TypeError), volclip.Volume.from_array, np.float32(3), np.eye(4), one_line=False)
        expect_raises((volclip.Error, TypeError), volclip.Volume.from_array, np.zeros((0, 8, 8), np.float32), np.eye(4))
    """,
    "labels-2d-and-4d": """
        expect_raises((volclip.Error, TypeError), volclip.LabelMap.from_array, np.zeros((8, 8), np.int32), np.eye(4))
        expect_raises((volclip.Error, TypeError), volclip.LabelMap.from_array, np.ones((8, 8, 8, 2), np.int32), np.eye(4))
    """,
    # --- values
    "nan-and-inf-values": SMALL + """
        for bad in (np.nan, np.inf, -np.inf):
            a = vol_array.copy()
            a[10, 10, 8] = bad
            a[0, 0, 0] = bad
            try:
                v = volclip.Volume.from_array(a, affine)
            except volclip.Error as e:
                assert "\\n" not in str(e).strip()
                continue
            rgba = volclip.Scene(v).render(size=(32, 32))
            assert rgba.shape == (32, 32, 4) and rgba.dtype == np.uint8
    """,
    "all-nan-volume": """
        a = np.full((8, 8, 8), np.nan, np.float32)
        try:
            v = volclip.Volume.from_array(a, np.eye(4))
        except volclip.Error:
            pass
        else:
            rgba = volclip.Scene(v).render(size=(16, 16))
            assert rgba.shape == (16, 16, 4)
    """,
    "label-arrays-of-floats": """
        fractional = np.zeros((8, 8, 8), np.float32)
        fractional[2:5, 2:5, 2:5] = 1.5
        expect_raises((volclip.Error, TypeError), volclip.LabelMap.from_array, fractional, np.eye(4))
        nan_labels = np.zeros((8, 8, 8), np.float64)
        nan_labels[1, 1, 1] = np.nan
        expect_raises((volclip.Error, TypeError), volclip.LabelMap.from_array, nan_labels, np.eye(4))
        # Whole numbers in floats may be taken as labels; then their IDs are those numbers.
        whole = np.zeros((8, 8, 8), np.float32)
        whole[2:5, 2:5, 2:5] = 3.0
        try:
            labels = volclip.LabelMap.from_array(whole, np.eye(4))
        except (volclip.Error, TypeError):
            pass
        else:
            assert list(labels.ids) == [3]
    """,
    "negative-and-huge-label-ids": """
        a = np.zeros((8, 8, 8), np.int32)
        a[1, 1, 1] = -4
        expect_raises(volclip.Error, volclip.LabelMap.from_array, a, np.eye(4))
        a[1, 1, 1] = 70000
        expect_raises(volclip.Error, volclip.LabelMap.from_array, a, np.eye(4))
    """,
    # --- affines
    "singular-affine": """
        a = np.ones((8, 8, 8), np.float32)
        singular = np.diag([1.0, 0.0, 1.0, 1.0])
        expect_raises(volclip.Error, volclip.Volume.from_array, a, singular)
        rank_one = np.eye(4)
        rank_one[:3, :3] = 1.0
        expect_raises(volclip.Error, volclip.Volume.from_array, a, rank_one)
        expect_raises(volclip.Error, volclip.LabelMap.from_array, a.astype(np.int32), singular)
    """,
    "nan-and-badly-shaped-affines": """
        a = np.ones((8, 8, 8), np.float32)
        nan_affine = np.eye(4)
        nan_affine[0, 3] = np.nan
        expect_raises(volclip.Error, volclip.Volume.from_array, a, nan_affine)
        inf_affine = np.eye(4)
        inf_affine[1, 1] = np.inf
        expect_raises(volclip.Error, volclip.Volume.from_array, a, inf_affine)
        expect_raises((volclip.Error, TypeError), volclip.Volume.from_array, a, np.eye(3))
        expect_raises((volclip.Error, TypeError), volclip.Volume.from_array, a, np.eye(4)[:3])
    """,
    # --- render arguments
    "zero-and-negative-sizes": SMALL + """
        scene = volclip.Scene(vol)
        for size in ((0, 10), (10, 0), (0, 0)):
            expect_raises(volclip.Error, scene.render, size=size)
        for size in ((-1, 5), (5, -1)):
            expect_raises((volclip.Error, TypeError), scene.render, size=size)
        expect_raises(volclip.Error, scene.render, size=(100000, 100000))
        expect_raises((volclip.Error, TypeError), scene.render, size=(10,))
        expect_raises(volclip.Error, scene.render_turntable, 0, size=(8, 8))
        expect_raises((volclip.Error, TypeError), scene.render_turntable, -3, size=(8, 8))
        # Still usable after all that.
        assert scene.render(size=(12, 10)).shape == (10, 12, 4)
    """,
    "bad-camera-and-names": SMALL + """
        scene = volclip.Scene(vol)
        expect_raises(volclip.Error, scene.render, size=(8, 8), elevation=120)
        expect_raises(volclip.Error, scene.render, size=(8, 8), zoom=0)
        expect_raises(volclip.Error, scene.render, size=(8, 8), zoom=-1)
        expect_raises(volclip.Error, scene.render, size=(8, 8), azimuth=float("nan"))
        expect_raises(volclip.Error, scene.render, size=(8, 8), renderer="cpu-but-wrong")
        expect_raises(volclip.Error, volclip.Scene, vol, tf="no-such-tf")
        expect_raises(volclip.Error, volclip.Clip.sphere, (0, 0, 0), -1)
        expect_raises(volclip.Error, volclip.Clip.sphere, (0, 0, 0), 0)
        expect_raises(volclip.Error, volclip.Clip.box, (0, 0, 0), (0, 0, 0))
        expect_raises(volclip.Error, volclip.Clip.plane, (0, 0, 0), (0, 0, 0))
        expect_raises(volclip.Error, volclip.Clip.sphere, (0, 0, 0), 5, technique="no-such-technique")
        expect_raises(volclip.Error, volclip.Clip.sphere, (0, 0, 0), 5, mode="sideways")
    """,
    "too-many-clip-objects-and-bad-csg": SMALL + """
        spheres = [volclip.Clip.sphere((12, 10, 8), r) for r in (2, 3, 4, 5, 6)]
        expect_raises(volclip.Error, volclip.Scene, vol, clips=spheres)
        expect_raises(volclip.Error, volclip.Scene, vol, clips=spheres[:2], csg=["xor"])
    """,
    "clip-labels-not-in-the-map": SMALL + """
        lab = np.zeros((24, 20, 16), np.uint8)
        lab[6:12, 5:10, 4:8] = 3
        labels = volclip.LabelMap.from_array(lab, affine)
        e = expect_raises(volclip.Error, lambda: volclip.Scene(vol, labels=labels,
                          clips=[volclip.Clip.labels([9999])]).render(size=(8, 8)))
        e = expect_raises(volclip.Error, lambda: volclip.Scene(vol, labels=labels,
                          clips=[volclip.Clip.labels(["No_Such_Label"])]).render(size=(8, 8)))
        # Clip labels without a label map.
        expect_raises(volclip.Error, lambda: volclip.Scene(vol, clips=[volclip.Clip.labels([3])]).render(size=(8, 8)))
    """,
    # The values of a scene's spec are checked by the scene library (scene::validate), and the
    # message names the argument that set each, as it names a flag on the command line.
    "spec-values-name-their-argument": SMALL + """
        for kwargs, argument in ((dict(window=0), "window"), (dict(window=-5.0), "window"),
                                 (dict(level=float("nan")), "level"), (dict(step=0.001), "step"),
                                 (dict(step=9.0), "step"), (dict(clip_resolution=5000), "clip_resolution"),
                                 (dict(smooth=-1), "smooth"), (dict(decimate=2.0), "decimate"),
                                 (dict(peel_layers=1), "peel_layers")):
            e = expect_raises(volclip.Error, volclip.Scene, vol, **kwargs)
            assert str(e).startswith(argument + ": "), (kwargs, str(e))
        scene = volclip.Scene(vol)
        for kwargs, argument in ((dict(elevation=120), "elevation"), (dict(zoom=0), "zoom"),
                                 (dict(zoom=-1), "zoom"), (dict(azimuth=float("inf")), "azimuth")):
            e = expect_raises(volclip.Error, scene.render, size=(8, 8), renderer="reference", **kwargs)
            assert str(e).startswith(argument + ": "), (kwargs, str(e))
        e = expect_raises(volclip.Error, scene.render_turntable, 2, size=(8, 8), elevation=-91,
                          renderer="reference")
        assert str(e).startswith("elevation: "), str(e)
        # Parts of labels without a label map: the part, and labels= as what it needs.
        for kwargs, argument in ((dict(clips=[volclip.Clip.labels([3])]), "clips[0]"),
                                 (dict(clips=[volclip.Clip.labels(["Hippocampus_L"])]), "clips[0]"),
                                 (dict(tags=volclip.Tags()), "tags: "),
                                 (dict(fade=volclip.Fade([3])), "fade: ")):
            e = expect_raises(volclip.Error, volclip.Scene, vol, **kwargs)
            assert str(e).startswith(argument) and str(e).endswith("(labels=)"), (kwargs, str(e))
        # The same values in range build and render.
        assert volclip.Scene(vol, window=50.0, step=0.01, peel_layers=64).render(
            size=(8, 8), elevation=-90, renderer="reference").shape == (8, 8, 4)
    """,
    # --- meshes
    "mesh-with-holes": SMALL + """
        # A cube from 4 to 14 mm with its top face (z = 14) missing: an open surface.
        v = np.array([[x, y, z] for z in (4, 14) for y in (4, 14) for x in (4, 14)], np.float64)
        faces = np.array([[0, 2, 1], [1, 2, 3],        # bottom z = 4
                          [0, 1, 5], [0, 5, 4],        # y = 4
                          [2, 6, 7], [2, 7, 3],        # y = 14
                          [0, 4, 6], [0, 6, 2],        # x = 4
                          [1, 3, 7], [1, 7, 5]],       # x = 14; z = 14 missing
                         np.int32)
        def build():
            clip = volclip.Clip.mesh((v, faces))
            return volclip.Scene(vol, clips=[clip]).render(size=(16, 16))
        expect_raises(volclip.Error, build)
    """,
    "mesh-with-bad-indices-and-shapes": SMALL + """
        v = np.array([[0, 0, 0], [10, 0, 0], [0, 10, 0], [0, 0, 10]], np.float64)
        f = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]], np.int32)
        def build(vertices, faces):
            return volclip.Scene(vol, clips=[volclip.Clip.mesh((vertices, faces))]).render(size=(16, 16))
        expect_raises(volclip.Error, build, v, f + 10)
        expect_raises(volclip.Error, build, v, f - 1)
        expect_raises((volclip.Error, TypeError), build, v[:, :2], f)
        expect_raises((volclip.Error, TypeError), build, v, f[:, :2])
        nan_v = v.copy(); nan_v[1, 1] = np.nan
        expect_raises(volclip.Error, build, nan_v, f)
        expect_raises((volclip.Error, TypeError), build, v, f.astype(np.float64) + 0.5)
        # The closed tetrahedron itself is fine.
        assert build(v, f).shape == (16, 16, 4)
    """,
    # --- a closed scene
    "closed-scene-used-again": SMALL + """
        scene = volclip.Scene(vol)
        scene.render(size=(8, 8))
        scene.close()
        expect_raises(volclip.Error, scene.render, size=(8, 8))
        expect_raises(volclip.Error, scene.render_turntable, 2, size=(8, 8))
        expect_raises(volclip.Error, scene._repr_png_)
        scene.close()  # closing twice is harmless
        # Other scenes on the same volume still render.
        assert volclip.Scene(vol).render(size=(8, 8)).shape == (8, 8, 4)
    """,
    # --- types
    # The exception types; their messages are checked below.
    "wrong-types": SMALL + """
        expect_raises(TypeError, volclip.load_volume, 123, one_line=False)
        expect_raises(TypeError, volclip.load_labels, None, one_line=False)
        expect_raises(TypeError, volclip.Volume.from_array, "not an array", np.eye(4), one_line=False)
        expect_raises(TypeError, volclip.Volume.from_array, vol_array, "not an affine", one_line=False)
        expect_raises(TypeError, volclip.Volume.from_array, np.zeros((4, 4, 4), dtype=object), np.eye(4), one_line=False)
        expect_raises(TypeError, volclip.Volume.from_nibabel, "not an image", one_line=False)
        expect_raises(TypeError, volclip.Scene, 42, one_line=False)
        expect_raises(TypeError, volclip.Scene, vol_array, one_line=False)
        expect_raises(TypeError, volclip.Scene, vol, labels=vol_array, one_line=False)
        expect_raises(TypeError, volclip.Scene, vol, clips=["box"], one_line=False)
        expect_raises(TypeError, volclip.Scene, vol, tags="all", one_line=False)
        expect_raises(TypeError, volclip.Scene(vol).render, size=("wide", "high"), one_line=False)
        expect_raises(TypeError, volclip.Clip.sphere, "centre", 3, one_line=False)
        expect_raises(TypeError, volclip.Clip.mesh, 42, one_line=False)
        expect_raises(TypeError, volclip.mesh, "labels", [1], one_line=False)
        expect_raises((TypeError, volclip.Error), volclip.Volume.from_array, vol_array.astype(np.complex64), affine, one_line=False)
    """,
    # The issue asks for the command line's one-line messages for every bad input, TypeError
    # included (pybind11's own "incompatible function arguments" message is several lines).
    "type-error-messages-are-one-line": SMALL + """
        calls = {
            "load_volume(123)": lambda: volclip.load_volume(123),
            "Volume.from_array('not an array', eye(4))": lambda: volclip.Volume.from_array("not an array", np.eye(4)),
            "Volume.from_array(np.float32(3), eye(4))": lambda: volclip.Volume.from_array(np.float32(3), np.eye(4)),
            "render(size=('wide', 'high'))": lambda: volclip.Scene(vol).render(size=("wide", "high")),
            "Clip.sphere('centre', 3)": lambda: volclip.Clip.sphere("centre", 3),
            "Clip.mesh(42)": lambda: volclip.Clip.mesh(42),
            "mesh('labels', [1])": lambda: volclip.mesh("labels", [1]),
            "Scene(vol, tags='all')": lambda: volclip.Scene(vol, tags="all"),
        }
        several = []
        for text, call in calls.items():
            e = expect_raises(TypeError, call, one_line=False)
            if "\\n" in str(e).strip():
                several.append(f"{text}: {str(e).splitlines()[0]!r} (+{len(str(e).splitlines()) - 1} lines)")
        assert not several, "TypeError messages of several lines: " + "; ".join(several)
    """,
    "error-is-a-value-error": """
        assert issubclass(volclip.Error, ValueError)
        e = expect_raises(ValueError, volclip.Volume.from_array, np.ones((4, 4, 4), np.float32), np.zeros((4, 4)))
        assert isinstance(e, volclip.Error)
    """,
    # --- files
    "missing-files": """
        import os
        # (A missing preset file: test_presets.py.)
        for fn in (volclip.load_volume, volclip.load_labels, volclip.info,
                   lambda p: volclip.Scene(p), lambda p: volclip.load_labels(T / "aal.nii.gz", label_table=p)):
            e = expect_raises(FileNotFoundError, fn, "/nonexistent/folder/brain.nii.gz")
            assert "/nonexistent/folder/brain.nii.gz" in str(e), f"the message names no file: {e}"
        e = expect_raises(FileNotFoundError, lambda: volclip.Clip.mesh("/nonexistent/clip.stl"))
        assert "/nonexistent/clip.stl" in str(e)
    """,
    "files-that-are-not-images": """
        import tempfile, os
        folder = tempfile.mkdtemp()
        junk = os.path.join(folder, "junk.nii")
        with open(junk, "wb") as f:
            f.write(b"this is no NIfTI header" * 20)
        e = expect_raises(volclip.Error, volclip.load_volume, junk)
        assert "junk.nii" in str(e)
        empty = os.path.join(folder, "empty.nii.gz")
        open(empty, "wb").close()
        expect_raises(volclip.Error, volclip.load_labels, empty)
        truncated = os.path.join(folder, "truncated.nii.gz")
        with open(T / "ch2.nii.gz", "rb") as f:
            data = f.read()
        with open(truncated, "wb") as f:
            f.write(data[: len(data) // 3])
        expect_raises(volclip.Error, volclip.load_volume, truncated)
        expect_raises(volclip.Error, volclip.load_volume, folder)   # a folder of no DICOM
    """,
    # --- labels and scenes that do not fit together
    "labels-that-miss-the-volume": SMALL + """
        far = np.eye(4)
        far[:3, 3] = (5000, 5000, 5000)
        lab = np.ones((8, 8, 8), np.uint8)
        labels = volclip.LabelMap.from_array(lab, far)
        expect_raises(volclip.Error, lambda: volclip.Scene(vol, labels=labels, tags=volclip.Tags()).render(size=(8, 8)))
    """,
    # --- Python values of the wrong type or too large for C++: TypeError or Error, never the
    # RuntimeError "Unable to cast Python instance to C++ type"
    "values-too-large-or-of-the-wrong-type": SMALL + """
        e = expect_raises(volclip.Error, volclip.Clip.labels, [2**70])
        assert "not an id 1..65535" in str(e), e
        expect_raises(volclip.Error, volclip.Tags, labels=2**64)
        lab = np.ones((8, 8, 8), np.uint8)
        e = expect_raises(volclip.Error, volclip.LabelMap.from_array, lab, np.eye(4), names={2**70: "x"})
        assert "not an id 1..65535" in str(e), e
        expect_raises(volclip.Error, volclip.Clip.cylinder, (0, 0, 0), 1, axis=2**70)
        expect_raises(TypeError, volclip.Tags, opacities={1: "x"})
        expect_raises(TypeError, volclip.Tags, opacities={1: None})
        s1 = volclip.Clip.sphere((12, 10, 8), 3)
        s2 = volclip.Clip.sphere((14, 10, 8), 3)
        expect_raises(TypeError, volclip.Scene, vol, clips=[s1, s2], csg=[1])
        expect_raises(TypeError, volclip.Scene, vol, clips=[s1, s2], csg=42)
    """,
    # --- memory exhaustion from small inputs: refused before anything is allocated
    "huge-arrays-and-turntables": """
        huge = np.broadcast_to(np.float32(1.0), (100000, 100000, 100000))
        expect_raises(volclip.Error, volclip.Volume.from_array, huge, np.eye(4))
        big = np.broadcast_to(np.float32(1.0), (2048, 2048, 1024))   # 2^32 voxels > 2^31
        expect_raises(volclip.Error, volclip.Volume.from_array, big, np.eye(4))
        expect_raises(volclip.Error, volclip.LabelMap.from_array,
                      np.broadcast_to(np.int32(1), (2048, 2048, 1024)), np.eye(4))
        vol = volclip.Volume.from_array(np.zeros((8, 8, 8), np.float32), np.eye(4))
        scene = volclip.Scene(vol)
        e = expect_raises(volclip.Error, scene.render_turntable, 36000, size=(16384, 16384), renderer="reference")
        assert "memory" in str(e), e
    """,
}


@pytest.mark.parametrize("name", list(CASES))
def test_hostile_input(name, volclip):
    assert_isolated(CASES[name])


def test_the_module_survives_a_garbage_collected_volume(volclip):
    """Objects freed in any order (the scene after its volume's last Python reference)."""
    assert_isolated(SMALL + """
        import gc
        scene = volclip.Scene(volclip.Volume.from_array(vol_array.copy(), affine))
        del vol, vol_array
        gc.collect()
        assert scene.render(size=(16, 16)).shape == (16, 16, 4)
        arr = volclip.Volume.from_array(np.ones((8, 8, 8), np.float32), np.eye(4)).array()
        gc.collect()
        assert float(arr.sum()) == 512.0
    """)
