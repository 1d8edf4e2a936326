"""Writing a run's outputs: metrics.json, time series, the fitted LSSVM, figures, summary."""

from __future__ import annotations

import io
import json
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from auvtrack.analysis.formatting import controller_label, fmt, is_reference
from auvtrack.analysis.metrics import headline, metrics_in, mode_of
from auvtrack.simulation.io import atomic_write_bytes, atomic_write_json, atomic_write_text

#: Rows of the comparison table of a tracking run: (metrics key, label), the registry's
#: ``table`` view (:func:`table_keys` gives those of either mode).
SUMMARY_KEYS = tuple((m.name, m.axis_label) for m in metrics_in("table"))


def table_keys(mode: str = "tracking") -> tuple[tuple[str, str], ...]:
    """Rows of the comparison table of runs of ``mode``: (metrics key, label with unit).

    Examples
    --------
    >>> table_keys("following")[0]
    ('rms_cross_track_error_cruise_m', 'cruise RMS cross-track error [m]')
    """
    return tuple((m.name, m.axis_label) for m in metrics_in("table", mode))


def save_lssvm(path: Path, outcome) -> Path:
    """The fitted LSSVM elements (centres, scaling, offline and final weights) as .npz."""
    arrays: dict[str, Any] = {}
    meta = {}
    final = {}
    for name, res in outcome.results.items():
        final[name] = res
    for ch, rep in outcome.training.items():
        model = outcome.models[ch]
        arrays[f"{ch}_centres_scaled"] = np.asarray(model.support_vectors_)
        arrays[f"{ch}_weights_offline"] = np.asarray(model.weights_)
        arrays[f"{ch}_feature_mean"] = rep.X_train.mean(axis=0)
        meta[ch] = rep.summary()
    buf = io.BytesIO()
    np.savez(buf, meta=np.array(json.dumps(meta)), **arrays)
    return atomic_write_bytes(path, buf.getvalue())


def vehicle_overrides(scenario) -> dict[str, dict[str, Any]]:
    """The scenario's ``[vehicle]`` values that replace the vehicle's own (its file's, or the
    shipped vehicle's): ``{key: {"scenario": value flown, "file": the vehicle's value}}``.

    Examples
    --------
    >>> from auvtrack.scenarios.config import load_scenario
    >>> vehicle_overrides(load_scenario("paper"))["fin_lift_scale"]
    {'scenario': 2.0, 'file': 1.0}
    >>> vehicle_overrides(load_scenario("lawnmower"))
    {}
    """
    from auvtrack.scenarios.config import file_vehicle
    from auvtrack.vehicles.vehicle_file import OVERRIDE_KEYS

    v = scenario.vehicle
    base = file_vehicle(v.name, v.file)
    out = {}
    for k in OVERRIDE_KEYS:
        mine, theirs = getattr(v, k), getattr(base, k)
        if mine is not None and float(mine) != float(theirs):
            out[k] = {"scenario": mine, "file": theirs}
    return out


def override_lines(scenario) -> list[str]:
    """One line per :func:`vehicle_overrides` entry, for the console.

    Examples
    --------
    >>> from auvtrack.scenarios.config import load_scenario
    >>> override_lines(load_scenario("paper"))[0]
    'vehicle.fin_lift_scale 2 from the scenario replaces 1 from remus100'
    """
    v = scenario.vehicle
    source = Path(v.file).name if v.file is not None else (v.name or "remus100")
    return [f"vehicle.{k} {o['scenario']:g} from the scenario replaces {o['file']:g} from "
            f"{source}" for k, o in vehicle_overrides(scenario).items()]


def vehicle_record(scenario, overrides: bool = False) -> dict[str, Any]:
    """The flown vehicle's name, file and provenance, for every metrics.json, and
    with ``overrides`` the scenario's values that replace the vehicle's own
    (:func:`vehicle_overrides`; metrics.json has them, a campaign's campaign.json does not: it
    must read back as it was written to resume).

    Examples
    --------
    >>> from auvtrack.scenarios.config import load_scenario
    >>> rec = vehicle_record(load_scenario("paper"), overrides=True)
    >>> rec["provenance"]["source"][:11], sorted(rec["overrides"])
    ('T. Prestero', ['fin_lift_scale', 'rudder_limit_deg'])
    """
    from auvtrack.simulation.scenario import vehicle_of

    p = vehicle_of(scenario)
    rec = {"name": p.name, "file": scenario.vehicle.file, "provenance": dict(p.provenance)}
    if overrides:
        rec["overrides"] = vehicle_overrides(scenario)
    return rec


def file_label(name: str) -> str:
    """A controller name usable in a file name (a user controller's spec holds '/' and ':'):
    its last path part made one safe component (:func:`auvtrack._safe.safe_component`).

    Examples
    --------
    >>> file_label("/home/me/smc.py:Sliding")
    'smc.py_Sliding'
    """
    from auvtrack._safe import safe_component

    return safe_component(name.rsplit("/", 1)[-1], "controller")


def file_labels(names) -> dict[str, str]:
    """:func:`file_label` of each name, made distinct: names that would share a label (two
    ``smc.py:Sliding`` in different folders) each get the first 8 hex digits of the SHA-1 of
    the whole name appended.

    Examples
    --------
    >>> file_labels(["di-pd", "/a/smc.py:S", "/b/smc.py:S"])
    {'di-pd': 'di-pd', '/a/smc.py:S': 'smc.py_S_70d217d8', '/b/smc.py:S': 'smc.py_S_73b91cd7'}
    """
    import hashlib
    from collections import Counter

    labels = {n: file_label(n) for n in names}
    count = Counter(labels.values())
    return {n: lab if count[lab] == 1 else
            f"{lab}_{hashlib.sha1(n.encode('utf-8', 'surrogatepass')).hexdigest()[:8]}"
            for n, lab in labels.items()}


@contextmanager
def literal_figure_text():
    """Figures drawn inside take every text literally: a ``$`` in a scenario, campaign or
    controller name is a dollar sign, not matplotlib mathtext that fails to parse (auvtrack's
    own labels use none).

    Examples
    --------
    >>> with literal_figure_text():
    ...     pass
    """
    import matplotlib

    with matplotlib.rc_context({"text.parse_math": False}):
        yield


def write_scenario_toml(path: Path, scenario) -> Path:
    """The scenario as a TOML file that ``auvtrack run`` loads back.

    Examples
    --------
    >>> import tempfile
    >>> from auvtrack.scenarios.config import load_scenario
    >>> sc = load_scenario("paper")
    >>> p = write_scenario_toml(Path(tempfile.mkdtemp()) / "scenario.toml", sc)
    >>> load_scenario(str(p)) == sc
    True
    """
    from auvtrack.analysis.html_report import _toml

    return atomic_write_text(path, "# written by auvtrack; run it with: auvtrack run THIS_FILE\n"
                             + _toml(scenario.model_dump(mode="json")))


def write_run(outcome, out: Path, figures: bool = True) -> list[Path]:
    """Write a run's or a comparison's outputs into ``out``; returns the files written.

    A controller's time series goes to ``timeseries_LABEL.csv`` (:func:`file_labels`: distinct
    for distinct controllers); the subfolder of the adaptive run's figures must not be a link
    out of ``out``; figure text is literal (:func:`literal_figure_text`)."""
    if figures:
        with literal_figure_text():
            return _write_run(outcome, out, figures)
    return _write_run(outcome, out, figures)


def _write_run(outcome, out: Path, figures: bool) -> list[Path]:
    from auvtrack._safe import check_no_link
    from auvtrack.simulation.scenario import trajectory_of

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    traj = trajectory_of(outcome.scenario)
    following = outcome.scenario.controller.guidance.mode != "tracking"
    written.append(write_scenario_toml(out / "scenario.toml", outcome.scenario))
    if len(outcome.results) == 1:
        (name, res), = outcome.results.items()
        m = dict(outcome.metrics[name])
        m["vehicle_note"] = outcome.scenario.vehicle.note
        m["vehicle"] = vehicle_record(outcome.scenario, overrides=True)
        written.append(atomic_write_json(out / "metrics.json", m))
        written.append(res.write_csv(out / "timeseries.csv"))
        written.append(res.save(out / "result.npz"))
        if outcome.training:
            written.append(save_lssvm(out / "lssvm.npz", outcome))
        if figures:
            from auvtrack.analysis.figures import run_figures

            written += run_figures(res, traj, out, outcome.training,
                                   title=controller_label(name),
                                   paper_bound=outcome.scenario.name == "paper",
                                   following=following)
    else:
        m = {"seed": outcome.seed, "envelope": outcome.envelope,
             "vehicle_note": outcome.scenario.vehicle.note,
             "vehicle": vehicle_record(outcome.scenario, overrides=True),
             "controllers": outcome.metrics}
        written.append(atomic_write_json(out / "metrics.json", m))
        labels = file_labels(outcome.results)
        for name, res in outcome.results.items():
            written.append(res.write_csv(out / f"timeseries_{labels[name]}.csv"))
        if outcome.training:
            written.append(save_lssvm(out / "lssvm.npz", outcome))
        if figures:
            from auvtrack.analysis.figures import compare_figures, learning_curve_figure, run_figures

            written += compare_figures(outcome.results, traj, out, outcome.metrics,
                                       paper_bound=outcome.scenario.name == "paper",
                                       following=following)
            curve = learning_curve_figure(outcome.metrics, out, outcome.scenario.name)
            if curve is not None:
                written.append(curve)
            else:  # one lap: no curve, and none left from an earlier run in this folder
                (out / "learning_curve.png").unlink(missing_ok=True)
            if "adaptive-lssvm" in outcome.results:
                check_no_link(out, "adaptive-lssvm")
                written += run_figures(outcome.results["adaptive-lssvm"], traj,
                                       out / "adaptive-lssvm", outcome.training,
                                       title="adaptive-lssvm",
                                       paper_bound=outcome.scenario.name == "paper",
                                       following=following)
    return written


def _last_lap(m: dict[str, Any]) -> float:
    laps = m.get("per_lap_cruise_rms_m") or []
    return float(laps[-1]) if laps and laps[-1] is not None else float("nan")


def summary_table(metrics: dict[str, dict[str, Any]]) -> str:
    """The comparison as text: the headline error named first, one column per controller (by
    its short name, :func:`~auvtrack.analysis.formatting.controller_label`; the reference
    marked), one row per metric of the runs' mode (:func:`table_keys`), three significant
    digits, a value the run does not have as "–".

    Examples
    --------
    >>> print(summary_table({"pid": {"headline_metric": "rms_cross_track_error_cruise_m",
    ...                              "rms_cross_track_error_cruise_m": 0.2034,
    ...                              "completion_time_s": None, "status": "ok"}}))
    ... # doctest: +NORMALIZE_WHITESPACE
    headline error: cruise RMS cross-track error [m] (path following: against the path, not a
    timed reference)
                                           pid
    cruise RMS cross-track error [m]     0.203
    max |cross-track error| [m]              –
    time to complete the path [s]            –
    distance to reach cruise speed [m]       –
    heading change over the path [deg]       –
    max |rudder| [deg]                       –
    fraction of time rudder saturated [-]    –
    status                                  ok
    """
    names = list(metrics)
    mode = mode_of(next(iter(metrics.values()), {}))
    heads = [controller_label(n) + (" (reference)" if is_reference(metrics[n]) else "")
             for n in names]
    keys = table_keys(mode)
    width = max(len(lab) for _, lab in keys) + 2
    cols = [max(10, len(h) + 2) for h in heads]
    what = ("path following: against the path, not a timed reference" if mode == "following"
            else "tracking: against the timed reference point")
    lines = [f"headline error: {headline(mode).axis_label} ({what})",
             " " * width + "".join(f"{h:>{c}}" for h, c in zip(heads, cols, strict=True))]
    rows = list(keys)
    if any(len(metrics[n].get("per_lap_cruise_rms_m") or []) > 1 for n in names):
        rows.append(("_last_lap", "cruise RMS position error, last lap [m]"))
    for key, lab in rows:
        row = f"{lab:<{width}}"
        for n, c in zip(names, cols, strict=True):
            v = _last_lap(metrics[n]) if key == "_last_lap" else metrics[n].get(key)
            row += f"{fmt(v):>{c}}"
        lines.append(row)
    lines.append(f"{'status':<{width}}" + "".join(f"{metrics[n]['status']:>{c}}"
                                                  for n, c in zip(names, cols, strict=True)))
    return "\n".join(lines)
