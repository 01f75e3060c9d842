"""Hostile files through the module: load_volume, load_labels, info and Clip.mesh survive them.

The files are the bad-input catalogue's (tests/support/make_hostile_inputs.py, made at test time
from mricron-data's with small edits): files that decode to gigabytes, headers that name data
outside their folder (a FIFO that an open() would block on), a file name with a newline, an
all-NaN image. Each is read in a child interpreter, which must survive and raise volclip.Error,
FileNotFoundError or TypeError with a one-line message naming the file, within 10 s, without
the peak memory passing 2 GB (the child's getrusage).
"""

import json
import resource
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from conftest import REPO, TEMPLATES, require

MAKE_INPUTS = REPO / "tests" / "support" / "make_hostile_inputs.py"


@pytest.fixture(scope="module")
def hostile(tmp_path_factory):
    require((TEMPLATES / "ch2.nii.gz").is_file(), "mricron-data's ch2.nii.gz")
    folder = tmp_path_factory.mktemp("hostile")
    subprocess.run([sys.executable, str(MAKE_INPUTS), str(folder), str(TEMPLATES)], check=True)
    return folder, json.loads((folder / "cases.json").read_text())


def run_child(code, cwd):
    """Run `code` in a fresh interpreter in `cwd`: (returncode, stdout, stderr, seconds, peak
    resident memory in bytes), reaped with os.wait4 for the child's own rusage; a child that runs
    past 60 s is killed."""
    import os
    import signal
    import tempfile
    import time
    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        start = time.monotonic()
        child = subprocess.Popen([sys.executable, "-c", textwrap.dedent(code)], cwd=cwd,
                                 stdout=out, stderr=err, text=True)
        while True:
            pid, status, usage = os.wait4(child.pid, os.WNOHANG)
            if pid == child.pid:
                break
            if time.monotonic() - start > 60:
                os.kill(child.pid, signal.SIGKILL)
            time.sleep(0.01)
        seconds = time.monotonic() - start
        child.returncode = os.waitstatus_to_exitcode(status)  # reaped here, not by Popen
        out.seek(0)
        err.seek(0)
        return child.returncode, out.read(), err.read(), seconds, usage.ru_maxrss * 1024


CALLS = {
    "load_volume": "volclip.load_volume(path)",
    "load_labels": "volclip.load_labels(path)",
    "info": "volclip.info(path)",
    "Clip.mesh": "volclip.Scene(volclip.load_volume(T / 'ch2.nii.gz'), clips=[volclip.Clip.mesh(path)])",
}


@pytest.mark.parametrize("call", sorted(CALLS))
def test_every_hostile_file_raises_one_line_naming_it(volclip, hostile, call):
    folder, cases = hostile
    assert len(cases) >= 12
    for case in cases:
        code = f"""
            import volclip
            from pathlib import Path
            T = Path({str(TEMPLATES)!r})
            path = {case['file']!r}
            try:
                {CALLS[call]}
            except (volclip.Error, FileNotFoundError, TypeError) as e:
                print(type(e).__name__)
                print(repr(str(e)))
            else:
                print("nothing raised")
        """
        returncode, out, err, seconds, peak = run_child(code, folder)
        what = f"{call} of {case['name']} ({case['file']!r})"
        assert returncode == 0, f"{what}: exit code {returncode}\n{err[-2000:]}"
        lines = out.splitlines()
        assert lines[0] in ("Error", "FileNotFoundError", "TypeError"), f"{what}: {out}"
        message = eval(lines[1])  # the repr printed above
        assert "\n" not in message, f"{what}: {message!r}"
        assert case["shown"] in message, f"{what}: {message!r}"
        if call != "Clip.mesh":
            # A mesh reader refuses these files for what they are not; the image readers say why.
            assert case["problem"] in message, f"{what}: {message!r}"
        assert seconds < 10, f"{what}: {seconds:.1f} s"
        assert peak < 2e9, f"{what}: peak memory {peak / 1e9:.2f} GB"


def test_limits_are_raised_and_outside_data_allowed_per_call(volclip, tmp_path):
    code = f"""
        import volclip
        from pathlib import Path
        T = Path({str(TEMPLATES)!r})
        volclip.set_max_memory("1M")
        assert volclip.get_max_memory() == 1 << 20
        try:
            volclip.load_volume(T / "ch2.nii.gz")
        except volclip.Error as e:
            assert "ch2.nii.gz" in str(e) and "more than the limit of 1.0 MiB" in str(e), e
        else:
            raise AssertionError("ch2 (6.8 MiB) loaded under a 1 MiB limit")
        volclip.set_max_memory(None)
        assert volclip.get_max_memory() == 1 << 30
        assert volclip.load_volume(T / "ch2.nii.gz").array().shape == (181, 217, 181)
        for bad in ("lots", -5):
            try:
                volclip.set_max_memory(bad)
            except volclip.Error:
                pass
            else:
                raise AssertionError(f"set_max_memory({{bad!r}}) accepted")
        (Path("outside") / "data.raw").unlink()
        (Path("outside") / "data.raw").write_bytes(bytes([7]) * 512)
        try:
            volclip.load_volume("inside/dotdot.nhdr")
        except volclip.Error as e:
            assert "outside the header's folder" in str(e), e
        else:
            raise AssertionError("data outside the folder read without allow_outside_data")
        vol = volclip.load_volume("inside/dotdot.nhdr", allow_outside_data=True)
        assert tuple(vol.range) == (7.0, 7.0), vol.range
        assert volclip.info("inside/symlink.mhd", allow_outside_data=True)["range"] == [7.0, 7.0]
        # The permission was for those calls alone.
        try:
            volclip.info("inside/symlink.mhd")
        except volclip.Error:
            pass
        else:
            raise AssertionError("allow_outside_data outlived its call")
        try:
            volclip.load_volume(T / "ch2.nii.gz", frame=-3)
        except volclip.Error as e:
            assert "ch2.nii.gz" in str(e), e
        else:
            raise AssertionError("frame=-3 accepted")
    """
    # Inputs of its own: this test replaces the FIFO.
    subprocess.run([sys.executable, str(MAKE_INPUTS), str(tmp_path), str(TEMPLATES)], check=True)
    returncode, _, err, _, _ = run_child(code, tmp_path)
    assert returncode == 0, err[-3000:]


def test_library_warnings_come_as_user_warnings_and_none_of_a_failed_call(volclip, tmp_path):
    import struct
    import warnings
    # A NIfTI whose sform (sform_code 1) has an infinite row: read with the voxel sizes, and a
    # warning naming the file.
    header = bytearray(352)
    struct.pack_into("<i", header, 0, 348)
    struct.pack_into("<8h", header, 40, 3, 8, 8, 8, 1, 1, 1, 1)
    struct.pack_into("<2h", header, 70, 2, 8)  # uint8
    struct.pack_into("<4f", header, 76, 1.0, 2.0, 2.0, 2.0)
    struct.pack_into("<f", header, 108, 352.0)
    struct.pack_into("<h", header, 254, 1)  # sform_code
    struct.pack_into("<4f", header, 280, float("inf"), 0.0, 0.0, 0.0)
    header[344:348] = b"n+1\0"
    path = tmp_path / "inf-sform.nii"
    path.write_bytes(bytes(header) + bytes(range(256)) * 2)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        vol = volclip.load_volume(path)
    messages = [str(w.message) for w in caught if issubclass(w.category, UserWarning)]
    assert any("inf-sform.nii" in m and "not finite" in m for m in messages), messages
    assert list(vol.spacing) == [2.0, 2.0, 2.0]
    # A call that fails after a warning raises its error alone; the next call brings none of it.
    truncated = tmp_path / "inf-sform-cut.nii"
    truncated.write_bytes(bytes(header) + bytes(100))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            volclip.load_volume(truncated)
        except volclip.Error as e:
            assert "truncated" in str(e)
        else:
            raise AssertionError("a truncated file loaded")
        volclip.info(tmp_path / "inf-sform.nii")
    messages = [str(w.message) for w in caught]
    assert not any("inf-sform-cut.nii" in m for m in messages), messages
