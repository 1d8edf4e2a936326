"""Handling what a received file or folder holds: names made into one safe path component, text
made safe to print on a terminal, files read only from inside a folder (no symbolic link
followed, only regular files, a size limit) and numbers that are not booleans.

Below every layer: it imports nothing of auvtrack. The rules are stated in ``docs/trust.md``.
"""

from __future__ import annotations

import os
import re
import stat
import types
import typing
from pathlib import Path
from typing import Any

from pydantic import BaseModel, model_validator
from pydantic_core import PydanticCustomError

__all__ = ["FolderError", "NoBoolNumbers", "check_no_link", "inside_status", "is_inside_file",
           "one_line", "open_inside", "printable", "read_inside", "safe_component",
           "walk_inside"]

#: The characters a name keeps in a file or folder name; any run of others becomes one ``_``.
SAFE_CHARS = "A-Za-z0-9._-"
_UNSAFE = re.compile(f"[^{SAFE_CHARS}]+")
MAX_COMPONENT = 120


def safe_component(name: str, fallback: str = "unnamed") -> str:
    """``name`` as one safe file or folder name: ASCII letters, digits, ``.``, ``_`` and ``-``
    kept, any run of other characters (``/``, spaces, control characters, non-ASCII) replaced by
    one ``_``, leading dots and dashes dropped (no ``..``, no hidden file, nothing that reads as
    an option), at most 120 characters; ``fallback`` if nothing is left.

    Examples
    --------
    >>> safe_component("paper-faults"), safe_component("x/../../../escape"), safe_component("..")
    ('paper-faults', 'x_.._.._.._escape', 'unnamed')
    >>> safe_component("my run: 2 m/s", "scenario")
    'my_run_2_m_s'
    """
    out = _UNSAFE.sub("_", str(name)).lstrip(".-")[:MAX_COMPONENT].rstrip(".")
    return out if out.strip("_") else fallback


# C0 and C1 control characters and DEL, and the invisible marks that reorder or hide text
_CONTROL = re.compile("[\x00-\x08\x0b-\x1f\x7f-\x9f\u200b-\u200f\u2028-\u202e\u2066-\u2069"
                      "\ufeff]")


def printable(text: str, keep: str = "\n\t") -> str:
    """``text`` with every terminal control character (C0/C1 controls, DEL, escape sequences'
    ESC, bidirectional and zero-width marks) shown as a ``\\xNN``/``\\uNNNN`` escape, so that a
    name read from a file cannot move the cursor, recolour or retitle the terminal; the
    characters of ``keep`` pass.

    Examples
    --------
    >>> printable("\\x1b[31mred\\x07")
    '\\\\x1b[31mred\\\\x07'
    >>> printable("two\\nlines")
    'two\\nlines'
    """
    def esc(m: re.Match) -> str:
        c = m.group()
        if c in keep:
            return c
        return f"\\x{ord(c):02x}" if ord(c) < 0x100 else f"\\u{ord(c):04x}"

    return _CONTROL.sub(esc, text)


def one_line(text: Any) -> str:
    """``text`` as one printable line: whitespace runs (newlines too) become one space.

    Examples
    --------
    >>> one_line("a\\n  b\\x1b")
    'a b\\\\x1b'
    """
    return printable(" ".join(str(text).split()), keep="")


# ----- reading inside a folder -----------------------------------------------------------------
class FolderError(ValueError):
    """A file of a folder that auvtrack will not read or write (a link, not a regular file, too
    large); the message is one line."""


_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0)
_DIRFD = os.open in os.supports_dir_fd and _NOFOLLOW != 0


def _parts(rel: str | os.PathLike) -> tuple[str, ...]:
    parts = Path(rel).parts
    if not parts or Path(rel).is_absolute() or any(p in ("..", ".") for p in parts):
        raise FolderError(f"{str(rel)!r} is not a path inside the folder")
    return parts


def _kind(mode: int) -> str:
    if stat.S_ISLNK(mode):
        return "a symbolic link"
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISFIFO(mode):
        return "a named pipe"
    if stat.S_ISSOCK(mode):
        return "a socket"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    return "not a regular file"


def inside_status(folder: str | os.PathLike, rel: str | os.PathLike) -> str:
    """``"file"`` if ``folder/rel`` is a regular file reached without following a symbolic link
    below ``folder`` (``folder`` itself may be one: the user named it), ``"missing"`` if nothing
    is there, else what it is (``"a symbolic link"``, ``"a folder"``, ``"a named pipe"``...).

    Examples
    --------
    >>> import tempfile
    >>> d = Path(tempfile.mkdtemp()); _ = (d / "a.txt").write_text("x")
    >>> inside_status(d, "a.txt"), inside_status(d, "b.txt")
    ('file', 'missing')
    """
    path = Path(folder)
    parts = _parts(rel)
    for i, p in enumerate(parts):
        path = path / p
        try:
            st = os.lstat(path)
        except FileNotFoundError:
            return "missing"
        except NotADirectoryError:
            return "missing"
        last = i == len(parts) - 1
        if stat.S_ISLNK(st.st_mode) or (not last and not stat.S_ISDIR(st.st_mode)):
            return _kind(st.st_mode)
        if last:
            return "file" if stat.S_ISREG(st.st_mode) else _kind(st.st_mode)
    return "missing"  # pragma: no cover - parts is never empty


def is_inside_file(folder: str | os.PathLike, rel: str | os.PathLike) -> bool:
    """Whether :func:`inside_status` is ``"file"``."""
    return inside_status(folder, rel) == "file"


def _open_fd(folder, rel, label: str) -> int | None:
    """A read-only descriptor of the regular file ``folder/rel`` reached without following a
    link below ``folder``; ``None`` if there is none; :class:`FolderError` otherwise."""
    parts = _parts(rel)
    status = inside_status(folder, rel)
    if status == "missing":
        return None
    if status != "file":
        raise FolderError(f"{label} is {status}: only regular files inside the folder are read")
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0) | _NOFOLLOW
    dirs: list[int] = []
    fd = -1
    try:
        if _DIRFD:
            dirs.append(os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0)))
            for p in parts[:-1]:
                dirs.append(os.open(p, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0) | _NOFOLLOW,
                                    dir_fd=dirs[-1]))
            fd = os.open(parts[-1], flags, dir_fd=dirs[-1])
        else:  # pragma: no cover - platforms without dir_fd: the lstat walk above stands
            fd = os.open(Path(folder, *parts), flags)
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):  # swapped in since the walk
            raise FolderError(f"{label} is {_kind(st.st_mode)}: only regular files inside the "
                              "folder are read")
        return fd
    except BaseException as exc:
        if fd >= 0:
            os.close(fd)
        if isinstance(exc, FolderError) or not isinstance(exc, OSError):
            raise
        if exc.errno in (getattr(os, "ELOOP", -1), getattr(os, "EMLINK", -1),
                         getattr(os, "ENOTDIR", -1)):
            raise FolderError(f"{label} is a symbolic link: only regular files inside the "
                              "folder are read") from None
        raise FolderError(f"cannot read {label}: {exc.strerror or exc}") from None
    finally:
        for d in reversed(dirs):
            os.close(d)


def open_inside(folder: str | os.PathLike, rel: str | os.PathLike, what: str = ""):
    """:func:`read_inside` as a binary file object to stream (no size limit), or ``None``.

    Examples
    --------
    >>> import tempfile
    >>> d = Path(tempfile.mkdtemp()); _ = (d / "a.csv").write_text("x,y\\n")
    >>> with open_inside(d, "a.csv") as fh:
    ...     fh.read()
    b'x,y\\n'
    """
    fd = _open_fd(folder, rel, what or str(Path(folder) / rel))
    return None if fd is None else os.fdopen(fd, "rb")


def read_inside(folder: str | os.PathLike, rel: str | os.PathLike, limit: int,
                what: str = "") -> bytes | None:
    """The bytes of the regular file ``folder/rel``, ``None`` if there is none.

    No symbolic link below ``folder`` is followed (each folder on the way and the file are
    opened with ``O_NOFOLLOW`` relative to the one before, so a link swapped in meanwhile is not
    followed either), a named pipe or device is not opened for reading (no hang), and a file
    over ``limit`` bytes is refused: :class:`FolderError`, one line.

    Examples
    --------
    >>> import tempfile, os
    >>> d = Path(tempfile.mkdtemp()); _ = (d / "a.txt").write_text("hello")
    >>> read_inside(d, "a.txt", 100)
    b'hello'
    >>> os.symlink("/etc/hostname", d / "leak.txt")
    >>> read_inside(d, "leak.txt", 100)
    Traceback (most recent call last):
    ...
    auvtrack._safe.FolderError: .../leak.txt is a symbolic link: only regular files inside the folder are read
    """
    label = what or str(Path(folder) / rel)
    fd = _open_fd(folder, rel, label)
    if fd is None:
        return None
    with os.fdopen(fd, "rb") as fh:
        size = os.fstat(fh.fileno()).st_size
        if size > limit:
            raise FolderError(f"{label} is {size} bytes, more than the {limit} bytes auvtrack "
                              "reads of such a file")
        data = fh.read(limit + 1)
    if len(data) > limit:
        raise FolderError(f"{label} is more than the {limit} bytes auvtrack reads of such a file")
    return data


def walk_inside(folder: str | os.PathLike, suffix: str) -> tuple[list[str], list[str]]:
    """Relative paths (sorted, ``/``-separated) of the regular files under ``folder`` whose
    name ends in ``suffix``, no symbolic link followed; and those skipped, each with the reason.

    Examples
    --------
    >>> import tempfile, os
    >>> d = Path(tempfile.mkdtemp()); (d / "sub").mkdir(); _ = (d / "sub" / "a.png").write_bytes(b"")
    >>> os.symlink("/etc/hostname", d / "leak.png")
    >>> walk_inside(d, ".png")
    (['sub/a.png'], ['leak.png (a symbolic link)'])
    """
    found, skipped = [], []
    root = Path(folder)
    for dirpath, dirnames, filenames in os.walk(root, followlinks=False):
        rel_dir = Path(dirpath).relative_to(root)
        for d in list(dirnames):  # a linked folder is listed among dirnames: not entered
            if os.path.islink(os.path.join(dirpath, d)):
                dirnames.remove(d)
                if d.endswith(suffix):
                    skipped.append(f"{(rel_dir / d).as_posix()} (a symbolic link)")
        dirnames.sort()
        for f in filenames + [d for d in dirnames if d.endswith(suffix)]:
            if not f.endswith(suffix):
                continue
            rel = (rel_dir / f).as_posix()
            status = inside_status(root, rel)
            (found.append(rel) if status == "file" else skipped.append(f"{rel} ({status})"))
    return sorted(found), sorted(skipped)


def check_no_link(folder: str | os.PathLike, rel: str | os.PathLike, label: str = "") -> None:
    """:class:`FolderError` if ``folder/rel`` or a folder on the way is a symbolic link or
    something other than a folder: a folder about to be written into stays inside ``folder``.

    Examples
    --------
    >>> import tempfile, os
    >>> d = Path(tempfile.mkdtemp()); os.symlink("/tmp", d / "replay-0")
    >>> check_no_link(d, "replay-0")
    Traceback (most recent call last):
    ...
    auvtrack._safe.FolderError: .../replay-0 is a symbolic link: auvtrack writes only into folders inside .../
    """
    path = Path(folder)
    for p in _parts(rel):
        path = path / p
        try:
            st = os.lstat(path)
        except FileNotFoundError:
            return
        if stat.S_ISLNK(st.st_mode) or not stat.S_ISDIR(st.st_mode):
            raise FolderError(f"{label or str(path)} is {_kind(st.st_mode)}: auvtrack writes "
                              f"only into folders inside {str(folder)}/")


# ----- numbers that are not booleans -----------------------------------------------------------
def _admits(annotation: Any, kinds: tuple[type, ...]) -> bool:
    """Whether ``annotation`` (a union, Annotated, Literal...) admits a value of one of
    ``kinds`` at its top level."""
    if annotation is Any or annotation in kinds:
        return True
    origin = typing.get_origin(annotation)
    if origin is typing.Annotated:
        return _admits(typing.get_args(annotation)[0], kinds)
    if origin in (typing.Union, types.UnionType):
        return any(_admits(a, kinds) for a in typing.get_args(annotation))
    if origin is typing.Literal:
        return any(isinstance(a, kinds) for a in typing.get_args(annotation))
    return False


def _arms(annotation: Any) -> list[Any]:
    origin = typing.get_origin(annotation)
    if origin is typing.Annotated:
        return _arms(typing.get_args(annotation)[0])
    if origin in (typing.Union, types.UnionType):
        return [x for a in typing.get_args(annotation) for x in _arms(a)]
    return [annotation]


def bool_where_number(value: Any, annotation: Any, where: str = "") -> str | None:
    """Where in ``value`` a boolean stands for a number of ``annotation`` (``""`` for the value
    itself, ``"[2]"``, ``".speed"``...), or ``None``. Python's ``True == 1`` would make
    ``radius_m = true`` a 1 m radius; a file means a number or a flag, never both.

    Examples
    --------
    >>> bool_where_number(True, float), bool_where_number(True, bool | float)
    ('', None)
    >>> bool_where_number({"a": 1.0, "b": True}, dict[str, float])
    '.b'
    """
    if isinstance(value, bool):
        if _admits(annotation, (bool,)) or not _admits(annotation, (int, float)):
            return None
        return where
    if isinstance(value, dict | list | tuple):
        for arm in _arms(annotation):
            origin, args = typing.get_origin(arm), typing.get_args(arm)
            if isinstance(value, dict) and origin is dict and len(args) == 2:
                for k, v in value.items():
                    bad = bool_where_number(v, args[1], f"{where}.{k}")
                    if bad is not None:
                        return bad
            elif isinstance(value, list | tuple) and origin in (list, tuple) and args:
                for i, v in enumerate(value):
                    item = args[0] if origin is list or args[-1] is Ellipsis else \
                        args[min(i, len(args) - 1)]
                    bad = bool_where_number(v, item, f"{where}[{i}]")
                    if bad is not None:
                        return bad
    return None


#: The pydantic error type of :class:`NoBoolNumbers`: its message starts with the field's name.
BOOL_FOR_NUMBER = "bool_for_number"


class NoBoolNumbers(BaseModel):
    """A pydantic model base whose number fields refuse ``true``/``false`` (pydantic's lax mode
    reads ``True`` as ``1``): one model-level check of the input table for every subclass,
    nested lists and tables included; a field that admits booleans (``bool | float``) keeps
    them. (A model-level check, not a field validator: a field validator on every field would
    also sit on the discriminator of a tagged union, which pydantic forbids.)

    Examples
    --------
    >>> class M(NoBoolNumbers):
    ...     radius_m: float = 1.0
    >>> from pydantic import ValidationError
    >>> try:
    ...     M.model_validate({"radius_m": True})
    ... except ValidationError as exc:
    ...     print(exc.errors()[0]["msg"])
    radius_m=True: expected a number, got a boolean (true/false)
    """

    @model_validator(mode="before")
    @classmethod
    def _no_bool_for_numbers(cls, data: Any) -> Any:
        if not isinstance(data, dict):
            return data
        for name, value in data.items():
            if not isinstance(value, bool | dict | list | tuple):
                continue  # the common case: a number or a string
            field = cls.model_fields.get(name) if isinstance(name, str) else None
            if field is None:
                continue
            bad = bool_where_number(value, field.annotation)
            if bad is not None:
                shown = value if not bad else _at(value, bad)
                # its own error type: the file's error formatter puts the section in front
                raise PydanticCustomError(BOOL_FOR_NUMBER, "{where}={value}: expected a number, "
                                          "got a boolean (true/false)",
                                          {"where": f"{name}{bad}", "value": repr(shown)})
        return data


def _at(value: Any, where: str) -> Any:
    for part in re.findall(r"\.([^.\[]+)|\[(\d+)\]", where):
        value = value[part[0]] if part[0] else value[int(part[1])]
    return value
