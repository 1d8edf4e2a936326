"""The compiled cache cannot go stale: it is keyed by the package's sources, so an edit of one
module's kernel reaches the compiled loop of another module in the next process (Numba's own
cache keys a function by its defining file only); an unchanged package loads every kernel
from the cache; the cache can be switched off; pruning old keys is safe when processes race."""

import ast
import json
import os
import shutil
import subprocess
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pytest

import auvtrack
from auvtrack import _jit

PKG = Path(auvtrack.__file__).parent

needs_numba = pytest.mark.skipif(_jit.jit_mode() == "python", reason="kernels run uncompiled")

# Both scripts print meas_x_n - x_n (the measured minus the true north position: 0, the sensors
# being noiseless and unbiased), the true x_n, and the auvtrack kernels' cache hits and misses.
STATS = """
hits = misses = 0
seen = set()
for name, mod in list(sys.modules.items()):
    if name.split(".")[0] == "auvtrack":
        for v in list(vars(mod).values()):
            if hasattr(v, "py_func") and hasattr(v, "stats") and id(v) not in seen:
                seen.add(id(v))
                hits += sum(v.stats.cache_hits.values())
                misses += sum(v.stats.cache_misses.values())
print(json.dumps({"file": auvtrack.__file__, "engine": engine, "hits": hits, "misses": misses,
                  "x_n": [float(v) for v in x_n], "offset": [float(v) for v in offset]}))
"""

# One compiled sensing step (``simulation.loop.sense``, which calls the sensor kernel of
# ``simulation/sensors.py``): compiles in seconds.
SENSE = """
import json, sys
import numpy as np
import auvtrack
from auvtrack.environment.current import CurrentParams, realise_current
from auvtrack.simulation.loop import sense
c = realise_current(CurrentParams(0.0, 0.0), duration_s=1.0, dt_s=1.0).record
x, y, z = np.array([3.0, 4.0, 0.0, 1.4, 0.0, 0.0, 0.0, 0.0]), np.empty(10), np.zeros(10)
sense(0.0, x, c, z, z, False, z, np.zeros((0, 5)), np.zeros((5, 10)), np.zeros(1), 0,
      np.empty(2), y)
engine, x_n, offset = "compiled", [x[0]], [y[0] - x[0]]
""" + STATS

# A short closed-loop run on the compiled loop (``simulation.loop.closed_loop``): compiling it
# takes about a minute of CPU, twice here.
LOOP = """
import json, sys
import auvtrack
from auvtrack.scenarios.config import load_scenario
from auvtrack.simulation import scenario as S
from auvtrack.simulation.loop import simulate
sc = load_scenario("paper")
st = S.rngs(1)
plant = S.make_plant(sc, st["current"], st["waves"], 1.0)
res = simulate(plant, S.make_controller(sc, "pid"), S.initial_state(sc), 1.0)
engine, x_n, offset = res.engine, res["x_n"], res["meas_x_n"] - res["x_n"]
""" + STATS


def _env(**extra):
    env = {k: v for k, v in os.environ.items()
           if k not in ("NUMBA_CACHE_DIR", "AUVTRACK_NUMBA_CACHE", "PYTHONPATH")}
    env.update(extra)
    return env


def _run(root: Path, script: str) -> dict:
    proc = subprocess.run([sys.executable, "-c", script], env=_env(PYTHONPATH=str(root)),
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert Path(out["file"]).parent == root / "auvtrack"
    return out


def _edit_measurement(path: Path) -> None:
    """Append ``y[0] += 1000.0`` (a 1 km offset on the measured north position) to the body of
    the sensor kernel ``measure_kernel``, which the compiled loop calls from another module."""
    src = path.read_text(encoding="utf-8")
    fn = next((n for n in ast.walk(ast.parse(src))
               if isinstance(n, ast.FunctionDef) and n.name == "measure_kernel"), None)
    assert fn is not None and fn.args.args[-1].arg == "y", \
        "simulation/sensors.py has no measure_kernel(..., y): update this test's edit"
    indent = " " * fn.body[-1].col_offset
    lines = src.splitlines(keepends=True)
    lines.insert(fn.end_lineno, f"{indent}y[0] += 1000.0  # the test's edit\n")
    path.write_text("".join(lines), encoding="utf-8")


def _an_edit_reaches_the_compiled_caller(tmp_path: Path, script: str) -> None:
    root = tmp_path / "src"
    shutil.copytree(PKG, root / "auvtrack", ignore=shutil.ignore_patterns("__pycache__"))
    # seed the copy with this process's compiled kernels (same sources, so the same key): the
    # first run then loads them in a copy of the package elsewhere, and only the edit compiles
    here = getattr(_jit, "cache_dir", lambda: None)()
    if here is not None and os.path.isdir(here):
        shutil.copytree(here, root / "auvtrack" / "__pycache__" / "numba" / Path(here).name)

    before = _run(root, script)
    assert before["engine"] == "compiled"
    assert before["offset"] == [0.0] * len(before["offset"])  # noiseless: measured = true

    _edit_measurement(root / "auvtrack" / "simulation" / "sensors.py")
    after = _run(root, script)
    # the compiled caller (simulation/loop.py, unchanged) measures with the edited kernel
    np.testing.assert_allclose(after["offset"], 1000.0, rtol=0, atol=1e-9)
    assert after["misses"] > 0
    assert after["x_n"][0] == before["x_n"][0]  # same start (then a controller told 1 km off)

    again = _run(root, script)  # a new process on unchanged sources (a campaign worker)
    assert again["misses"] == 0 and again["hits"] > 0  # every kernel loaded from the cache
    assert again["x_n"] == after["x_n"] and again["offset"] == after["offset"]
    keys = os.listdir(root / "auvtrack" / "__pycache__" / "numba")
    assert len(keys) == 2 and _jit.source_key(str(root / "auvtrack")) in keys


@needs_numba
def test_an_edit_of_the_sensor_kernel_reaches_the_compiled_sensing_step(tmp_path):
    _an_edit_reaches_the_compiled_caller(tmp_path, SENSE)


@pytest.mark.slow
@needs_numba
def test_an_edit_of_the_sensor_kernel_reaches_the_compiled_loop(tmp_path):
    _an_edit_reaches_the_compiled_caller(tmp_path, LOOP)


@needs_numba
def test_the_switch_turns_the_cache_off():
    code = ("from auvtrack import _jit; import auvtrack.simulation.loop; "
            "print(_jit.jit_mode(), _jit.cache_dir())")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=_env(AUVTRACK_NUMBA_CACHE="0", PYTHONPATH=str(PKG.parent)),
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["numba-nocache", "None"]
    assert proc.stderr.strip().splitlines() == [
        "auvtrack: AUVTRACK_NUMBA_CACHE=0; compiling the kernels on every start"]


@needs_numba
def test_no_writable_directory_compiles_without_cache_and_says_so(tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    code = ("from auvtrack import _jit\n"
            f"_jit._roots = lambda: [{str(blocker / 'x')!r}]\n"
            "import auvtrack.simulation.loop as L\n"
            "print(_jit.jit_mode(), _jit.cache_dir(), type(L.closed_loop._cache).__name__)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=_env(PYTHONPATH=str(PKG.parent)), timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["numba-nocache", "None", "NullCache"]
    (line,) = proc.stderr.strip().splitlines()
    assert line.startswith("auvtrack: numba cannot cache (no writable cache directory: ")


def test_the_key_follows_every_source_file_and_nothing_else(tmp_path):
    pkg = tmp_path / "auvtrack"
    shutil.copytree(PKG, pkg, ignore=shutil.ignore_patterns("__pycache__"))
    key = _jit.source_key(str(pkg))
    assert key == _jit.source_key(str(PKG))  # a copy elsewhere: the same key
    (pkg / "__pycache__").mkdir()
    (pkg / "__pycache__" / "junk.py").write_text("x = 1")
    (pkg / "scenarios" / "notes.txt").write_text("data, not a kernel")
    assert _jit.source_key(str(pkg)) == key
    faults = pkg / "simulation" / "faults.py"
    faults.write_text(faults.read_text(encoding="utf-8") + "\n# one more line\n",
                      encoding="utf-8")
    assert _jit.source_key(str(pkg)) != key


def _prune(root):
    return _jit.prune(root, f"{0:016x}", keep=3)


def test_pruning_keeps_the_current_and_newest_keys_when_processes_race(tmp_path):
    names = [f"{n:016x}" for n in range(12)]
    for i, name in enumerate(names):
        (tmp_path / name / "simulation").mkdir(parents=True)
        (tmp_path / name / "simulation" / "loop.nbi").write_bytes(b"x" * 1000)
        os.utime(tmp_path / name, (1000 + i, 1000 + i))
    (tmp_path / f"{99:016x}.stale-1-ab").mkdir()  # a tombstone a killed process left
    (tmp_path / "README").write_text("not a key")
    with ProcessPoolExecutor(4) as pool:
        removed = [r for rs in pool.map(_prune, [str(tmp_path)] * 8) for r in rs]
    # names[0] is the current key (oldest, still kept), then the two most recently used
    assert sorted(os.listdir(tmp_path)) == [names[0], names[10], names[11], "README"]
    assert sorted(removed) == names[1:10]  # each removed exactly once
