"""The import rules of the architecture, checked from the source (every import statement,
function-local ones included): layers import only downward, and no module imports itself back
through a circle.

Layers, bottom to top: vehicles, environment, guidance, learning -> control -> scenarios ->
simulation -> analysis -> campaigns, envs -> cli (which may import anything, lazily).
"""

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "auvtrack"
LAYER = {"vehicles": 0, "environment": 0, "guidance": 0, "learning": 0, "data": 0,
         "control": 1, "scenarios": 2, "simulation": 3, "analysis": 4, "campaigns": 5,
         "envs": 5, "cli": 6}

#: Upward imports still to remove (none: issue 12 removed the last ones). The test requires this
#: set to be exactly the remaining violations.
KNOWN_VIOLATIONS: set[tuple[str, str]] = set()


def _modules() -> dict[str, Path]:
    out = {}
    for path in SRC.rglob("*.py"):
        rel = path.relative_to(SRC.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


MODULES = _modules()


def _imports(name: str, path: Path) -> set[str]:
    """The auvtrack modules ``name`` imports (``from pkg import sub`` counts as ``pkg.sub``
    when ``sub`` is a module, else as ``pkg``)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    is_pkg = path.name == "__init__.py"
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".")
                base = base if is_pkg else base[:-1]
                base = base[: len(base) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            targets = [f"{mod}.{a.name}" if f"{mod}.{a.name}" in MODULES else mod
                       for a in node.names]
        else:
            continue
        for t in targets:
            while t and t not in MODULES:  # auvtrack.x.y.Name -> the module that defines it
                t = t.rpartition(".")[0]
            if t.startswith("auvtrack") and t != name:
                found.add(t)
    return found


GRAPH = {name: _imports(name, path) for name, path in MODULES.items()}


def _layer(name: str):
    parts = name.split(".")
    return LAYER.get(parts[1]) if len(parts) > 1 else None


def test_layers_import_only_downward():
    found = set()
    for mod, targets in GRAPH.items():
        lm = _layer(mod)
        if lm is None or lm == LAYER["cli"]:
            continue
        for t in targets:
            lt = _layer(t)
            if lt is not None and lt > lm:
                found.add((mod, t))
    assert found == KNOWN_VIOLATIONS


def test_no_import_circles():
    # Tarjan's strongly connected components; a package importing its own submodules and a
    # submodule importing a sibling through the package are both edges
    index, low, stack, on, comps = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in GRAPH.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = set()
            while True:
                w = stack.pop()
                on.discard(w)
                comp.add(w)
                if w == v:
                    break
            if len(comp) > 1:
                comps.append(sorted(comp))

    for v in sorted(GRAPH):
        if v not in index:
            visit(v)
    assert comps == []


def test_the_checker_sees_function_local_and_relative_imports():
    # guards against a checker that finds nothing: known imports of each kind are seen
    assert "auvtrack.learning.kernels" in GRAPH["auvtrack.learning.tuning"]  # relative
    assert "auvtrack.campaigns.executors" in GRAPH["auvtrack.campaigns.runner"]  # local
