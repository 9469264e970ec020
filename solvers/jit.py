"""The one place that owns numba options.

Kernels are written as plain Python functions decorated with :func:`kernel`
(numba's ``register_jitable``): they stay callable from Python, and a jitted
factory closure that captures them inlines them. Factories compile their
closures with :func:`compile_closure`, which caches on disk.

Why this shape: numba keys the disk cache of a closure on the pickled values
of its captured variables. A captured numba *dispatcher* pickles with a
per-process id, so the cache would miss in every new process; a captured
``register_jitable`` function pickles by reference (module and name) and the
cache hits. Pickling by reference does not see edits to the kernel's source,
so every factory also captures a :func:`source_fingerprint` of the kernels'
files: editing a kernel changes the key and forces a recompile.

Why closures get unique names: numba names a compiled function after its
``__qualname__`` and a per-process counter. Two closures from one factory
(two effect variants of the elastomer kernels, or a stepper loop built for
two systems) have the same qualname, and when each was compiled (and cached)
in a different process they can also get the same counter: loaded from the
disk cache into one process, the second then silently runs the first one's
machine code. :func:`kernel` and :func:`compile_closure` therefore append a
digest of a closure's captured values (flags, numbers, the names of the
kernels it calls, arrays by content) to its qualname, so closures that
differ in what they compile to never share a name.

No ``fastmath`` flags: a blow-up must surface as a non-finite number that the
callers detect, not be optimised away (``nnan``/``ninf``).

Compiling (a cache miss) can take a minute on a first run, while loading from
the disk cache takes a fraction of a second. :func:`on_compile` lets a caller
(the command line) hear of a compilation before it starts, through numba's
event API (the ``numba:compile`` event fires only when numba compiles, not
when it loads a cached function); this module itself prints nothing.
"""

from __future__ import annotations

import functools
import hashlib
import inspect
import types

import numba
import numpy as np
from numba.core import event as _event
from numba.extending import register_jitable

#: numba options shared by every compiled kernel in stchaos.
JIT_OPTIONS = dict(cache=True, nogil=True, fastmath=False, error_model="numpy")


def _captured(value) -> str:
    """What a captured value contributes to the compiled code, as text."""
    target = getattr(value, "py_func", value)
    if isinstance(target, types.FunctionType):
        return f"{target.__module__}.{target.__qualname__}"
    if isinstance(value, np.ndarray):
        return f"array{value.dtype}{value.shape}:{hashlib.sha256(np.ascontiguousarray(value).tobytes()).hexdigest()}"
    return f"{type(value).__name__}:{value!r}"


def unique_name(fn):
    """Append a digest of the values a closure captures to its ``__qualname__`` (see the module notes).

    Functions without captured variables are returned unchanged. Cells still
    empty when ``fn`` is decorated (a function defined later in the factory)
    are skipped: they are filled by the factory, not chosen by its arguments.
    """
    if not fn.__closure__:
        return fn
    parts = []
    for name, cell in zip(fn.__code__.co_freevars, fn.__closure__):
        try:
            parts.append(f"{name}={_captured(cell.cell_contents)}")
        except ValueError:  # empty cell
            continue
    fn.__qualname__ = f"{fn.__qualname__}_{hashlib.sha256('|'.join(parts).encode()).hexdigest()[:12]}"
    return fn


def kernel(fn):
    """Mark ``fn`` as a kernel that jitted factories may call (and inline).

    The function remains an ordinary Python function, so it can also be
    called on NumPy arrays directly (slowly) for debugging. A closure gets a
    unique name (:func:`unique_name`).
    """
    return register_jitable(unique_name(fn))


def compile_closure(fn):
    """Compile a factory's closure with the project's numba options, under a unique name."""
    return numba.njit(**JIT_OPTIONS)(unique_name(fn))


def jit(fn):
    """Compile a module-level function with the project's numba options."""
    return numba.njit(**JIT_OPTIONS)(fn)


class _CompileListener(_event.Listener):
    """Calls ``callback(name)`` at the start of each outermost numba compilation."""

    def __init__(self, callback):
        self.callback = callback
        self.depth = 0

    def on_start(self, event):
        if self.depth == 0:
            fn = getattr(event.data.get("dispatcher"), "py_func", None)
            self.callback(getattr(fn, "__module__", "?") + "." + getattr(fn, "__qualname__", "?"))
        self.depth += 1

    def on_end(self, event):
        self.depth = max(0, self.depth - 1)


_listener: _CompileListener | None = None


def on_compile(callback) -> None:
    """Call ``callback(name)`` before numba compiles a function (not when it loads one from the disk cache).

    ``name`` is the function's module and qualified name. One callback at a
    time: a new one replaces the old, ``None`` removes it. Compilations nested
    inside another (a function compiled because the one being compiled calls
    it) are not reported apart.
    """
    global _listener
    if _listener is not None:
        _event.unregister("numba:compile", _listener)
        _listener = None
    if callback is not None:
        _listener = _CompileListener(callback)
        _event.register("numba:compile", _listener)


def _source_files(fn, seen: set, depth: int = 2) -> set[str]:
    """Source files of ``fn`` and of the module-level functions it calls."""
    files: set[str] = set()
    fn = getattr(fn, "py_func", fn)
    if not isinstance(fn, types.FunctionType) or id(fn) in seen:
        return files
    seen.add(id(fn))
    try:
        files.add(inspect.getsourcefile(fn) or "")
    except TypeError:
        return files
    if depth > 0:
        for name in fn.__code__.co_names:
            target = fn.__globals__.get(name)
            if isinstance(target, types.FunctionType) or hasattr(target, "py_func"):
                files |= _source_files(target, seen, depth - 1)
    return files


@functools.lru_cache(maxsize=None)
def source_fingerprint(*fns) -> str:
    """A short hash of the source files that define ``fns`` and their callees.

    Factories capture it so that the on-disk cache of a closure is keyed on
    the kernel sources it inlines, not only on their names. Memoised: the
    files are read once per process, not at every stepper a sweep builds.
    """
    seen: set = set()
    files: set[str] = set()
    for fn in fns:
        files |= _source_files(fn, seen)
    digest = hashlib.sha256()
    for path in sorted(f for f in files if f):
        try:
            with open(path, "rb") as handle:
                digest.update(handle.read())
        except OSError:
            digest.update(path.encode())
    return digest.hexdigest()[:16]
