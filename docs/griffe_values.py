"""A griffe extension for the API page: the defaults of ``Remus100Params`` and ``SixDofParams``
as values.

The dataclass reads its defaults from the shipped vehicle file (``_D["weight_n"]``, ...), which
static analysis would print as that expression; this extension writes the value read from
``src/auvtrack/vehicles/remus100.toml`` (``remus100-6dof.toml``) instead (the tree being
documented, not an installed copy).
"""

from __future__ import annotations

import ast
import re
import sys
from pathlib import Path

import griffe

_SRC = Path(__file__).resolve().parents[1] / "src"
#: each documented class whose defaults are a vehicle file's: its module and that file's name
_CLASSES = {"auvtrack.vehicles.remus100.Remus100Params": ("remus100", "remus100.toml"),
            "auvtrack.vehicles.sixdof.SixDofParams": ("sixdof", "remus100-6dof.toml")}


class VehicleDefaults(griffe.Extension):
    """Replace each ``_D[key]`` default of the vehicle classes by its value."""

    def on_class_members(self, *, cls, **kwargs) -> None:  # noqa: D102
        if cls.path not in _CLASSES:
            return
        if str(_SRC) not in sys.path:
            sys.path.insert(0, str(_SRC))
        import importlib

        module, fname = _CLASSES[cls.path]
        # the shipped file's fields, as the dataclass reads them
        values = importlib.import_module(f"auvtrack.vehicles.{module}")._D
        for member in cls.members.values():
            text = str(getattr(member, "value", "") or "")
            found = re.search(r"_D\[(['\"]\w+['\"])\]", text)  # _D["x"] or field(default=_D["x"])
            if not found:
                continue
            key = ast.literal_eval(found.group(1))
            v = values[key]
            member.value = repr(v) if isinstance(v, (int, float, str)) else \
                f"<{key} of {fname}>"
