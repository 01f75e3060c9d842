"""Cohorts: `volclip batch` and `volclip.batch.render_cohort` on a synthetic cohort made here.

Twelve subjects from Colin27 and AAL (every other voxel, 2 mm, to keep the tests quick), each
with a random affine of its own (rotation up to 15 degrees, scale 0.9-1.1, shift up to 10 mm),
written by nibabel. Half keep AAL's IDs and names; half are relabelled with FreeSurfer's IDs and
names (17 Left-Hippocampus, 53 Right-Hippocampus) through a label table written here, so the
portable preset must resolve both naming schemes. One subject's volume is truncated.
"""

import json
import os
import re
import signal
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from conftest import TEMPLATES, read_png, require, run_cli
from report_browser import chromium, inspect_report

SUBJECTS = [f"sub-{i:02d}" for i in range(1, 13)]
TRUNCATED = "sub-12"
VIEWS = ["preset", "left", "superior"]
SIZE = "128x128"
HIPPOCAMPI = ["Hippocampus_L|Left-Hippocampus", "Hippocampus_R|Right-Hippocampus"]
PRESET = {
    "volclip_preset": 1,
    "name": "cohort-hippocampi",
    "transfer_function": {"preset": "mr-default"},
    "render": {"size": [128, 128]},
    "camera": {"azimuth": 30, "elevation": 20, "frame": {"labels": HIPPOCAMPI, "margin": 1.3}},
    "clip": {"technique": "depth-peel", "mode": "probe", "objects": [{"labels": HIPPOCAMPI}]},
    "tags": {"labels": HIPPOCAMPI, "untagged": "hidden"},
}


def random_affine(rng, base, scale=None, rotate=True):
    """`base` moved by a rotation up to 15 degrees about a random axis, a scale 0.9-1.1 and a
    shift up to 10 mm."""
    angle = np.radians(rng.uniform(-15, 15)) if rotate else 0.0
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    rotation = np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k
    move = np.eye(4)
    move[:3, :3] = (scale if scale is not None else rng.uniform(0.9, 1.1)) * rotation
    move[:3, 3] = rng.uniform(-10, 10, size=3)
    return move @ base


def write_subject(nib, folder, subject, volume, labels, aal_table, affine, freesurfer):
    """The subject's volume and label map (and its label table beside it) under `folder`."""
    volume_path = folder / f"{subject}_T1w.nii.gz"
    labels_path = folder / f"{subject}_dseg.nii.gz"
    nib.save(nib.Nifti1Image(volume, affine), volume_path)
    if freesurfer:
        relabelled = np.where(labels == 37, 17, np.where(labels == 38, 53,
                                                          np.where(labels > 0, labels + 100, 0)))
        nib.save(nib.Nifti1Image(relabelled.astype(np.uint8), affine), labels_path)
        table = [f"{int(i) + 100} fs-{name}" for i, name in aal_table if i not in (37, 38)]
        table += ["17 Left-Hippocampus", "53 Right-Hippocampus"]
    else:
        nib.save(nib.Nifti1Image(labels, affine), labels_path)
        table = [f"{i} {name}" for i, name in aal_table]
    (folder / f"{subject}_dseg.nii.txt").write_text("\n".join(table) + "\n")
    return volume_path, labels_path


@pytest.fixture(scope="module")
def cohort(nib, tmp_path_factory):
    ch2 = TEMPLATES / "ch2.nii.gz"
    aal = TEMPLATES / "aal.nii.gz"
    require(ch2.exists() and aal.exists(), "mricron-data's ch2.nii.gz and aal.nii.gz")
    folder = tmp_path_factory.mktemp("cohort")
    image = nib.load(ch2)
    volume = np.asanyarray(image.dataobj)[::2, ::2, ::2].copy()
    labels = np.asanyarray(nib.load(aal).dataobj)[::2, ::2, ::2].astype(np.uint8)
    base = image.affine @ np.diag([2.0, 2.0, 2.0, 1.0])
    aal_table = [(int(line.split()[0]), line.split()[1])
                 for line in (TEMPLATES / "aal.nii.txt").read_text().splitlines() if line.strip()]
    rng = np.random.default_rng(33)
    rows = ["subject,volume,labels"]
    for i, subject in enumerate(SUBJECTS):
        volume_path, labels_path = write_subject(nib, folder, subject, volume, labels, aal_table,
                                                 random_affine(rng, base), freesurfer=i % 2 == 1)
        if subject == TRUNCATED:
            data = volume_path.read_bytes()
            volume_path.write_bytes(data[:len(data) // 2])
        rows.append(f"{subject},{volume_path.name},{labels_path.name}")
    manifest = folder / "cohort.csv"
    manifest.write_text("\n".join(rows) + "\n")
    preset = folder / "cohort-hippocampi.json"
    preset.write_text(json.dumps(PRESET, indent=2))
    return {"folder": folder, "manifest": manifest, "preset": preset, "volume": volume,
            "labels": labels, "base": base, "aal_table": aal_table}


def batch(binary, *args, expect=None):
    result = subprocess.run([str(binary), "batch", *map(str, args)], capture_output=True, text=True,
                            timeout=600)
    if expect is not None:
        assert result.returncode == expect, f"exit code {result.returncode}\n{result.stderr}"
    return result


def rows_of(index):
    """The report's rows as (subject, failed, error, volumes), from its HTML."""
    html = Path(index).read_text()
    rows = []
    for match in re.finditer(r'<tr class="subject([^"]*)" data-subject="([^"]*)"(.*?)</tr>', html, re.S):
        classes, subject, body = match.groups()
        error = re.search(r'class="error"[^>]*>(.*?)</td>', body, re.S)
        values = tuple(re.findall(r'data-value="([^"]*)"', body))
        rows.append((subject, "failed" in classes, error.group(1) if error else None, values))
    return rows


@pytest.fixture(scope="module")
def one_run(cohort, volclip_binary):
    output = cohort["folder"] / "one-run"
    result = batch(volclip_binary, cohort["manifest"], "--preset", cohort["preset"], "--output", output,
                   "--views", ",".join(VIEWS), "--size", SIZE, expect=4)
    return output, result


def test_batch_renders_eleven_subjects_and_reports_the_truncated_one(one_run):
    output, result = one_run
    assert "12 subjects: 11 rendered, 0 up to date, 1 failed" in result.stderr, result.stderr
    assert f"  {TRUNCATED}: " in result.stderr
    for subject in SUBJECTS:
        record = json.loads((output / subject / "subject.json").read_text())
        if subject == TRUNCATED:
            assert record["status"] == "failed"
            assert f"{TRUNCATED}_T1w.nii.gz" in record["error"] and "\n" not in record["error"]
            assert not (output / subject / "preset.png").exists()
        else:
            assert record["status"] == "ok", record
            assert record["views"] == VIEWS
            # Both naming schemes resolve: both hippocampi have a volume (about 7.5 mL each).
            assert all(5.0 < v < 10.0 for v in record["volumes_ml"]), record["volumes_ml"]
            for view in VIEWS:
                assert read_png(output / subject / f"{view}.png").shape[:2] == (128, 128)


def test_every_picture_is_volclip_render_of_that_subject_byte_for_byte(one_run, cohort, volclip_binary,
                                                                        tmp_path):
    output, _ = one_run
    for subject in SUBJECTS:
        if subject == TRUNCATED:
            continue
        for view in VIEWS:
            sidecar = json.loads((output / subject / f"{view}.json").read_text())
            command = sidecar["command"]
            assert command[:2] == ["volclip", "render"]
            again = tmp_path / f"{subject}-{view}.png"
            command[command.index("--output") + 1] = str(again)
            run_cli(volclip_binary, *command[1:])
            assert again.read_bytes() == (output / subject / f"{view}.png").read_bytes(), \
                f"{subject} {view}: batch and render differ"
    # The views are the sides asked for: the left view's camera looks from the patient's left.
    left = json.loads((output / "sub-01" / "left.json").read_text())
    assert left["camera"]["azimuth"] == 90 and left["camera"]["elevation"] == 0


def test_a_second_run_renders_nothing_and_a_changed_input_renders_again(one_run, cohort, volclip_binary):
    output, _ = one_run
    common = [cohort["manifest"], "--preset", cohort["preset"], "--output", output, "--views", ",".join(VIEWS),
              "--size", SIZE]
    times = {s: json.loads((output / s / "subject.json").read_text())["rendered_at"] for s in SUBJECTS}
    second = batch(volclip_binary, *common, expect=4)
    assert "12 subjects: 0 rendered, 12 up to date, 1 failed" in second.stderr, second.stderr
    assert {s: json.loads((output / s / "subject.json").read_text())["rendered_at"] for s in SUBJECTS} == times
    dry = batch(volclip_binary, *common, "--dry-run", expect=0)
    assert dry.stdout.splitlines() == [f"up to date  {s}" for s in SUBJECTS]
    # Another size is another picture: every subject again.
    other = batch(volclip_binary, *common[:-1], "96x96", "--dry-run", expect=0)
    assert other.stdout.splitlines() == [f"would render  {s}" for s in SUBJECTS]
    # --force renders what is up to date too.
    forced = batch(volclip_binary, *common, "--dry-run", "--force", expect=0)
    assert forced.stdout.count("would render") == 12


def test_shards_joined_by_report_give_the_rows_of_one_run(one_run, cohort, volclip_binary):
    output, _ = one_run
    sharded = cohort["folder"] / "sharded"
    for k in range(3):
        result = batch(volclip_binary, cohort["manifest"], "--preset", cohort["preset"], "--output", sharded,
                       "--views", ",".join(VIEWS), "--size", SIZE, "--shard", f"{k}/3")
        assert result.returncode in (0, 4), result.stderr
        assert not (sharded / "index.html").exists()
    batch(volclip_binary, "--report", sharded, expect=4)
    assert rows_of(sharded / "index.html") == rows_of(output / "index.html")
    assert len(rows_of(sharded / "index.html")) == 12
    for subject in SUBJECTS:
        for view in VIEWS if subject != TRUNCATED else []:
            assert (sharded / subject / f"{view}.png").read_bytes() == \
                (output / subject / f"{view}.png").read_bytes()


def test_the_report_in_a_real_browser(one_run, tmp_path):
    require(chromium() is not None, "chromium (Debian package chromium)")
    output, _ = one_run
    screenshot = Path(os.environ.get("VOLCLIP_BUILD_DIR", tmp_path)) / "test-output" / "cohort-report.png"
    screenshot.parent.mkdir(parents=True, exist_ok=True)
    page = inspect_report(output / "index.html", screenshot, sort_column=0)
    assert page["rows"] == SUBJECTS
    assert list(page["failed"]) == [TRUNCATED]
    assert f"{TRUNCATED}_T1w.nii.gz" in page["failed"][TRUNCATED]
    assert len(page["thumbnails"]) == 11 * len(VIEWS) and min(page["thumbnails"]) > 0
    values = page["sorted_values"]
    known = [v for v in values if v is not None]
    assert known == sorted(known) and values[-1] is None, values
    assert page["sorted_rows"] != page["rows"]
    assert screenshot.stat().st_size > 10000


def test_a_bids_folder_is_a_cohort(one_run, cohort, volclip_binary, tmp_path):
    bids = tmp_path / "derivatives"
    for subject in SUBJECTS[:2]:
        anat = bids / subject / "anat"
        anat.mkdir(parents=True)
        for suffix in ("_T1w.nii.gz", "_dseg.nii.gz", "_dseg.nii.txt"):
            # Links, not symbolic ones: a label table must lie in its label map's folder.
            os.link(cohort["folder"] / f"{subject}{suffix}", anat / f"{subject}{suffix}")
    output = tmp_path / "bids-out"
    batch(volclip_binary, "--bids", bids, "--preset", cohort["preset"], "--output", output, "--size", SIZE,
          expect=0)
    assert [row[0] for row in rows_of(output / "index.html")] == SUBJECTS[:2]
    # The same files through other paths: the same picture.
    assert (output / "sub-02" / "preset.png").read_bytes() == \
        (cohort["folder"] / "one-run" / "sub-02" / "preset.png").read_bytes()


def test_framing_centres_the_hippocampi_for_subjects_of_different_scale(cohort, nib, volclip_binary, tmp_path):
    """The preset's frame puts the hippocampi's box in the view's centre within 2 % of the width,
    and fills the view alike, for a small, a middle and a large head."""
    rng = np.random.default_rng(7)
    extents = []
    for scale in (0.85, 1.0, 1.15):
        subject = f"scale-{scale}"
        volume_path, labels_path = write_subject(nib, tmp_path, subject, cohort["volume"], cohort["labels"],
                                                 cohort["aal_table"], random_affine(rng, cohort["base"], scale),
                                                 freesurfer=False)
        picture = tmp_path / f"{subject}.png"
        # From the front, the two hippocampi side by side: their pixels' box is the box's.
        run_cli(volclip_binary, "render", "--preset", cohort["preset"], "--volume", volume_path, "--labels",
                labels_path, "--azimuth", 0, "--elevation", 0, "--size", "256x256", "--output", picture)
        rgb = read_png(picture)[..., :3].astype(int)
        ys, xs = np.nonzero(rgb.max(axis=2) > 8)
        assert xs.size > 100, f"{subject}: the hippocampi are not in the picture"
        centre = np.array([(xs.min() + xs.max() + 1) / 2, (ys.min() + ys.max() + 1) / 2])
        assert np.all(np.abs(centre - 128) <= 0.02 * 256), f"{subject}: box centre {centre}"
        extents.append(max(xs.max() - xs.min(), ys.max() - ys.min()) + 1)
    # About the same share of the view for each head: the zoom follows the head's size. Without
    # the frame the extents would differ as the scales do (1.15 / 0.85 = 1.35); with it, only as
    # the random rotations turn the box (its projection from the front).
    assert max(extents) / min(extents) < 1.1, extents


# ---------------------------------------------------------------- Dask


@pytest.fixture(scope="module")
def dask_cluster():
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        Client = None
    require(Client is not None, "dask.distributed (Debian packages python3-dask, python3-distributed)")
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    client = Client(cluster)
    yield client
    client.close()
    cluster.close()


def test_render_cohort_on_dask_gives_the_pictures_of_volclip_batch(one_run, cohort, volclip, dask_cluster):
    import volclip.batch
    output, _ = one_run
    dask_output = cohort["folder"] / "dask"
    result = volclip.batch.render_cohort(cohort["manifest"], cohort["preset"], dask_output, client=dask_cluster,
                                         views=VIEWS, size=(128, 128))
    assert sorted(result.rendered) == [s for s in SUBJECTS if s != TRUNCATED]
    assert list(result.failed) == [TRUNCATED]
    assert rows_of(result.index) == rows_of(output / "index.html")
    for subject in result.rendered:
        for view in VIEWS:
            assert (dask_output / subject / f"{view}.png").read_bytes() == \
                (output / subject / f"{view}.png").read_bytes(), f"{subject} {view}"
    # A second call submits nothing: every subject is up to date.
    again = volclip.batch.render_cohort(cohort["manifest"], cohort["preset"], dask_output, client=dask_cluster,
                                        views=VIEWS, size=(128, 128))
    assert again.rendered == [] and len(again.up_to_date) == 12 and list(again.failed) == [TRUNCATED]


def test_a_worker_killed_mid_task_loses_no_subject(one_run, cohort, volclip, dask_cluster):
    import volclip.batch
    output, _ = one_run
    killed_output = cohort["folder"] / "killed"
    outcome = {}

    def run():
        try:
            outcome["result"] = volclip.batch.render_cohort(cohort["manifest"], cohort["preset"], killed_output,
                                                            client=dask_cluster, views=VIEWS, size=(128, 128))
        except BaseException as e:  # reported by the test's thread below
            outcome["error"] = e

    thread = threading.Thread(target=run)
    thread.start()
    # Once a subject is being rendered (its folder has a picture but no record yet), kill a worker.
    deadline = time.monotonic() + 120
    killed = None
    while killed is None and time.monotonic() < deadline and thread.is_alive():
        busy = [s for s in SUBJECTS if (killed_output / s / "preset.png").exists()
                and not (killed_output / s / "subject.json").exists()]
        if busy:
            pids = dask_cluster.run(os.getpid)
            killed = sorted(pids.values())[0]
            os.kill(killed, signal.SIGKILL)
        time.sleep(0.02)
    thread.join(300)
    assert killed is not None, "no task was caught running"
    assert "error" not in outcome, outcome.get("error")
    result = outcome["result"]
    assert sorted(result.rendered) == [s for s in SUBJECTS if s != TRUNCATED]
    assert rows_of(result.index) == rows_of(output / "index.html")
    for subject in result.rendered:
        for view in VIEWS:
            assert (killed_output / subject / f"{view}.png").read_bytes() == \
                (output / subject / f"{view}.png").read_bytes(), f"{subject} {view}"


def test_an_overlays_look_and_missing_labels_are_as_volclip_render_has_them(cohort, nib, volclip_binary, tmp_path):
    """A subject's overlay takes the preset's overlay look, and its sidecar's command makes the
    same picture; a subject without labels, where the preset names a label map, fails alone."""
    folder = cohort["folder"]
    rows = ["subject,volume,labels,overlay"]
    for subject in SUBJECTS[:2]:
        image = nib.load(folder / f"{subject}_T1w.nii.gz")
        values = np.asanyarray(image.dataobj).astype(np.float32)
        stat = (values - values.mean()) / (values.std() + 1e-6)
        overlay = tmp_path / f"{subject}_zstat.nii.gz"
        nib.save(nib.Nifti1Image(stat.astype(np.float32), image.affine), overlay)
        rows.append(f"{subject},{folder / f'{subject}_T1w.nii.gz'},{folder / f'{subject}_dseg.nii.gz'},{overlay}")
    rows.append(f"no-labels,{folder / 'sub-01_T1w.nii.gz'},,")
    manifest = tmp_path / "overlays.csv"
    manifest.write_text("\n".join(rows) + "\n")
    preset = dict(PRESET, labels=str(folder / "sub-01_dseg.nii.gz"),
                  overlays=[{"file": str(tmp_path / "sub-01_zstat.nii.gz"), "colours": "viridis",
                             "threshold": [None, 3.0], "opacity": 0.4, "style": "on-top", "clipped": False}])
    preset_file = tmp_path / "overlay-preset.json"
    preset_file.write_text(json.dumps(preset))
    output = tmp_path / "out"
    batch(volclip_binary, manifest, "--preset", preset_file, "--output", output, "--size", SIZE, expect=4)
    record = json.loads((output / "no-labels" / "subject.json").read_text())
    assert record["status"] == "failed" and "no labels" in record["error"], record
    for subject in SUBJECTS[:2]:
        command = json.loads((output / subject / "preset.json").read_text())["command"]
        assert "--overlay-colours" in command and "viridis" in command
        again = tmp_path / f"{subject}-again.png"
        command[command.index("--output") + 1] = str(again)
        run_cli(volclip_binary, *command[1:])
        assert again.read_bytes() == (output / subject / "preset.png").read_bytes(), subject
