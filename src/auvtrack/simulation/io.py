"""Atomic file writes: a crash mid-write never leaves a half-written output file."""

from __future__ import annotations

import json
import os
import tempfile
import threading
from pathlib import Path
from typing import Any

_UMASK_LOCK = threading.Lock()


def default_file_mode() -> int:
    """The mode ``open()`` gives a new file under the current umask (0o666 & ~umask).

    ``tempfile.mkstemp`` creates files 0600 whatever the umask; the atomic writers give the
    temporary file this mode before it replaces the target, so outputs are as readable as any
    file the user writes (0644 under umask 022).

    Examples
    --------
    >>> 0 <= default_file_mode() <= 0o666
    True
    """
    with _UMASK_LOCK:  # the umask can only be read by setting it
        mask = os.umask(0o022)
        os.umask(mask)
    return 0o666 & ~mask


def mkstemp_for(path: Path, prefix: str | None = None) -> tuple[int, str]:
    """``tempfile.mkstemp`` next to ``path`` with the umask's file mode (see
    :func:`default_file_mode`); returns ``(fd, temporary path)``.

    Examples
    --------
    >>> import os, tempfile
    >>> from pathlib import Path
    >>> fd, tmp = mkstemp_for(Path(tempfile.mkdtemp()) / "x.txt")
    >>> os.close(fd); os.stat(tmp).st_mode & 0o777 == default_file_mode()
    True
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=prefix if prefix is not None
                               else "." + path.name, suffix=".tmp")
    try:
        os.fchmod(fd, default_file_mode())
    except BaseException:
        os.close(fd)
        Path(tmp).unlink(missing_ok=True)
        raise
    return fd, tmp


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = mkstemp_for(path)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    return atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_json(path: str | os.PathLike, obj: Any) -> Path:
    import numpy as np

    def default(o: Any) -> Any:
        if isinstance(o, np.generic):
            return o.item()
        if isinstance(o, np.ndarray):
            return o.tolist()
        if isinstance(o, Path):
            return str(o)
        raise TypeError(f"not JSON serialisable: {type(o).__name__}")

    return atomic_write_text(path, json.dumps(obj, indent=2, default=default, allow_nan=True) + "\n")
