"""The one compile switch of the package's kernels (every block's numerics are Numba functions).

Each block of the loop (vehicle, current, waves, trajectory, guidance, channels, laws, sensors,
faults, the loop itself) keeps its numerics in ``@jit`` functions of its own module, working on
the block's typed record (a :class:`typing.NamedTuple` built by the block's frozen parameter
object) and preallocated float64 arrays; the object's methods call them, and so does the
compiled closed loop. Without Numba (not installed, or ``NUMBA_DISABLE_JIT=1``) the same
functions run as plain Python, slowly; without a writable cache directory they are compiled on
every process start. A one-line notice on stderr says which.

Examples
--------
>>> jit_mode() in ("numba", "numba-nocache", "python")
True
"""

from __future__ import annotations

import os
import sys

JIT_MODE = "numba"  # "numba" (cached), "numba-nocache" or "python"


def _notice(msg: str) -> None:
    print(f"auvtrack: {msg}", file=sys.stderr)


try:  # pragma: no cover - depends on the environment
    import numba as _numba
except ImportError:  # pragma: no cover
    _numba = None
    JIT_MODE = "python"
    _notice("numba is not installed; the kernels run uncompiled (slow)")

if _numba is not None and os.environ.get("NUMBA_DISABLE_JIT", "0") not in ("", "0"):
    JIT_MODE = "python"
    _notice("NUMBA_DISABLE_JIT is set; the kernels run uncompiled (slow)")


def jit(fn):
    """``numba.njit(cache=True)``, or without cache if no cache dir is writable, or plain."""
    global JIT_MODE
    if _numba is None or JIT_MODE == "python":
        return fn
    if JIT_MODE == "numba":
        try:
            return _numba.njit(cache=True)(fn)
        except RuntimeError as exc:  # no writable cache locator
            JIT_MODE = "numba-nocache"
            _notice(f"numba cannot cache ({exc}); compiling on every start")
    return _numba.njit(cache=False)(fn)


def inline(fn):
    """A kernel helper inlined into its callers (cached with them)."""
    if _numba is None or JIT_MODE == "python":
        return fn
    return _numba.njit(inline="always")(fn)


def jit_mode() -> str:
    """How the kernels run: ``"numba"`` (cached), ``"numba-nocache"`` or ``"python"``."""
    return JIT_MODE


def engine_name() -> str:
    """``"compiled"`` when the kernels are compiled, else ``"python"``."""
    return "compiled" if JIT_MODE.startswith("numba") else "python"
