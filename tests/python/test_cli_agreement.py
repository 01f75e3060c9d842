"""Renders from Python agree with `volclip render` for the same scene, size and background.

Five scenes (plain, probe, cut with a box, tags, fade) are built once from Python and once as
command-line flags; the RGB of `scene.render` must be within 60 dB PSNR of the PNG that the
program writes (A is accumulated opacity in Python, the PNG's alpha is the program's own).
"""

import numpy as np
import pytest

from conftest import HIPPOCAMPI, assert_rgb_close, object_pixels, read_png, run_cli

SIZE = (160, 160)

# name: (python scene builder, CLI flags, camera, background in 0..1)
# The builders take (volclip, volume, labels) and return the Scene's keyword arguments.
SCENES = {
    "plain": (
        lambda vc, labels: dict(),
        [],
        dict(azimuth=30, elevation=10, zoom=1.2),
        (0.2, 0.3, 0.4),
    ),
    "probe": (
        lambda vc, labels: dict(labels=labels, clips=[vc.Clip.labels(HIPPOCAMPI, mode="probe")]),
        ["--labels", "{aal}", "--clip-labels", "37,38", "--clip-mode", "probe"],
        dict(azimuth=60, elevation=20),
        (0, 0, 0),
    ),
    "box-cut": (
        lambda vc, labels: dict(clips=[vc.Clip.box((0, -130, 0), (100, 100, 100))]),
        ["--clip-shape", "box:0,-130,0,100,100,100"],
        dict(azimuth=-50, elevation=25),
        (0, 0, 0),
    ),
    "tags": (
        lambda vc, labels: dict(
            labels=labels,
            clips=[vc.Clip.box((0, -130, -60), (100, 100, 100))],
            tags=vc.Tags(labels=HIPPOCAMPI, unclipped=HIPPOCAMPI, colours={37: (0.0, 1.0, 0.0)},
                         transfer_functions={38: "mr-translucent"})),
        ["--labels", "{aal}", "--tags", "on", "--tag-labels", "37,38", "--tag-unclipped", "37,38",
         "--tag-colour", "37=0,1,0", "--tag-tf", "38=mr-translucent",
         "--clip-shape", "box:0,-130,-60,100,100,100"],
        dict(azimuth=-60, elevation=20),
        (1, 1, 1),
    ),
    "fade": (
        lambda vc, labels: dict(labels=labels, fade=vc.Fade(labels=HIPPOCAMPI, width=6.0, context=0.02)),
        ["--labels", "{aal}", "--fade-labels", "37,38", "--fade-width", "6", "--fade-context", "0.02"],
        dict(azimuth=60, elevation=20),
        (0, 0, 0),
    ),
}


def cli_camera(camera):
    flags = []
    for key in ("azimuth", "elevation", "zoom"):
        if key in camera:
            flags += [f"--{key}", str(camera[key])]
    return flags


@pytest.fixture(scope="module")
def plain_picture(volclip, ch2_volume):
    """The head without clipping, at the probe scene's camera."""
    scene = volclip.Scene(ch2_volume)
    return scene.render(size=SIZE, **SCENES["probe"][2])


@pytest.mark.parametrize("name", list(SCENES))
def test_render_matches_the_cli(name, volclip, ch2, aal, ch2_volume, aal_labels, volclip_binary,
                                tmp_path, plain_picture):
    build, flags, camera, background = SCENES[name]
    scene = volclip.Scene(ch2_volume, **build(volclip, aal_labels))
    rgba = scene.render(size=SIZE, background=background, **camera)

    assert rgba.dtype.name == "uint8"
    assert rgba.shape == (SIZE[1], SIZE[0], 4)
    # Something is shown, not only the background (two empty pictures would agree).
    assert object_pixels(rgba, background) > 0.005 * SIZE[0] * SIZE[1], f"{name}: the picture is empty"

    output = tmp_path / f"{name}.png"
    run_cli(volclip_binary, "render", "--volume", ch2, *[f.format(aal=aal) for f in flags],
            "--size", f"{SIZE[0]}x{SIZE[1]}", "--background", ",".join(map(str, background)),
            *cli_camera(camera), "--output", output)
    expected = read_png(output)
    assert_rgb_close(rgba, expected, 60.0, what=f"{name}: scene.render against volclip render")


def test_the_clip_changes_the_picture(volclip, ch2_volume, aal_labels, plain_picture):
    """The probe scene is not the plain one at the same camera: the clip object reaches the
    renderer (else the comparison above could pass with both sides ignoring it)."""
    build, _, camera, _ = SCENES["probe"]
    probe = volclip.Scene(ch2_volume, **build(volclip, aal_labels)).render(size=SIZE, **camera)
    difference = np.abs(probe[..., :3].astype(int) - plain_picture[..., :3].astype(int)).max(axis=2)
    changed = np.count_nonzero(difference > 2)
    assert changed > 0.05 * SIZE[0] * SIZE[1]


def test_labels_by_name_are_labels_by_id(volclip, ch2_volume, aal_labels):
    camera = SCENES["probe"][2]
    by_id = volclip.Scene(ch2_volume, labels=aal_labels,
                          clips=[volclip.Clip.labels(HIPPOCAMPI, mode="probe")]).render(size=(96, 96), **camera)
    by_name = volclip.Scene(ch2_volume, labels=aal_labels,
                            clips=[volclip.Clip.labels(["Hippocampus_L", "Hippocampus_R"], mode="probe")]
                            ).render(size=(96, 96), **camera)
    assert_rgb_close(by_name, by_id, float("inf"), what="labels by name against by id")


def test_info_of_a_mesh_is_the_cli_json(volclip, volclip_binary, tmp_path):
    """volclip.info(mesh) is what `volclip info --json mesh` prints, as it is for images."""
    import json
    mesh = tmp_path / "tetrahedron.off"
    mesh.write_text("OFF\n4 4 0\n0 0 0\n10 0 0\n0 10 0\n0 0 10\n"
                    "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n")
    expected = json.loads(run_cli(volclip_binary, "info", "--json", mesh).stdout)
    assert volclip.info(mesh) == expected
    assert volclip.info(str(mesh))["triangles"] == 4
    assert volclip.info(mesh)["self_intersections"] == 0
    assert volclip.info(mesh)["self_intersections_checked"] is True


def test_info_of_a_mesh_too_dense_to_check_has_no_count(volclip, volclip_binary, tmp_path):
    """20 000 triangles stacked 0.000001 mm apart: no self-intersection count (None), rather
    than a number to take for the answer; the same as `volclip info --json`."""
    import json
    n = 20000
    mesh = tmp_path / "stacked.off"
    lines = [f"OFF\n{3 * n} {n} 0"]
    for i in range(n):
        z = 1e-6 * i
        lines += [f"0 0 {z}", f"1 0 {z}", f"0 1 {z}"]
    lines += [f"3 {3 * i} {3 * i + 1} {3 * i + 2}" for i in range(n)]
    mesh.write_text("\n".join(lines) + "\n")
    info = volclip.info(mesh)
    assert info["self_intersections"] is None
    assert info["self_intersections_checked"] is False
    assert info["self_intersections_not_checked"].startswith("too dense: ")
    assert info == json.loads(run_cli(volclip_binary, "info", "--json", mesh).stdout)
