"""The kernels index their shared arrays by name, never by position (checked from the source).

A float64 array that more than one function reads (the measurement ``y``, the plant state
``x``, the command ``cmd``, the guidance's ``ref``, the controller state ``cs`` / ``gs``, a
kernel's ``out``, the log ``row``, scratch, the rows of a record's table ...) has a named
layout (:mod:`auvtrack._layout`), and a kernel writes ``y[MEAS.psi]``, not ``y[2]``: the
next plant (6-DOF) and channel (depth) change these layouts, and a literal index would then
read the wrong slot without a word. So in every ``@jit`` / ``inline`` function of
``src/auvtrack`` a subscript may not use an integer literal (``a[3]``, ``a[-1]``, ``a[8:21]``,
``a[i, 0]``), whatever the array: the rule is strict so that a new array is covered from its
first line. The exceptions, each with its reason:

* ``EXEMPT_ARRAYS``: arrays that are not a layout (a list of coefficients, one entry per
  centre or per strip), where a literal means "the first one";
* ``ROW_TABLES``: 2-D tables whose first axis is a row (time, arc length, step), so a literal
  row (``tab[0, PROFILE.s]``: the first row) is allowed there and only the column must be named;
* ``.shape[k]``: an array's dimension, not a slot;
* ``PENDING``: modules whose layouts another change names; the test requires this set to be
  exactly the modules that still have literal indices, so the entry goes when they are named.

Records (the kernels' ``NamedTuple`` parameter sets, scratch and state) are built by keyword
only, so that a field added in the middle cannot shift the others (checked too).
"""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "auvtrack"

EXEMPT_ARRAYS = {
    "_SIN_C": "Horner coefficients of the sine series (waves._sincos_small), not a layout",
    "_COS_C": "Horner coefficients of the cosine series (waves._sincos_small), not a layout",
    "_EXP_C": "Horner coefficients of exp (adaptive.exp_nonpositive), not a layout",
    "beta": "the element's regressor [1, K_1 .. K_N]: the bias's 1 first, then one per centre "
            "(paper eq. 19), of any length",
    "strip_x": "the hull strips' positions, one per strip; strip_x[0] is the first strip",
}
ROW_TABLES = {
    "steps": "CurrentRecord.steps: one row per current step, STEP_ROW columns",
    "schedule": "DepthRecord.schedule: one row per commanded depth, SCHEDULE columns",
    "tab": "a path's (POINT columns) or a timed profile's (PROFILE columns) table, one row "
           "per arc length or time",
}
PENDING = {
    "simulation/faults.py": "the fault rows, the fault state and the measurement faults' "
                            "slots are named by the fault-kinds change",
}


def _is_kernel(fn: ast.FunctionDef, wrapped: set[str]) -> bool:
    if fn.name in wrapped:
        return True
    for d in fn.decorator_list:
        target = d.func if isinstance(d, ast.Call) else d
        name = target.id if isinstance(target, ast.Name) else getattr(target, "attr", None)
        if name in ("jit", "njit", "inline"):
            return True
    return False


def _literal(node) -> bool:
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        return _literal(node.operand)
    return isinstance(node, ast.Constant) and type(node.value) is int


def _bad_index(node) -> bool:
    if isinstance(node, ast.Slice):
        return any(b is not None and _literal(b) for b in (node.lower, node.upper))
    return _literal(node)


def _array_name(node) -> str | None:
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        return node.attr
    return None


def _literal_subscripts(fn: ast.FunctionDef):
    """The subscripts of ``fn`` that index by an integer literal (see the module docstring)."""
    for sub in ast.walk(fn):
        if not isinstance(sub, ast.Subscript):
            continue
        name = _array_name(sub.value)
        if name == "shape" or name in EXEMPT_ARRAYS:
            continue
        parts = list(sub.slice.elts) if isinstance(sub.slice, ast.Tuple) else [sub.slice]
        if name in ROW_TABLES:
            parts = parts[1:]
        if any(_bad_index(p) for p in parts):
            yield sub


def violations(root: Path = SRC) -> dict[str, list[str]]:
    """Literal-index subscripts in the kernels of every module under ``root``, by module
    (``root`` another checkout's ``src/auvtrack`` to check that one)."""
    out = {}
    for path in sorted(root.rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        wrapped = {t.id for node in ast.walk(tree) if isinstance(node, ast.Assign)
                   and isinstance(node.value, ast.Call)
                   and getattr(node.value.func, "id", None) in ("jit", "inline")
                   for t in node.targets if isinstance(t, ast.Name)}
        rel = path.relative_to(root).as_posix()
        hits = [f"{rel}:{sub.lineno} {fn.name}: {ast.unparse(sub)}"
                for fn in ast.walk(tree)
                if isinstance(fn, ast.FunctionDef) and _is_kernel(fn, wrapped)
                for sub in _literal_subscripts(fn)]
        if hits:
            out[rel] = hits
    return out


def positional_records(root: Path = SRC) -> list[str]:
    """Calls of the package's NamedTuple classes with positional arguments."""
    trees = {p: ast.parse(p.read_text(encoding="utf-8")) for p in sorted(root.rglob("*.py"))}
    named = {node.name for tree in trees.values() for node in ast.walk(tree)
             if isinstance(node, ast.ClassDef)
             and any(_array_name(b) == "NamedTuple" for b in node.bases)}
    found = []
    for path, tree in trees.items():
        for node in ast.walk(tree):
            if isinstance(node, ast.Call) and _array_name(node.func) in named and node.args:
                found.append(f"{path.relative_to(root).as_posix()}:{node.lineno} "
                             f"{ast.unparse(node)[:80]}")
    return found


def test_kernels_index_shared_arrays_by_name():
    found = violations()
    bad = {mod: hits for mod, hits in found.items() if mod not in PENDING}
    assert not bad, "literal indices in kernels (use the array's layout):\n" + "\n".join(
        h for hits in bad.values() for h in hits)


def test_pending_modules_are_exactly_the_ones_left():
    assert set(violations()) == set(PENDING), "update PENDING: " + repr(sorted(violations()))


def test_the_check_catches_literal_indices():
    """The rule fails on the forms it forbids and passes the named and exempt ones."""
    src = '''
@jit
def k(y, ref, out, tab, beta, work, sc):
    a = y[2] + ref[-1] + sc.ref[8] + work[8:21][0]
    out[i, 0] = tab[i, 3]
    b = y[MEAS.psi] + tab[0, PROFILE.s] + beta[0] + y.shape[0] + out[i, POINT.north]
'''
    fn = ast.parse(src).body[0]
    flagged = [ast.unparse(sub) for sub in _literal_subscripts(fn)]
    assert sorted(flagged) == sorted(["y[2]", "ref[-1]", "sc.ref[8]", "work[8:21]",
                                      "work[8:21][0]", "out[i, 0]", "tab[i, 3]"])


def test_records_are_built_by_keyword():
    found = positional_records()
    assert not found, "NamedTuple records built positionally:\n" + "\n".join(found)
