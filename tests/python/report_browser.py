"""What a cohort report (`volclip batch`'s DIR/index.html) shows in a browser: a helper for the
pytest tests, not a test itself.

inspect_report loads the page in headless Chromium, lets it run its scripts and load its
thumbnails, and returns what a reader sees: the subjects in page order, the failed ones with
their errors, the thumbnails' decoded widths, and optionally the order after a click on a volume
header. It does so through a wrapper page in a temporary folder of its own (the report's folder
is never written) that shows index.html in an iframe, inspects the iframe's document and writes
its findings, base64-encoded JSON, into its own DOM, which Chromium's --dump-dom prints.

Chromium runs with no network (every host name resolves to nothing) and a throwaway profile.
Standard library only.
"""

import base64
import json
import os
import pathlib
import re
import shutil
import signal
import subprocess
import tempfile

TIMEOUT_S = 60
_DEBIAN_CHROMIUM = "/usr/bin/chromium"
_RESULT = re.compile(r'<pre id="volclip-result">([A-Za-z0-9+/=]*)</pre>')

# The wrapper page. It waits for the iframe's load event (which comes after every <img> of the
# report has loaded or failed), reads the table, clicks the volume header if asked, and lets the
# page's script run before it reads the order again.
_WRAPPER = """<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>report inspection</title></head>
<body>
<pre id="volclip-result"></pre>
<iframe id="report" width="1280" height="900"></iframe>
<script>
'use strict';
const SORT_COLUMN = __SORT_COLUMN__;
const frame = document.getElementById('report');

function finish(result) {
    const bytes = new TextEncoder().encode(JSON.stringify(result));
    let binary = '';
    for (const byte of bytes) binary += String.fromCharCode(byte);
    document.getElementById('volclip-result').textContent = btoa(binary);
}

function subjects(doc) {
    return Array.from(doc.querySelectorAll('#cohort tr.subject'), row => row.dataset.subject);
}

function inspect() {
    const doc = frame.contentDocument;
    if (!doc || !doc.getElementById('cohort')) {
        return finish({error: 'the page has no <table id="cohort"> (or cannot be read: '
                              + 'is --allow-file-access-from-files given?)'});
    }
    const failed = {};
    for (const row of doc.querySelectorAll('#cohort tr.subject')) {
        const cell = row.querySelector('td.error');
        if (cell) failed[row.dataset.subject] = cell.textContent.trim();
    }
    const result = {
        rows: subjects(doc),
        failed: failed,
        thumbnails: Array.from(doc.querySelectorAll('#cohort img'), img => img.naturalWidth),
    };
    if (SORT_COLUMN === null) return finish(result);
    const header = doc.querySelector(`#cohort th.sort.volume[data-column="${SORT_COLUMN}"]`);
    if (!header) return finish({error: `no volume header with data-column="${SORT_COLUMN}"`});
    header.click();
    setTimeout(() => {
        result.sorted_rows = subjects(doc);
        result.sorted_values = Array.from(doc.querySelectorAll('#cohort tr.subject'), row => {
            const cell = row.querySelector(`td.volume[data-column="${SORT_COLUMN}"]`);
            return cell && cell.hasAttribute('data-value') ? cell.dataset.value : null;
        });
        finish(result);
    }, 100);
}

frame.addEventListener('load', () => {
    try {
        inspect();
    } catch (error) {
        finish({error: String(error)});
    }
});
frame.src = __REPORT_URL__;
</script>
</body></html>
"""


class ChromiumError(RuntimeError):
    """Chromium did not run, timed out, or the page did not give what was asked."""


def chromium() -> str | None:
    """The path of Debian's chromium (or one on PATH), or None when there is none."""
    if os.access(_DEBIAN_CHROMIUM, os.X_OK):
        return _DEBIAN_CHROMIUM
    return shutil.which("chromium")


def _run_chromium(arguments: list[str], profile: pathlib.Path) -> tuple[str, bytes]:
    """Run headless Chromium with `arguments` after the common flags; its stdout as text and
    its stderr.

    Chromium starts helper processes (zygote, renderer, GPU); it runs in a session of its own
    so that a timeout ends all of them, not only the launcher.
    """
    program = chromium()
    if program is None:
        raise ChromiumError(f"no Chromium: neither {_DEBIAN_CHROMIUM} nor chromium on PATH")
    command = [
        program,
        "--headless",
        # Root (containers, CI) cannot start Chromium with its sandbox; the page is a local file
        # and the network is off.
        "--no-sandbox",
        "--disable-gpu",
        "--disable-dev-shm-usage",
        "--no-first-run",
        "--no-default-browser-check",
        "--disable-extensions",
        "--disable-background-networking",
        "--disable-sync",
        "--host-resolver-rules=MAP * ~NOTFOUND",
        f"--user-data-dir={profile}",
        *arguments,
    ]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               stdin=subprocess.DEVNULL, start_new_session=True)
    try:
        stdout, stderr = process.communicate(timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        stdout, stderr = process.communicate()
        raise ChromiumError(f"Chromium ran past {TIMEOUT_S} s: {' '.join(command)}\n"
                            f"{_tail(stderr)}") from None
    if process.returncode != 0:
        raise ChromiumError(f"Chromium exited with code {process.returncode}: "
                            f"{' '.join(command)}\n{_tail(stderr)}")
    return stdout.decode("utf-8", "replace"), stderr


def _tail(stderr: bytes, lines: int = 20) -> str:
    return "\n".join(stderr.decode("utf-8", "replace").splitlines()[-lines:])


def inspect_report(index_html: pathlib.Path, screenshot: pathlib.Path | None = None,
                   sort_column: int | None = None) -> dict:
    """What `index_html` shows in headless Chromium once it has loaded and run its scripts.

    Returns {"rows": [subject ids in page order], "failed": {subject: error text},
    "thumbnails": [naturalWidth of every <img> of the table, 0 for one that did not decode]};
    with `sort_column` (a volume column's index) also "sorted_rows", the subject ids after one
    click on that column's header, and "sorted_values", their volumes (data-value as a float,
    None when unknown). With `screenshot` (a path), also writes a 1280x900 PNG of the page there.
    Raises ChromiumError when Chromium fails or the page lacks what is inspected.
    """
    index_html = pathlib.Path(index_html).resolve()
    if not index_html.is_file():
        raise FileNotFoundError(f"no report at {index_html}")
    if sort_column is not None and (not isinstance(sort_column, int) or sort_column < 0):
        raise ValueError(f"sort_column must be a volume column's index, not {sort_column!r}")

    with tempfile.TemporaryDirectory(prefix="volclip-report-") as scratch:
        scratch = pathlib.Path(scratch)
        wrapper = scratch / "inspect.html"
        wrapper.write_text(
            _WRAPPER.replace("__SORT_COLUMN__", json.dumps(sort_column))
                    .replace("__REPORT_URL__", json.dumps(index_html.as_uri())),
            encoding="utf-8")
        dom, stderr = _run_chromium(
            ["--allow-file-access-from-files", "--virtual-time-budget=10000", "--dump-dom",
             wrapper.as_uri()],
            scratch / "profile")
        result = _parse_result(dom, stderr)

        if screenshot is not None:
            screenshot = pathlib.Path(screenshot).resolve()
            screenshot.unlink(missing_ok=True)
            _run_chromium(["--window-size=1280,900", "--hide-scrollbars",
                           f"--screenshot={screenshot}", index_html.as_uri()],
                          scratch / "profile")
            if not screenshot.is_file():
                raise ChromiumError(f"Chromium wrote no screenshot at {screenshot}")

    if "sorted_values" in result:
        result["sorted_values"] = [None if value is None else float(value)
                                   for value in result["sorted_values"]]
    return result


def _parse_result(dom: str, stderr: bytes) -> dict:
    match = _RESULT.search(dom)
    if match is None:
        raise ChromiumError("the wrapper page wrote no result (Chromium's DOM has no "
                            f"volclip-result)\n{_tail(stderr)}")
    if not match.group(1):
        raise ChromiumError("the report did not finish loading within Chromium's virtual time "
                            f"budget\n{_tail(stderr)}")
    result = json.loads(base64.b64decode(match.group(1)).decode("utf-8"))
    if "error" in result:
        raise ChromiumError(f"inspecting the report: {result['error']}")
    return result
