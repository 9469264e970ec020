"""Campaigns in chunks, shared by the benchmark scripts that run one: a child command for at most a wall time.

A campaign is a resumable ``stchaos`` command (its ``--out`` file keeps every
finished unit of work). :func:`run_chunk` runs it as a child process for at
most ``seconds``; when the time is up the child is interrupted with SIGINT to
its own process group (so its dask workers shut down too; SIGKILL after a
grace period) and the next chunk, the same command again, resumes from the
file. :func:`load_chunks` and :func:`save_chunks` keep the log of the chunks
(their wall times, the machine's load, whether they finished) beside the file.

Used by ``bench_extensive_kymchaos.py``, ``bench_phase_diagram_paper.py`` and ``bench_phase_diagram_recheck.py``.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: seconds an interrupted child may take to write what it has and exit before it is killed
GRACE_S = 60.0


def shown(path) -> str:
    """A path as a committed summary shows it: relative to the repository when inside it."""
    path = Path(path).resolve()
    try:
        return str(path.relative_to(ROOT))
    except ValueError:
        return str(path)


def stchaos_command(*args) -> list:
    """``python -m stchaos ARGS`` with this interpreter (the checkout is put on PYTHONPATH by :func:`run_chunk`)."""
    return [sys.executable, "-m", "stchaos", *map(str, args)]


def run_chunk(cmd: list, seconds: float, grace_s: float = GRACE_S) -> dict:
    """Run ``cmd`` for at most ``seconds`` of wall time; interrupt its process group when the time is up.

    Returns
    -------
    dict
        ``wall_s``, ``load_before``, ``load_after`` (1-minute load averages),
        ``finished`` (ran to its end within the time), ``returncode`` (130 for
        an interrupted ``stchaos`` command), ``stderr_tail`` (its last 2000
        characters) and ``command`` (what ran, without the interpreter's path).
        What the child prints on stdout is not kept (its results are in its
        ``--out`` file).
    """
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    load, t0 = os.getloadavg()[0], time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env,
                            start_new_session=True)
    try:
        _, stderr = proc.communicate(timeout=max(seconds, 0.0))
        finished = True
    except subprocess.TimeoutExpired:
        finished = False
        os.killpg(proc.pid, signal.SIGINT)  # its own group (start_new_session): the child and its dask workers
        try:
            _, stderr = proc.communicate(timeout=grace_s)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            _, stderr = proc.communicate()
    return {"wall_s": time.perf_counter() - t0, "load_before": load, "load_after": os.getloadavg()[0],
            "finished": finished, "returncode": proc.returncode, "stderr_tail": (stderr or "")[-2000:],
            "command": " ".join(["python", *map(str, cmd[1:])])}


def load_chunks(path) -> list:
    """The log of the chunks run so far (``[]`` before the first)."""
    path = Path(path)
    return json.loads(path.read_text()) if path.exists() else []


def save_chunks(path, chunks: list) -> None:
    """Write the log of the chunks (atomically; never NaN)."""
    from stchaos.storage.atomic import atomic_path

    text = json.dumps(chunks, allow_nan=False)
    with atomic_path(Path(path)) as tmp:
        Path(tmp).write_text(text)
