"""Cohorts on Dask: ``render_cohort`` renders each subject of a manifest (or a BIDS folder) as
``volclip batch`` does, in Dask tasks of a few subjects each, and writes the same HTML report.

Each task runs ``volclip batch ... --subjects ID,...`` for a few subjects in a process of its
own, with a GL context of its own, so the pictures are byte for byte those of ``volclip batch`` and ``volclip render``, and
a task that dies with its worker is simply run again by Dask elsewhere::

    import volclip.batch
    result = volclip.batch.render_cohort("cohort.csv", "hippocampi-probe", "qc/",
                                         views=["preset", "left", "superior"])
    print(result.index, result.failed)

With no client, a ``dask.distributed.LocalCluster`` of worker processes runs the tasks on this
machine, one task at a time per worker; without a GPU, llvmpipe's threads (``LP_NUM_THREADS``) are
split between the workers. With a client, any Dask cluster runs them: dask-jobqueue's
``SLURMCluster``, a Kubernetes cluster, or ``Client("tcp://scheduler:8786")``. The workers must
see the same files (a shared file system) and the volclip program.
"""

import ctypes
import json
import os
import shutil
import signal
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["render_cohort", "CohortResult", "program"]


def program():
    """The volclip program the tasks run: ``$VOLCLIP_BINARY``, else the one of this build
    (``build/bin/volclip`` beside ``build/python``), else ``volclip`` on ``PATH``."""
    given = os.environ.get("VOLCLIP_BINARY")
    if given:
        return given
    beside = Path(__file__).resolve().parents[2] / "bin" / "volclip"
    if beside.is_file() and os.access(beside, os.X_OK):
        return str(beside)
    found = shutil.which("volclip")
    if found:
        return found
    raise FileNotFoundError("volclip.batch needs the volclip program: set VOLCLIP_BINARY or put "
                            "volclip on PATH")


@dataclass
class CohortResult:
    """What ``render_cohort`` did: the report, and each subject's outcome."""
    output: Path
    index: Path
    rendered: list = field(default_factory=list)   # subject IDs rendered by this call
    up_to_date: list = field(default_factory=list)  # skipped: outputs and inputs unchanged
    failed: dict = field(default_factory=dict)      # subject ID -> its one-line error

    @property
    def ok(self):
        return not self.failed


def _die_with_parent():
    # The task's volclip ends with the worker that started it (a worker killed mid-task), so
    # that it cannot write beside the task Dask runs again elsewhere. PR_SET_PDEATHSIG = 1.
    ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)


def _run(command, env=None):
    return subprocess.run([str(c) for c in command], capture_output=True, text=True, env=env,
                          preexec_fn=_die_with_parent)


def _source(manifest):
    """`volclip batch`'s arguments for a manifest file or a BIDS folder."""
    path = Path(manifest)
    return ["--bids", path] if path.is_dir() else [path]


def _run_options(preset, output, views, turntable, size):
    options = ["--preset", preset, "--output", output, "--views", ",".join(views)]
    if turntable:
        options += ["--turntable", int(turntable)]
    if size is not None:
        width, height = size
        options += ["--size", f"{int(width)}x{int(height)}"]
    return options


def render_subjects(binary, source, options, subjects, threads):
    """One Dask task: `volclip batch ... --subjects A,B,...`; returns [(subject, ok, error)].
    A failure of a subject's input is a result (ok False), not an exception: Dask retries only
    what did not finish (a worker lost, a crash), and a task run again skips the subjects it had
    finished (their records are up to date)."""
    env = dict(os.environ)
    # A Dask nanny tunes glibc's malloc for the worker's Python (MALLOC_TRIM_THRESHOLD_); volclip
    # runs as it does from a shell.
    env.pop("MALLOC_TRIM_THRESHOLD_", None)
    if threads:
        env["LP_NUM_THREADS"] = str(threads)
    result = _run([binary, "batch", *source, *options, "--subjects", ",".join(subjects), "--quiet"],
                  env)
    if result.returncode not in (0, 4):
        raise RuntimeError(f"volclip batch for {','.join(subjects)}: exit code "
                           f"{result.returncode}: {result.stderr.strip()}")
    output = Path(options[options.index("--output") + 1])
    outcomes = []
    for subject in subjects:
        record = json.loads((output / subject / "subject.json").read_text())
        outcomes.append((subject, record["status"] == "ok", record.get("error", "")))
    return outcomes


def _finished(output, subject, since):
    """(subject, ok, error) of a record written since `since` (seconds since the epoch), else
    None."""
    record_file = Path(output) / subject / "subject.json"
    try:
        if record_file.stat().st_mtime < since:
            return None
        record = json.loads(record_file.read_text())
    except (OSError, ValueError):
        return None
    return subject, record["status"] == "ok", record.get("error", "")


def _plan(binary, source, options, force):
    """(to render, up to date) subject IDs, from `volclip batch --dry-run`, which also checks the
    manifest and the preset (volclip.Error, its one-line message, when they are bad)."""
    result = _run([binary, "batch", *source, *options, "--dry-run"])
    if result.returncode != 0:
        from volclip import Error
        raise Error(result.stderr.strip().removeprefix("volclip: "))
    render, current = [], []
    for line in result.stdout.splitlines():
        state, _, subject = line.partition("  ")
        subject = subject.strip()
        (current if state == "up to date" and not force else render).append(subject)
    return render, current


def render_cohort(manifest, preset, output, client=None, views=("preset",), turntable=0,
                  size=None, force=False, n_workers=None, retries=3, subjects_per_task=None):
    """Render every subject of `manifest` (a CSV of subject,volume,labels[,overlay][,preset], or
    a BIDS derivatives folder) with `preset` into `output`, in Dask tasks of a few subjects
    each, and write ``output/index.html``. The keywords are ``volclip batch``'s options: `views` (``"preset"``,
    ``"anterior"``, ``"posterior"``, ``"left"``, ``"right"``, ``"superior"``, ``"inferior"``),
    `turntable` (pictures turning about the subject), `size` ((width, height)), `force` (render
    subjects that are up to date too).

    `client`: a ``dask.distributed.Client`` of any cluster; None starts a LocalCluster of
    `n_workers` processes (default: half the cores, at least 1) for this call. Subjects whose
    outputs are up to date are not submitted. A task lost with its worker runs again, up to
    `retries` times. A task renders `subjects_per_task` subjects (default: the cohort shared
    between the workers, at most 8 a task), so that starting volclip, its GL context and its
    shaders, about half a second, is paid once for them; a task run again skips those of its
    subjects that were finished. Returns a CohortResult; a subject that fails is in
    ``result.failed``, it does not stop the cohort.
    """
    binary = program()
    views = [views] if isinstance(views, str) else list(views)
    source = _source(manifest)
    output = Path(output)
    options = [str(o) for o in _run_options(preset, output, views, turntable, size)]
    if force:
        options.append("--force")
    started = time.time()
    to_render, current = _plan(binary, source, options, force)
    result = CohortResult(output=output, index=output / "index.html", up_to_date=current)

    own_cluster = None
    if client is None and to_render:
        from dask.distributed import Client, LocalCluster
        cores = os.cpu_count() or 1
        n_workers = n_workers or max(1, cores // 2)
        own_cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                                   dashboard_address=None)
        client = Client(own_cluster)
    try:
        if to_render:
            # The workers of a LocalCluster share this machine: without a GPU each one's
            # llvmpipe gets its share of the cores (with a GPU the variable is ignored). A
            # cluster given keeps its workers' own settings.
            threads = max(1, (os.cpu_count() or 1) // n_workers) if own_cluster else None
            workers = len(client.scheduler_info()["workers"]) or 1
            per_task = subjects_per_task or min(8, max(1, -(-len(to_render) // workers)))
            chunks = [to_render[i:i + per_task] for i in range(0, len(to_render), per_task)]
            futures = client.map(render_subjects, [binary] * len(chunks), [source] * len(chunks),
                                 [options] * len(chunks), chunks, [threads] * len(chunks),
                                 retries=retries, pure=False)
            # A task that still fails after its retries (volclip itself failing on one of its
            # subjects) fails its subjects alone: the others' results and the report stand.
            for chunk, future in zip(chunks, futures):
                try:
                    outcomes = future.result()
                except Exception as e:  # the task's own exception, raised here by Dask
                    # Its subjects that this call finished (a record written since it began)
                    # stand; the others fail with the task.
                    problem = f"the task failed: {' '.join(str(e).split())}"
                    outcomes = [_finished(output, s, started) or (s, False, problem)
                                for s in chunk]
                for subject, ok, error in outcomes:
                    if ok:
                        result.rendered.append(subject)
                    else:
                        result.failed[subject] = error
    finally:
        if own_cluster is not None:
            client.close()
            own_cluster.close()
    report = _run([binary, "batch", "--report", output, "--quiet"])
    if report.returncode not in (0, 4):
        raise RuntimeError(f"volclip batch --report {output}: {report.stderr.strip()}")
    for subject in current:
        record = json.loads((output / subject / "subject.json").read_text())
        if record["status"] != "ok":
            result.failed[subject] = record.get("error", "")
    return result
