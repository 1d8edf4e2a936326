"""Your own controller: load a controller class named ``"package.module:ClassName"`` or
``"path/to/file.py:ClassName"``.

A file is loaded by its path (``importlib.util.spec_from_file_location``), so the class is
available in any process that can read the file (local worker processes, Dask workers); the
module is imported once per process and path. What the class receives and must return is
documented in :mod:`auvtrack.simulation.user_controller` (``ControllerParts``).
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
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


def split_spec(name: str) -> tuple[str, str, bool]:
    """(module or file, class name, is_file) of a user controller spec; ValueError if malformed.

    Examples
    --------
    >>> split_spec("examples/sliding_mode_heading.py:SlidingModeHeading")
    ('examples/sliding_mode_heading.py', 'SlidingModeHeading', True)
    """
    target, _, cls = name.rpartition(":")
    if not target or not cls.isidentifier():
        raise ValueError(f"controller {name!r}: expected 'package.module:ClassName' or "
                         "'path/to/file.py:ClassName'")
    is_file = target.endswith(".py")
    if not is_file and not all(p.isidentifier() for p in target.split(".")):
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
    """Cheap checks of a user spec (well formed; the file exists): ValueError otherwise.

    Examples
    --------
    >>> check_user_spec("/no/such/file.py:C")
    Traceback (most recent call last):
    ...
    ValueError: controller '/no/such/file.py:C': no file '/no/such/file.py'
    """
    target, _, is_file = split_spec(name)
    if is_file and not Path(target).is_file():
        raise ValueError(f"controller {name!r}: no file {target!r}")


def load_controller_class(name: str) -> type:
    """The class a user controller spec names, imported (a file by its path).

    Examples
    --------
    >>> load_controller_class("auvtrack.simulation.loop:OpenLoop").__name__
    'OpenLoop'
    """
    target, cls_name, is_file = split_spec(name)
    if is_file:
        path = Path(target).resolve()
        if not path.is_file():
            raise ValueError(f"controller {name!r}: no file {str(path)!r}")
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
