"""Your own controller: load a controller class named ``"package.module:ClassName"`` or
``"path/to/file.py:ClassName"``.

A file is loaded by its path (``importlib.util.spec_from_file_location``), so the class is
available in any process that can read the file (local worker processes, Dask workers); the
module is imported once per process and path. What the class receives and must return is
documented in :mod:`auvtrack.simulation.user_controller` (``ControllerParts``).

A name is checked before anything is imported (:func:`check_user_spec`): a file must be a
regular ``.py`` file; a module name must be dotted Python identifiers, none a dunder name
(``__main__``), its top-level package neither part of the standard library nor a built-in
module, installed (found without importing it) and not found in the working directory. Those
are never controllers, and importing them can do things (``antigravity`` opens a browser, a
``__main__`` module runs a program, a stray ``x.py`` in the current folder is whatever someone
left there). Which files may name code and when it runs: ``docs/trust.md``.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import keyword
import os
import stat
import sys
from pathlib import Path

_LOADED: dict[tuple[str, float], object] = {}


def is_user_spec(name: str) -> bool:
    """Whether ``name`` names a user controller (``module:Class`` or ``file.py:Class``).

    Examples
    --------
    >>> is_user_spec("my_pkg.ctrl:Sliding"), is_user_spec("di-pd")
    (True, False)
    """
    return isinstance(name, str) and ":" in name


class PluginError(RuntimeError):
    """A user controller's code failed while flying (it raised, returned something malformed or
    ran out of its wall-clock budget); the message is one line naming the controller and the
    simulated time. The loop ends the run there (status ``"failed"``), keeping the samples
    before it."""

    def __init__(self, message: str, t: float | None = None):
        super().__init__(message)
        self.t = t


MAX_SPEC_LENGTH = 4096


def split_spec(name: str) -> tuple[str, str, bool]:
    """(module or file, class name, is_file) of a user controller spec; ValueError if malformed.

    Examples
    --------
    >>> split_spec("examples/sliding_mode_heading.py:SlidingModeHeading")
    ('examples/sliding_mode_heading.py', 'SlidingModeHeading', True)
    """
    target, _, cls = name.rpartition(":")
    if len(name) > MAX_SPEC_LENGTH:
        raise ValueError(f"controller {name[:60]!r}...: longer than {MAX_SPEC_LENGTH} characters")
    if not target or not cls.isidentifier() or keyword.iskeyword(cls) or "\0" in name:
        raise ValueError(f"controller {name!r}: expected 'package.module:ClassName' or "
                         "'path/to/file.py:ClassName'")
    is_file = target.endswith(".py")
    if not is_file and not all(p.isidentifier() and not keyword.iskeyword(p)
                               for p in target.split(".")):
        raise ValueError(f"controller {name!r}: {target!r} is neither a module path "
                         "(package.module) nor a .py file")
    return target, cls, is_file


def resolve_controller_spec(name: str, base: Path | str) -> str:
    """A ``file.py:Class`` spec with a relative file made absolute against ``base``; any other
    name unchanged.

    Examples
    --------
    >>> resolve_controller_spec("ctl.py:C", "/tmp/x")
    '/tmp/x/ctl.py:C'
    >>> resolve_controller_spec("di-pd", "/tmp/x")
    'di-pd'
    """
    if not is_user_spec(name):
        return name
    try:
        target, cls, is_file = split_spec(name)
    except ValueError:
        return name  # reported with the key by the scenario's validation
    if not is_file:
        return name
    return f"{(Path(base) / target).resolve()}:{cls}"


def check_user_spec(name: str) -> None:
    """The checks of a user spec made before anything is imported (see the module docstring):
    ValueError, one line, otherwise.

    Examples
    --------
    >>> check_user_spec("/no/such/file.py:C")
    Traceback (most recent call last):
    ...
    ValueError: controller '/no/such/file.py:C': no file '/no/such/file.py'
    >>> check_user_spec("antigravity:C")
    Traceback (most recent call last):
    ...
    ValueError: controller 'antigravity:C': 'antigravity' is a module of Python's standard ...
    """
    target, _, is_file = split_spec(name)
    if is_file:
        try:
            st = os.stat(target)
        except (OSError, ValueError):
            raise ValueError(f"controller {name!r}: no file {target!r}") from None
        if not stat.S_ISREG(st.st_mode):
            raise ValueError(f"controller {name!r}: {target!r} is not a regular file")
        return
    _module_location(name, target)


def _module_location(name: str, target: str) -> str:
    """Where the top-level package of module ``target`` is, found without importing it."""
    parts = target.split(".")
    top = parts[0]
    if any(p.startswith("__") for p in parts):
        raise ValueError(f"controller {name!r}: {target!r} names a dunder module; a controller "
                         "lives in an ordinary module")
    if top in sys.stdlib_module_names or top in sys.builtin_module_names:
        raise ValueError(f"controller {name!r}: {top!r} is a module of Python's standard "
                         "library, not a controller")
    mod = sys.modules.get(top)
    try:
        spec = getattr(mod, "__spec__", None) if mod is not None else \
            importlib.util.find_spec(top)  # a top-level name: found, not imported
    except (ImportError, ValueError) as exc:
        raise ValueError(f"controller {name!r}: cannot find module {top!r}: {exc}") from None
    if spec is None:
        raise ValueError(f"controller {name!r}: no module {top!r} is installed (name a file "
                         "instead: 'path/to/file.py:ClassName')")
    if spec.submodule_search_locations:
        where = Path(list(spec.submodule_search_locations)[0])
    elif spec.origin and spec.origin not in ("built-in", "frozen"):
        where = Path(spec.origin)
    else:
        return str(spec.origin)
    try:
        in_cwd = where.parent.resolve() == Path.cwd().resolve()
    except OSError:  # the working directory is gone: nothing can come from it
        in_cwd = False
    if in_cwd:
        raise ValueError(f"controller {name!r}: module {top!r} would be imported from the "
                         f"working directory ({str(where)!r}); auvtrack never imports a module "
                         f"from there: name the file ('{where.name}:...') or install it")
    return str(where)


def describe_code(name: str) -> str:
    """What flying user controller ``name`` runs, in words, for messages (nothing imported).

    Examples
    --------
    >>> describe_code("/home/me/smc.py:Sliding")
    "the Python file '/home/me/smc.py'"
    """
    target, _, is_file = split_spec(name)
    if is_file:
        return f"the Python file {target!r}"
    try:
        where = _module_location(name, target)
    except ValueError:
        where = "?"
    return f"the module {target!r} (from {where!r})"


def load_controller_class(name: str) -> type:
    """The class a user controller spec names, imported (a file by its path).

    Examples
    --------
    >>> load_controller_class("auvtrack.simulation.loop:OpenLoop").__name__
    'OpenLoop'
    """
    target, cls_name, is_file = split_spec(name)
    check_user_spec(name)  # again here, right before the import
    if is_file:
        path = Path(target).resolve()
        key = (str(path), path.stat().st_mtime)
        module = _LOADED.get(key)
        if module is None:
            digest = hashlib.sha1(str(path).encode()).hexdigest()[:12]
            mod_name = f"auvtrack_user_{path.stem}_{digest}"
            spec = importlib.util.spec_from_file_location(mod_name, path)
            if spec is None or spec.loader is None:
                raise ValueError(f"controller {name!r}: cannot load {str(path)!r} as Python")
            module = importlib.util.module_from_spec(spec)
            sys.modules[mod_name] = module  # dataclasses and pickling look modules up here
            try:
                spec.loader.exec_module(module)
            except Exception as exc:
                del sys.modules[mod_name]
                raise ValueError(f"controller {name!r}: importing {path.name} failed: "
                                 f"{type(exc).__name__}: {exc}") from None
            _LOADED[key] = module
    else:
        try:
            module = importlib.import_module(target)
        except ImportError as exc:
            raise ValueError(f"controller {name!r}: cannot import {target!r}: {exc}") from None
    cls = getattr(module, cls_name, None)
    if not isinstance(cls, type):
        raise ValueError(f"controller {name!r}: {target} has no class {cls_name!r}")
    return cls
