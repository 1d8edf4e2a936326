"""Reading a TOML file by shipped name or by path, with one-line errors (scenarios, campaigns,
vehicles). Below every layer: it imports nothing of auvtrack."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

#: The largest TOML file read (scenario, campaign, vehicle) [bytes]: the shipped ones are a few
#: kB; a larger file is refused before it is parsed (parsing and validating a 50 MB table of
#: unknown keys would take minutes and gigabytes).
MAX_TOML_BYTES = 1024 * 1024


def read_named_toml(name_or_path: str, root, names: list[str], kind: str,
                    error: type[ValueError]) -> tuple[dict[str, Any], str, Path | None]:
    """A TOML table by shipped name (a file ``NAME.toml`` under the resource folder ``root``) or
    by path, with one-line errors of type ``error``; returns (table, label, path or None).

    Examples
    --------
    >>> from importlib import resources
    >>> data, label, path = read_named_toml("paper", resources.files("auvtrack.scenarios"),
    ...                                     ["paper"], "scenario", ValueError)
    >>> label, data["name"], path
    ('paper', 'paper', None)
    """
    path = None
    if name_or_path in names:
        text = root.joinpath(name_or_path + ".toml").read_text(encoding="utf-8")
        label = name_or_path
    else:
        path = Path(name_or_path)
        if not path.is_file():
            raise error(f"{kind} {name_or_path!r} is neither a shipped {kind} "
                        f"({', '.join(names)}) nor a file")
        try:
            with open(path, "rb") as fh:
                raw = fh.read(MAX_TOML_BYTES + 1)
            if len(raw) > MAX_TOML_BYTES:
                raise error(f"{kind} file {str(path)!r} is larger than {MAX_TOML_BYTES} bytes "
                            f"(1 MiB): not a {kind} file")
            text = raw.decode("utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise error(f"cannot read {kind} file {str(path)!r}: {exc}") from None
        label = str(path)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{kind} {label!r} is not valid TOML: {exc}") from None
    except RecursionError:  # tomllib recurses on deeply nested arrays/tables
        raise error(f"{kind} {label!r} is nested too deeply to be a {kind}") from None
    return data, label, path


def dumps_toml(doc: dict[str, Any]) -> str:
    """``doc`` as TOML text, its None values left out (TOML has no null: a key left out reads
    back as its default).

    Examples
    --------
    >>> print(dumps_toml({"seed": 1, "vehicle": {"file": None, "note": ""}}), end="")
    seed = 1
    <BLANKLINE>
    [vehicle]
    note = ""
    """
    import tomli_w

    def clean(o):
        if isinstance(o, dict):
            return {k: clean(v) for k, v in o.items() if v is not None}
        if isinstance(o, list):
            return [clean(v) for v in o if v is not None]
        return o

    return tomli_w.dumps(clean(doc))
