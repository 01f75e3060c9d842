"""Presets round trip: a scene saved from Python renders the same with the CLI and loads back.

The camera and the background are arguments of `render`, not of the scene, so the CLI is given
the same camera and size as flags (flags override a preset's values).
"""

import json
import subprocess

import pytest

from conftest import HIPPOCAMPI, REPO, TEMPLATES, assert_rgb_close, object_pixels, read_png, run_cli

SIZE = (128, 128)
CAMERA = dict(azimuth=60, elevation=20)


def scenes(vc, volume, labels):
    return {
        "probe-tags": vc.Scene(volume, labels=labels,
                               clips=[vc.Clip.labels(HIPPOCAMPI, mode="probe")],
                               tags=vc.Tags(labels=HIPPOCAMPI, colours={38: (0.2, 0.4, 1.0)})),
        "csg-translucent": vc.Scene(volume, tf="mr-translucent",
                                    clips=[vc.Clip.box((0, -130, 0), (100, 100, 100)),
                                           vc.Clip.sphere((-30, 40, 30), 30)],
                                    csg=["union"]),
        "fade": vc.Scene(volume, labels=labels, fade=vc.Fade(labels=HIPPOCAMPI, width=10.0, context=0.1)),
    }


@pytest.mark.parametrize("name", ["probe-tags", "csg-translucent", "fade"])
def test_a_saved_preset_renders_the_same_with_the_cli(name, volclip, ch2_volume, aal_labels, volclip_binary,
                                                      tmp_path):
    scene = scenes(volclip, ch2_volume, aal_labels)[name]
    preset = tmp_path / f"{name}.json"
    scene.save_preset(str(preset))

    document = json.loads(preset.read_text())
    assert document["volclip_preset"] == 1

    rgba = scene.render(size=SIZE, **CAMERA)
    assert object_pixels(rgba) > 0.005 * SIZE[0] * SIZE[1]
    output = tmp_path / f"{name}.png"
    run_cli(volclip_binary, "render", "--preset", preset, "--size", f"{SIZE[0]}x{SIZE[1]}",
            "--azimuth", CAMERA["azimuth"], "--elevation", CAMERA["elevation"], "--output", output)
    assert_rgb_close(rgba, read_png(output), 60.0, what=f"{name}: scene.render against volclip render --preset")

    # And back into Python.
    again = volclip.Scene.from_preset(str(preset))
    assert_rgb_close(again.render(size=SIZE, **CAMERA), rgba, 60.0, what=f"{name}: Scene.from_preset(saved)")


def test_a_shipped_preset_by_name_renders_as_the_cli(volclip, ch2, aal, volclip_binary, tmp_path):
    """`Scene.from_preset("hippocampi-probe")` is the shipped preset the CLI renders by that name
    (its camera given to both explicitly, as render's arguments and as flags)."""
    scene = volclip.Scene.from_preset("hippocampi-probe")
    camera = dict(azimuth=30, elevation=60, zoom=1.4)
    rgba = scene.render(size=SIZE, **camera)
    output = tmp_path / "shipped.png"
    run_cli(volclip_binary, "render", "--preset", "hippocampi-probe", "--size", f"{SIZE[0]}x{SIZE[1]}",
            "--azimuth", 30, "--elevation", 60, "--zoom", 1.4, "--output", output)
    assert object_pixels(rgba) > 0.005 * SIZE[0] * SIZE[1]
    assert_rgb_close(rgba, read_png(output), 60.0, what="hippocampi-probe from Python against the CLI")


def test_a_bad_preset_names_the_file_and_key(volclip, tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"volclip_preset": 1, "camera": {"azimut": 3}}))
    with pytest.raises(volclip.Error) as raised:
        volclip.Scene.from_preset(str(bad))
    message = str(raised.value)
    assert "bad.json" in message and "azimut" in message and "\n" not in message.strip()


def test_a_missing_preset_file_is_file_not_found(volclip, tmp_path):
    missing = tmp_path / "nowhere.json"
    with pytest.raises(FileNotFoundError) as raised:
        volclip.Scene.from_preset(str(missing))
    assert "nowhere" in str(raised.value)


def write_preset(path, ch2, **keys):
    path.write_text(json.dumps({"volclip_preset": 1, "volume": str(ch2), **keys}))
    return path


def test_measurements_and_the_viewers_slices_are_kept_and_render_ignores_them(ch2, volclip_binary,
                                                                             tmp_path):
    preset = write_preset(tmp_path / "measured.json", ch2,
                          measurements=[{"type": "distance", "points": [[-40, -20, 10], [30, 25, 10]]},
                                        {"type": "angle",
                                         "points": [[0, 50, 0], [0, 0, 0], [50, 0, 0]]}],
                          viewer={"slice_window": [120.0, 80.0], "crosshair": [1.0, -2.0, 3.0]})
    output = tmp_path / "measured.png"
    run_cli(volclip_binary, "render", "--preset", preset, "--size", "64x64", "--output", output)
    plain = tmp_path / "plain.png"
    run_cli(volclip_binary, "render", "--preset", write_preset(tmp_path / "plain.json", ch2),
            "--size", "64x64", "--output", plain)
    assert (read_png(output) == read_png(plain)).all()


@pytest.mark.parametrize("measurement, key", [
    ({"type": "distance", "points": [[0, 0, 0], [0, 0, 500]]}, "measurements[0].points[1]"),
    ({"type": "area", "points": [[0, 0, 0], [1, 1, 1]]}, "measurements[0].type"),
    ({"type": "angle", "points": [[0, 0, 0], [1, 1, 1]]}, "measurements[0].points"),
    ({"type": "distance", "points": [[0, 0], [1, 1]]}, "measurements[0].points"),
    ({"type": "distance", "points": [[0, 0, 0], [1, 1, 1]], "colour": "red"},
     "measurements[0].colour"),
])
def test_a_bad_measurement_is_refused_naming_its_key(measurement, key, ch2, volclip_binary, tmp_path):
    preset = write_preset(tmp_path / "bad.json", ch2, measurements=[measurement])
    output = tmp_path / "bad.png"
    result = subprocess.run([str(volclip_binary), "render", "--preset", str(preset), "--size", "32x32",
                             "--output", str(output)], capture_output=True, text=True, timeout=120)
    assert result.returncode == 2, result.stderr
    assert key in result.stderr and "bad.json" in result.stderr, result.stderr
    assert len(result.stderr.strip().splitlines()) == 1, result.stderr
    assert not output.exists()


def test_a_presets_scene_names_the_file_and_key_of_a_part_it_cannot_build(volclip, ch2, tmp_path):
    """What Scene.from_preset refuses came from the file: the message names it and the preset's
    key, as `volclip render --preset` does, not Scene()'s arguments."""
    preset = write_preset(tmp_path / "fading.json", ch2, fade={"labels": "37"})
    with pytest.raises(volclip.Error) as raised:
        volclip.Scene.from_preset(str(preset))
    message = str(raised.value)
    assert message.startswith(str(preset) + ": fade"), message
    assert "(labels)" in message and "=" not in message, message


# ---------------------------------------------------------------- portable presets

SHIPPED = ["frontal-lobe-cut", "hippocampi-focus-context", "hippocampi-probe", "left-hemisphere-cut"]
PRESETS_BY_ID = REPO / "tests" / "data" / "presets-by-id"


def label_values(document, top=True):
    """Every value of a "labels" or "unclipped" key of a preset, but the top level's "labels" (the
    label map's file)."""
    if isinstance(document, dict):
        for key, value in document.items():
            if key in ("labels", "unclipped") and not (top and key == "labels"):
                yield value
            else:
                yield from label_values(value, top=False)
    elif isinstance(document, list):
        for item in document:
            yield from label_values(item, top=False)


@pytest.mark.parametrize("name", SHIPPED)
def test_a_shipped_preset_names_its_labels_and_renders_byte_for_byte_as_its_form_by_id(name, ch2, aal,
                                                                                      volclip_binary, tmp_path):
    """The shipped presets name their labels (AAL's names, FreeSurfer's as alternatives) and render
    Colin27 + AAL exactly as the same presets by ID (their form before they named labels)."""
    shipped = REPO / "presets" / f"{name}.json"
    values = list(label_values(json.loads(shipped.read_text())))
    assert values, f"{name}: no labels"
    for value in values:
        items = value if isinstance(value, list) else value.split(",")
        assert all(isinstance(item, str) and not item.strip()[:1].isdigit() for item in items), \
            f"{name}: labels by ID: {value}"
    pictures = []
    for preset in (shipped, PRESETS_BY_ID / f"{name}.json"):
        output = tmp_path / f"{preset.parent.name}-{name}.png"
        run_cli(volclip_binary, "render", "--preset", preset, "--output", output)
        pictures.append(output.read_bytes())
    assert pictures[0] == pictures[1], f"{name}: the preset by name renders another picture than by ID"


def test_a_label_name_no_label_has_is_one_line_naming_the_preset_the_key_and_the_closest(ch2, aal,
                                                                                        volclip_binary,
                                                                                        tmp_path):
    preset = tmp_path / "misspelt.json"
    preset.write_text((REPO / "presets" / "hippocampi-probe.json").read_text()
                      .replace("Hippocampus_L|Left-Hippocampus", "Hipocampus_L|Left-Hipocampus"))
    output = tmp_path / "misspelt.png"
    result = subprocess.run([str(volclip_binary), "render", "--preset", str(preset), "--output", str(output)],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 2, result.stderr
    assert result.stderr.count("\n") == 1, result.stderr
    assert result.stderr.startswith(f"volclip: {preset}: clip.objects[0].labels: "
                                    "Hipocampus_L|Left-Hipocampus: no such label (closest: Hippocampus_L"), \
        result.stderr
    assert not output.exists()
    # The same name given as a flag names the flag.
    result = subprocess.run([str(volclip_binary), "render", "--preset", str(preset), "--clip-labels",
                             "Hipocampus_L", "--output", str(output)], capture_output=True, text=True, timeout=120)
    assert result.returncode == 2 and result.stderr.startswith("volclip: --clip-labels: Hipocampus_L: no such"), \
        result.stderr


def test_save_preset_portable_writes_names_that_render_the_same(ch2, aal, volclip_binary, tmp_path):
    by_id = PRESETS_BY_ID / "hippocampi-focus-context.json"
    first = tmp_path / "first.png"
    portable = tmp_path / "portable.json"
    run_cli(volclip_binary, "render", "--preset", by_id, "--size", "128x128", "--output", first,
            "--save-preset", portable, "--portable")
    document = json.loads(portable.read_text())
    assert document["tags"]["labels"] == "Hippocampus_L,Hippocampus_R"
    assert document["tags"]["styles"][0]["labels"] == "Hippocampus_L,Hippocampus_R"
    assert document["fade"]["labels"] == "Hippocampus_L,Hippocampus_R"
    again = tmp_path / "again.png"
    run_cli(volclip_binary, "render", "--preset", portable, "--output", again)
    assert again.read_bytes() == first.read_bytes()
    # Without a label table there is nothing to name labels by; nothing is written.
    result = subprocess.run([str(volclip_binary), "render", "--size", "64x64", "--output", str(tmp_path / "x.png"),
                             "--save-preset", str(tmp_path / "x.json"), "--portable"],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 2 and "--portable: there is no label map" in result.stderr, result.stderr
    assert not (tmp_path / "x.png").exists() and not (tmp_path / "x.json").exists()


def test_portable_keeps_the_alternatives_given_and_refuses_what_cannot_be_named(ch2, aal, volclip_binary,
                                                                                 tmp_path):
    saved = tmp_path / "saved.json"
    run_cli(volclip_binary, "render", "--preset", "hippocampi-probe", "--size", "64x64", "--output",
            tmp_path / "p.png", "--save-preset", saved, "--portable")
    document = json.loads(saved.read_text())
    assert document["clip"]["objects"][0]["labels"] == \
        "Hippocampus_L|Left-Hippocampus,Hippocampus_R|Right-Hippocampus"
    # A name with a comma is written as a list item, and reads back as that one name.
    table = tmp_path / "odd.txt"
    table.write_text("\n".join(line.replace("Hippocampus_L", "Hippocampus,left")
                               for line in (TEMPLATES / "aal.nii.txt").read_text().splitlines()) + "\n")
    odd = tmp_path / "odd.json"
    run_cli(volclip_binary, "render", "--labels", aal, "--label-table", table, "--tags", "on", "--tag-labels",
            "37,38", "--size", "64x64", "--output", tmp_path / "o.png", "--save-preset", odd, "--portable")
    labels = json.loads(odd.read_text())["tags"]["labels"]
    assert labels == ["Hippocampus,left", "Hippocampus_R"], labels
    again = tmp_path / "again.png"
    run_cli(volclip_binary, "render", "--preset", odd, "--output", again)
    assert again.read_bytes() == (tmp_path / "o.png").read_bytes()


def test_a_preset_part_is_blamed_on_the_preset_and_a_flag_part_on_the_flag(ch2, aal, volclip_binary, tmp_path):
    preset = tmp_path / "styled.json"
    preset.write_text(json.dumps({"volclip_preset": 1, "labels": str(aal),
                                  "tags": {"labels": "37,38", "styles": [{"labels": "Hipocampus_L", "opacity": 2}]}}))
    result = subprocess.run([str(volclip_binary), "render", "--preset", str(preset), "--tag-colour", "38=#ff0000",
                             "--output", str(tmp_path / "s.png")], capture_output=True, text=True, timeout=120)
    assert result.returncode == 2
    assert result.stderr.startswith(f"volclip: {preset}: tags.styles[0].labels: Hipocampus_L: no such label"), \
        result.stderr
    # --camera-frame-margin belongs to a frame.
    result = subprocess.run([str(volclip_binary), "render", "--preset", "hippocampi-probe", "--camera-frame-margin",
                             "1.5", "--output", str(tmp_path / "m.png")], capture_output=True, text=True, timeout=120)
    assert result.returncode == 2 and "--camera-frame-margin needs --camera-frame" in result.stderr, result.stderr


def test_labels_over_a_preset_replace_its_label_table_too(ch2, aal, volclip_binary, tmp_path):
    """A label table belongs to its label map: --labels over a preset's drops the preset's table."""
    table = tmp_path / "renamed.txt"
    table.write_text("37 Left_Hippo\n38 Right_Hippo\n")
    preset = tmp_path / "renamed.json"
    preset.write_text(json.dumps({"volclip_preset": 1, "labels": str(aal), "label_table": str(table),
                                  "tags": {"labels": "Left_Hippo,Right_Hippo"}}))
    run_cli(volclip_binary, "render", "--preset", preset, "--size", "64x64", "--output", tmp_path / "a.png")
    result = subprocess.run([str(volclip_binary), "render", "--preset", str(preset), "--labels", str(aal), "--size",
                             "64x64", "--output", str(tmp_path / "b.png")], capture_output=True, text=True, timeout=120)
    assert result.returncode == 2 and "Left_Hippo: no such label" in result.stderr, result.stderr


def test_render_frame_is_the_cameras_frame_of_the_command_line(volclip, ch2_volume, aal_labels, ch2, aal,
                                                                volclip_binary, tmp_path):
    scene = volclip.Scene(ch2_volume, labels=aal_labels, tags=volclip.Tags(labels=HIPPOCAMPI))
    names = "Hippocampus_L|Left-Hippocampus,Hippocampus_R|Right-Hippocampus"
    for frame, flag in [(["Hippocampus_L|Left-Hippocampus", 38], names), ("volume", "volume")]:
        rgba = scene.render(size=SIZE, azimuth=30, elevation=20, frame=frame, frame_margin=1.5)
        output = tmp_path / "framed.png"
        run_cli(volclip_binary, "render", "--volume", ch2, "--labels", aal, "--tags", "on", "--tag-labels", "37,38",
                "--size", f"{SIZE[0]}x{SIZE[1]}", "--azimuth", 30, "--elevation", 20, "--camera-frame", flag,
                "--camera-frame-margin", 1.5, "--output", output)
        assert_rgb_close(rgba, read_png(output), 60.0, what=f"frame={frame!r} against --camera-frame")
    unframed = scene.render(size=SIZE, azimuth=30, elevation=20)
    framed = scene.render(size=SIZE, azimuth=30, elevation=20, frame=HIPPOCAMPI)
    assert object_pixels(framed) > 2 * object_pixels(unframed)  # the hippocampi fill the view
    with pytest.raises(TypeError, match="frame"):
        scene.render(size=SIZE, frame=3.5)
    with pytest.raises(volclip.Error, match="Hipocampus_L: no such label"):
        scene.render(size=SIZE, frame="Hipocampus_L")
