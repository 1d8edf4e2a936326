"""The one compile switch of the package's kernels (every block's numerics are Numba functions).

Each block of the loop (vehicle, current, waves, trajectory, guidance, channels, laws, sensors,
faults, the loop itself) keeps its numerics in ``@jit`` functions of its own module, working on
the block's typed record (a :class:`typing.NamedTuple` built by the block's frozen parameter
object) and preallocated float64 arrays; the object's methods call them, and so does the
compiled closed loop. Without Numba (not installed, or ``NUMBA_DISABLE_JIT=1``) the same
functions run as plain Python, slowly; without a writable cache directory, or with
``AUVTRACK_NUMBA_CACHE=0``, they are compiled on every process start. A one-line notice on
stderr says which.

The compiled code is cached in one directory per version of the package's sources
(:func:`source_key`: a hash of every ``.py`` under the package, the Numba version and the
Python's cache tag), so an edit anywhere in the package recompiles every kernel that might
inline it. Numba's own cache invalidates a function by its defining file only, so a kernel
calling another module's kernel would otherwise keep the callee's old code. The directory is
``auvtrack/__pycache__/numba/<key>/`` in the package, or under ``NUMBA_CACHE_DIR`` if that is
set, or under Numba's user-wide cache directory if the package is read-only; the
:data:`KEEP` most recently used keys are kept there, older ones removed. Functions
defined outside the package (benchmarks, user code) keep Numba's ordinary cache.

Examples
--------
>>> jit_mode() in ("numba", "numba-nocache", "python")
True
>>> cache_dir() is None or source_key() in cache_dir()
True
"""

from __future__ import annotations

import functools
import hashlib
import os
import re
import shutil
import sys
import tempfile

JIT_MODE = "numba"  # "numba" (cached), "numba-nocache" or "python"
KEEP = 4  # key directories kept: the current one and the last few (branch switches stay warm)
CACHE_SWITCH = "AUVTRACK_NUMBA_CACHE"  # "0" (or "false", "no", "off") turns the cache off

_PKG_DIR = os.path.dirname(os.path.abspath(__file__))
_KEY_RE = re.compile(r"^[0-9a-f]{16}$")
_TOMB_RE = re.compile(r"^[0-9a-f]{16}\.stale-[0-9]+-[0-9a-f]+$")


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

if JIT_MODE == "numba":
    _switch = os.environ.get(CACHE_SWITCH, "").strip().lower()
    if _switch in ("0", "false", "no", "off"):
        JIT_MODE = "numba-nocache"
        _notice(f"{CACHE_SWITCH}={os.environ[CACHE_SWITCH]}; compiling the kernels on every start")
    elif _switch not in ("", "1", "true", "yes", "on"):
        _notice(f"{CACHE_SWITCH} must be 0 or 1, got {os.environ[CACHE_SWITCH]!r}; "
                "the cache stays on")


def source_key(root: str = _PKG_DIR) -> str:
    """The cache key of the package's sources: 16 hex digits of a SHA-256 over every ``.py``
    file under ``root`` (relative path and content, in sorted order; ``__pycache__`` and hidden
    folders skipped), the Numba version and the Python cache tag.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "a.py").write_text("x = 1")
    >>> k = source_key(str(d))
    >>> _ = (d / "notes.txt").write_text("not a source")
    >>> source_key(str(d)) == k
    True
    >>> _ = (d / "a.py").write_text("x = 2")
    >>> source_key(str(d)) == k, len(k)
    (False, 16)
    """
    h = hashlib.sha256()
    h.update(f"numba {getattr(_numba, '__version__', '-')} {sys.implementation.cache_tag}\0"
             .encode())
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames[:] = sorted(d for d in dirnames if d != "__pycache__" and not d.startswith("."))
        for name in sorted(filenames):
            if name.endswith(".py"):
                path = os.path.join(dirpath, name)
                rel = os.path.relpath(path, root).replace(os.sep, "/")
                with open(path, "rb") as f:
                    h.update(rel.encode() + b"\0" + hashlib.sha256(f.read()).digest())
    return h.hexdigest()[:16]


def prune(root: str, key: str, keep: int = KEEP) -> list[str]:
    """Remove the key directories under ``root`` but ``key`` and the ``keep`` - 1 most recently
    used others; returns the names removed. Safe when several processes prune at once: each
    directory is first renamed to a unique tombstone (only one process wins the rename), then
    deleted; a process still running on a removed key recompiles instead of failing. Names
    that are not key directories are left alone.

    Examples
    --------
    >>> import os, tempfile
    >>> root = tempfile.mkdtemp()
    >>> for i, k in enumerate([f"{n:016x}" for n in range(6)] + ["notes"]):
    ...     os.mkdir(os.path.join(root, k)); os.utime(os.path.join(root, k), (i, i))
    >>> prune(root, f"{0:016x}", keep=3)
    ['0000000000000003', '0000000000000002', '0000000000000001']
    >>> sorted(os.listdir(root))
    ['0000000000000000', '0000000000000004', '0000000000000005', 'notes']
    """
    others = []
    for entry in os.scandir(root):
        if _TOMB_RE.match(entry.name):  # left by a process that died while deleting
            shutil.rmtree(entry.path, ignore_errors=True)
        elif _KEY_RE.match(entry.name) and entry.name != key:
            try:
                others.append((entry.stat().st_mtime, entry.name))
            except OSError:  # pruned by another process meanwhile
                pass
    others.sort(reverse=True)
    removed = []
    for _, name in others[max(keep - 1, 0):]:
        tomb = os.path.join(root, f"{name}.stale-{os.getpid()}-{os.urandom(4).hex()}")
        try:
            os.rename(os.path.join(root, name), tomb)
        except OSError:  # another process got there first
            continue
        shutil.rmtree(tomb, ignore_errors=True)
        removed.append(name)
    return removed


def _roots() -> list[str]:
    """Where the key directories may live, in order: ``NUMBA_CACHE_DIR`` (if set), the package's
    ``__pycache__``, Numba's user-wide cache (as Numba's own locators try them)."""
    from numba.core.caching import _CacheLocator
    from numba.misc.appdirs import AppDirs

    # one folder per installed copy of the package, named like Numba names its folders
    sub = _CacheLocator.get_suitable_cache_subpath(os.path.join(_PKG_DIR, "__init__.py"))
    roots = [os.path.join(_PKG_DIR, "__pycache__", "numba")]
    if _numba.config.CACHE_DIR:
        roots.insert(0, os.path.join(_numba.config.CACHE_DIR, sub))
    roots.append(os.path.join(AppDirs(appname="numba", appauthor=False).user_cache_dir, sub))
    return roots


@functools.cache
def _keyed_dir() -> str | None:
    """The current key's directory (created, writable, marked as just used, old keys pruned),
    or None if there is none (the cache is off or nothing is writable)."""
    if JIT_MODE != "numba":
        return None
    key = source_key()
    for root in _roots():
        path = os.path.join(root, key)
        try:
            os.makedirs(path, exist_ok=True)
            tempfile.TemporaryFile(dir=path).close()
            os.utime(path)  # most recently used, so no other process prunes it
        except OSError:
            continue
        try:
            prune(root, key)
        except OSError:  # pragma: no cover - pruning is housekeeping only
            pass
        return path
    return None


def cache_dir() -> str | None:
    """The directory the package's compiled kernels are cached in, or None when they are not
    cached (``jit_mode()`` is then ``"numba-nocache"`` or ``"python"``)."""
    return _keyed_dir() if JIT_MODE == "numba" else None


if _numba is not None:
    from numba.core.caching import CompileResultCacheImpl, FunctionCache, _CacheLocator

    class SourceKeyedLocator(_CacheLocator):
        """Numba cache locator for the package's functions: the current key's directory
        (:func:`cache_dir`), one subfolder per subpackage; fresh by construction, so the
        source stamp is the key itself."""

        def __init__(self, py_func, py_file):
            self._py_file = py_file  # Numba's warnings about the cache name the file
            self._lineno = py_func.__code__.co_firstlineno
            rel = os.path.relpath(os.path.dirname(os.path.abspath(py_file)), _PKG_DIR)
            self._cache_path = os.path.normpath(os.path.join(_keyed_dir(), rel))

        def get_cache_path(self):
            return self._cache_path

        def get_source_stamp(self):
            return os.path.basename(_keyed_dir())

        def get_disambiguator(self):
            return str(self._lineno)

        @classmethod
        def from_function(cls, py_func, py_file):
            if _keyed_dir() is None or not _in_package(py_file):
                return None
            self = cls(py_func, py_file)
            try:
                self.ensure_cache_path()
            except OSError:
                return None
            return self

    class _SourceKeyedImpl(CompileResultCacheImpl):
        _locator_classes = [SourceKeyedLocator]

    class SourceKeyedCache(FunctionCache):
        """Numba's function cache with :class:`SourceKeyedLocator`; a load or save that fails
        on the file system (a key directory pruned under a running process) compiles instead."""

        _impl_class = _SourceKeyedImpl

        def load_overload(self, sig, target_context):
            try:
                return super().load_overload(sig, target_context)
            except OSError:
                return None

        def save_overload(self, sig, data):
            try:
                super().save_overload(sig, data)
            except OSError:
                pass


def _in_package(py_file: str) -> bool:
    path = os.path.abspath(py_file)
    return os.path.commonpath([path, _PKG_DIR]) == _PKG_DIR


def _nocache(reason: str) -> None:
    global JIT_MODE
    JIT_MODE = "numba-nocache"
    _notice(f"numba cannot cache ({reason}); compiling the kernels on every start")


def jit(fn=None, *, parallel: bool = False):
    """``numba.njit`` cached by :func:`source_key` (Numba's own cache for functions outside the
    package), or without cache if the cache is off or nothing is writable, or plain.

    ``@jit(parallel=True)`` compiles with Numba's ``parallel=True`` (``numba.prange`` loops
    spread over the cores); as plain Python, ``prange`` is ``range``."""
    if fn is None:
        return functools.partial(jit, parallel=parallel)
    if _numba is None or JIT_MODE == "python":
        return fn
    if JIT_MODE == "numba":
        import inspect

        if not _in_package(inspect.getfile(fn)):
            try:
                return _numba.njit(cache=True, parallel=parallel)(fn)
            except RuntimeError:  # no writable locator for that file: uncached, no notice
                return _numba.njit(cache=False, parallel=parallel)(fn)
        if _keyed_dir() is None:
            _nocache("no writable cache directory: " + ", ".join(_roots()))
        else:
            disp = _numba.njit(cache=False, parallel=parallel)(fn)
            try:
                disp._cache = SourceKeyedCache(fn)  # what Dispatcher.enable_caching does
            except RuntimeError as exc:  # no writable locator
                _nocache(str(exc))
            else:
                return disp
    return _numba.njit(cache=False, parallel=parallel)(fn)


#: ``numba.prange`` (a loop ``@jit(parallel=True)`` spreads over the cores), or ``range``
prange = range if _numba is None else _numba.prange


def inline(fn):
    """A kernel helper inlined into its callers (cached with them)."""
    if _numba is None or JIT_MODE == "python":
        return fn
    return _numba.njit(inline="always")(fn)


def overload_by_type(py_func, inline: bool = False):
    """Register the decorated typer as Numba's implementation of ``py_func`` inside compiled
    code (``numba.extending.overload``): the typer gets the arguments' Numba types and returns
    the implementation for them, so one call site serves records of different types (a 3-DOF
    and a 6-DOF plant). ``inline``: the implementation is inlined into its callers (Numba's
    ``inline="always"``), so that a dispatch on a record costs no call of its own (passing a
    record of many arrays through a call counts each of them in and out). Without Numba the
    plain ``py_func`` runs.

    Examples
    --------
    >>> def twice(x):
    ...     return 2 * x
    >>> @overload_by_type(twice)
    ... def _twice(x):
    ...     return lambda x: 2 * x
    >>> twice(3)
    6
    """
    def register(typer):
        if _numba is not None and JIT_MODE != "python":
            from numba.extending import overload

            overload(py_func, inline="always" if inline else "never")(typer)
        return typer

    return register


def record_class(numba_type):
    """The Python class of a Numba ``NamedTuple`` type (None for other types): what an
    :func:`overload_by_type` typer tells records apart by."""
    return getattr(numba_type, "instance_class", None)


def jit_mode() -> str:
    """How the kernels run: ``"numba"`` (cached), ``"numba-nocache"`` or ``"python"``."""
    return JIT_MODE


def engine_name() -> str:
    """``"compiled"`` when the kernels are compiled, else ``"python"``."""
    return "compiled" if JIT_MODE.startswith("numba") else "python"
