"""Shared helpers of the Python tests (run by ctest, see tests/CMakeLists.txt).

Prerequisites (the mricron-data files, the volclip binary, nibabel, ...) go through
`require(condition, what)`: a skip for a user, a failure under VOLCLIP_TEST_REQUIRE_ALL=1,
which CI sets (.ci/run), as tests/support/TestData.h does for the C++ tests.

Environment (ctest sets it; by hand, set at least PYTHONPATH=build/python):
  VOLCLIP_BINARY     the volclip program (default: build/bin/volclip of this checkout)
  VOLCLIP_BUILD_DIR  the build folder (default: build/ of this checkout), for the install test
"""

import io
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
TEMPLATES = Path("/usr/share/mricron/templates")
# The hippocampi of the AAL atlas (aal.nii.txt: 37 Hippocampus_L, 38 Hippocampus_R).
HIPPOCAMPI = [37, 38]


def prerequisites_required():
    return os.environ.get("VOLCLIP_TEST_REQUIRE_ALL", "0") not in ("", "0")


def require(condition, what):
    """End the test unless `condition` holds: fail under VOLCLIP_TEST_REQUIRE_ALL (CI), else skip."""
    if condition:
        return
    if prerequisites_required():
        pytest.fail(f"missing prerequisite (VOLCLIP_TEST_REQUIRE_ALL is set): {what}")
    pytest.skip(f"missing prerequisite: {what}")


def _import_volclip():
    try:
        import volclip  # noqa: F401
    except ModuleNotFoundError as e:
        if e.name != "volclip":
            raise
        return None
    return volclip


@pytest.fixture(scope="session")
def volclip():
    """The module; a missing one is a missing prerequisite (PYTHONPATH), a broken one fails."""
    module = _import_volclip()
    require(module is not None,
            "the volclip module (build it, then PYTHONPATH=build/python; sys.path: "
            f"{os.pathsep.join(sys.path)})")
    return module


def template(name, package="mricron-data"):
    path = TEMPLATES / name
    require(path.exists(), f"{path} not found (Debian package {package})")
    return path


@pytest.fixture(scope="session")
def ch2():
    return template("ch2.nii.gz")


@pytest.fixture(scope="session")
def aal():
    template("aal.nii.txt")
    return template("aal.nii.gz")


@pytest.fixture(scope="session")
def harvard_oxford():
    return template("HarvardOxford-cort-maxprob-thr0-1mm.nii.gz")


@pytest.fixture(scope="session")
def nib():
    try:
        import nibabel
    except ImportError:
        nibabel = None
    require(nibabel is not None, "nibabel (Debian package python3-nibabel)")
    return nibabel


@pytest.fixture(scope="session")
def volclip_binary():
    path = Path(os.environ.get("VOLCLIP_BINARY", REPO / "build" / "bin" / "volclip"))
    require(path.is_file() and os.access(path, os.X_OK),
            f"the volclip program {path} (build it, or set VOLCLIP_BINARY)")
    return path


@pytest.fixture(scope="session")
def build_dir():
    path = Path(os.environ.get("VOLCLIP_BUILD_DIR", REPO / "build"))
    require((path / "CMakeCache.txt").is_file(), f"a configured build folder {path} (VOLCLIP_BUILD_DIR)")
    return path


@pytest.fixture(scope="session")
def ch2_volume(volclip, ch2):
    return volclip.load_volume(str(ch2))


@pytest.fixture(scope="session")
def aal_labels(volclip, aal):
    return volclip.load_labels(str(aal))


# ---------------------------------------------------------------- pictures


def read_png(path_or_bytes):
    """A PNG as a uint8 array (H, W, C), read with Pillow (matplotlib's dependency)."""
    try:
        from PIL import Image
    except ImportError:
        Image = None
    require(Image is not None, "Pillow (Debian package python3-pil)")
    source = io.BytesIO(path_or_bytes) if isinstance(path_or_bytes, bytes) else path_or_bytes
    with Image.open(source) as image:
        assert image.format == "PNG", f"{path_or_bytes if not isinstance(path_or_bytes, bytes) else 'bytes'}: not a PNG"
        return np.asarray(image.convert("RGBA"))


def psnr(a, b):
    """PSNR in dB of two uint8 pictures of one shape (identical: inf)."""
    a = np.asarray(a)
    b = np.asarray(b)
    assert a.shape == b.shape, f"shapes differ: {a.shape} and {b.shape}"
    mse = np.mean((a.astype(np.float64) - b.astype(np.float64)) ** 2)
    if mse == 0:
        return float("inf")
    return 10.0 * np.log10(255.0 ** 2 / mse)


def assert_rgb_close(actual, expected, min_psnr=60.0, what="picture"):
    """The RGB of two (H, W, 4 or 3) uint8 pictures within min_psnr dB, with the worst pixel named."""
    actual = np.asarray(actual)
    expected = np.asarray(expected)
    assert actual.shape[:2] == expected.shape[:2], \
        f"{what}: size {actual.shape[:2]} against {expected.shape[:2]}"
    a = actual[..., :3]
    e = expected[..., :3]
    value = psnr(a, e)
    if value < min_psnr:
        diff = np.abs(a.astype(int) - e.astype(int)).max(axis=2)
        y, x = np.unravel_index(np.argmax(diff), diff.shape)
        pytest.fail(f"{what}: PSNR {value:.2f} dB < {min_psnr} dB; largest difference {diff.max()} at "
                    f"(x {x}, y {y}): {a[y, x].tolist()} against {e[y, x].tolist()}; "
                    f"{np.count_nonzero(diff > 2)} pixels differ by more than 2")
    return value


def object_pixels(picture, background=(0, 0, 0)):
    """How many pixels differ from the background colour (0..1) by more than 2 levels."""
    bg = np.round(np.asarray(background, dtype=float) * 255)
    return int(np.count_nonzero(np.abs(np.asarray(picture)[..., :3].astype(float) - bg).max(axis=2) > 2))


# ---------------------------------------------------------------- processes


def run_cli(binary, *args, timeout=120):
    """Run the volclip program; its exit code must be 0."""
    command = [str(binary), *map(str, args)]
    result = subprocess.run(command, capture_output=True, text=True, timeout=timeout)
    assert result.returncode == 0, (f"{' '.join(command)}: exit code {result.returncode}\n"
                                    f"{result.stderr}")
    return result


def run_python(code, timeout=120, cwd=None, env=None):
    """Run Python code in a fresh interpreter (Debian's, as this one), so that a crash of the
    module (a signal) fails the test instead of ending pytest. Returns the CompletedProcess."""
    result = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True,
                            text=True, timeout=timeout, cwd=cwd, env=env)
    return result


def assert_isolated(code, timeout=120):
    """Run `code` in a fresh interpreter with `volclip`, `np`, `T` (the mricron templates) and
    `expect_raises(types, fn, *args, one_line=True, **kwargs)` defined (the exception must be
    one of `types`, its message non-empty and, with one_line, of one line); the code must exit 0
    (no crash, no failed assertion)."""
    prelude = f"""
import sys, numpy as np, volclip
from pathlib import Path
T = Path({str(TEMPLATES)!r})
def expect_raises(types, fn, *args, one_line=True, **kwargs):
    try:
        fn(*args, **kwargs)
    except types as e:
        message = str(e)
        assert message, f"{{type(e).__name__}} with an empty message"
        if one_line:
            assert "\\n" not in message.strip(), f"a message of more than one line: {{message!r}}"
        return e
    except BaseException as e:
        raise AssertionError(f"expected {{types}}, got {{type(e).__name__}}: {{e}}") from e
    raise AssertionError(f"expected {{types}}, nothing was raised")
"""
    result = run_python(prelude + textwrap.dedent(code), timeout=timeout)
    if result.returncode != 0:
        how = (f"killed by signal {-result.returncode} (the interpreter crashed)"
               if result.returncode < 0 else f"exit code {result.returncode}")
        pytest.fail(f"{how}\n--- code\n{textwrap.dedent(code).strip()}\n--- stderr\n{result.stderr[-4000:]}")
    return result
