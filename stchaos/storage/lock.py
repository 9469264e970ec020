"""One run per output file: a lock file ``<out>.lock`` held for the run's duration.

Two runs writing the same ``--out`` would each replace the other's file (the
last writer silently wins). A run therefore takes ``<out>.lock`` before it
computes anything and holds it until it is done; a second run finds it held
and stops at once with one line naming the other run's process id.

The lock is an exclusive ``flock`` on the lock file, which the operating
system releases when its process ends, however it ends: a lock file left by a
killed run is simply taken over (where the system has no ``flock``, as on
Windows, nothing is locked). The file holds ``<pid> <host>`` of its
holder, for the message. Locks are reentrant within a process (a command that
holds the lock of its ``--out`` calls run functions that take it again).
"""

from __future__ import annotations

import contextlib
import functools
import inspect
import os
import socket
import threading
from pathlib import Path

from stchaos.errors import InputError
from stchaos.storage.atomic import check_writable

_held: dict[str, list] = {}  # resolved lock path -> [fd, count]
_guard = threading.Lock()


def lock_path(path) -> Path:
    """The lock file of the output ``path``."""
    path = Path(path)
    return path.with_name(path.name + ".lock")


def _holder(lock: Path) -> str:
    try:
        text = lock.read_text().split()
    except OSError:
        return "another process"
    if not text:
        return "another process"
    where = f" on {text[1]}" if len(text) > 1 and text[1] != socket.gethostname() else ""
    return f"process {text[0]}{where}"


def _acquire(lock: Path, path) -> int | None:
    try:
        import fcntl
    except ImportError:  # no flock (Windows): no lock
        return None
    while True:
        fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise InputError(f"{path} is being written by another run ({_holder(lock)} holds "
                             f"{lock}); wait for it to finish or choose another output file") from None
        except OSError:
            os.close(fd)
            raise
        # the holder before us may have removed the file between our open and our flock: then retry
        try:
            same = os.fstat(fd).st_ino == os.stat(lock).st_ino
        except FileNotFoundError:
            same = False
        if same:
            os.ftruncate(fd, 0)
            os.write(fd, f"{os.getpid()} {socket.gethostname()}\n".encode())
            return fd
        os.close(fd)


@contextlib.contextmanager
def output_lock(path):
    """``with output_lock(out)``: hold ``<out>.lock`` (after :func:`check_writable`), or raise InputError.

    ``path`` None: nothing to lock.
    """
    if path is None:
        yield
        return
    check_writable(path)
    lock = lock_path(path)
    key = str(lock.absolute())
    with _guard:
        entry = _held.get(key)
        if entry is None:
            entry = _held[key] = [_acquire(lock, path), 0]
        entry[1] += 1
    try:
        yield
    finally:
        with _guard:
            entry[1] -= 1
            if entry[1] == 0:
                del _held[key]
                if entry[0] is not None:
                    with contextlib.suppress(OSError):
                        lock.unlink()
                    os.close(entry[0])


def locks_output(argument: str):
    """Decorator: hold the lock of the output named by ``argument`` (None: none) while the function runs."""

    def decorate(func):
        signature = inspect.signature(func)

        @functools.wraps(func)
        def wrapper(*args, **kwargs):
            try:
                out = signature.bind(*args, **kwargs).arguments.get(argument)
            except TypeError:  # a wrong call: let the function itself say so
                return func(*args, **kwargs)
            with output_lock(out):
                return func(*args, **kwargs)

        return wrapper

    return decorate
