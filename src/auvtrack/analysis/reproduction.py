"""The paper's claims beside what auvtrack measures: ``auvtrack reproduce``.

The reproduced paper is "Research on adaptive AUV tracking control system based on least squares
support vector machine" (its simulation study, section 4 and figures 3-9; see
``docs/theory.md``). Its claims about the circle it flies are qualitative; each is turned here
into a metric of the ``paper`` scenario, measured on several seeds with the compiled engine,
and written as a Markdown page (``reproduction.md``) generated from a JSON file of the same
numbers (``reproduction.json``). Each claim names the readings of the paper that its number
depends on (the paper does not give the vehicle's fins, the current's direction convention, the
wave spectrum, the depth or the size of the model errors).
"""

from __future__ import annotations

import math
import platform
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["CLAIMS", "PAPER_TITLE", "heading_360_time", "measure_reproduction",
           "reproduction_markdown", "theory_link", "write_reproduction"]

#: The controllers flown on every seed: the paper's, and DI + PD without a learning element as
#: the baseline that shows what the LSSVM adds.
CONTROLLERS = ("adaptive-lssvm", "di-pd")

#: Overrides of the "perfect nominal model" variant (the robustness claim).
PERFECT_MODEL = ("controller.model_errors.damping=0", "controller.model_errors.added_mass=0",
                 "controller.model_errors.rudder=0")

#: "about X" in the paper read as "at most X (1 + ABOUT)".
ABOUT = 0.10

#: Readings of the paper the numbers depend on (keys used by ``CLAIMS``).
READINGS = {
    "vehicle": "vehicle: REMUS 100 (Prestero 2001) with a declared fin change (fin-lift scale 2, "
               "rudder limit ±25°): the stock fins cannot fly a 4.8 m circle at 1.4 m/s; the "
               "paper only says \"a certain real AUV\"",
    "current": "current: 0.2 m/s, constant, coming *from* 60° (the paper: \"60° ocean current "
               "direction\"; its speed is not given, 0.2 m/s is the level-2 ocean condition)",
    "waves": "waves: sea state 2 read as JONSWAP, H_s = 0.3 m, T_p = 2.5 s, 60 components, "
             "from 60°",
    "depth": "depth: 2 m (not given; wave loads decay as exp(−k z), so depth matters)",
    "model_errors": "model errors of the controller's nominal model: damping −30 %, added mass "
                    "−30 %, rudder effectiveness +30 % (the paper does not give their size)",
    "reference": "errors are measured against the time-parametrised reference point on the "
                 "circle (trapezoidal speed plan, 0.2 m/s² at both ends), in north (x) and "
                 "east (y), over the whole lap including the start from rest",
    "speed": "\"reached\" means the ground speed first within 0.02 m/s of 1.4 m/s; distance is "
             "the path length flown until then",
    "heading": "the heading change is the unwrapped true heading minus its start value; the "
               "time is when it first reaches 360°",
    "law": "adaptation: eq. 23 exactly as published (law \"paper\"), γ = 1, dead zone 0.02, "
           "with the corrected P of eq. 12 (docs/theory.md)",
}

#: The claims: id, the paper's words, what is measured, the verdict rule, the readings.
CLAIMS: tuple[dict[str, Any], ...] = (
    {"id": "max_error", "paper": "\"The errors do not exceed 1m\" (figures 7 and 8: tracking "
     "error in x and y)", "measure": "max |e_x| and max |e_y| over the lap, adaptive LSSVM",
     "bound": 1.0, "about": False,
     "readings": ("vehicle", "current", "waves", "depth", "model_errors",
                                "reference", "law")},
    {"id": "speed_distance", "paper": "\"achieved a desired speed 1.4m/s about less than 5 "
     "meters\" (figure 3)", "measure": "distance flown until the speed is reached, adaptive "
     "LSSVM", "bound": 5.0, "about": True, "readings": ("vehicle", "current", "speed")},
    {"id": "heading_360", "paper": "\"The yaw angle is to the 360 degree at about 25s\" "
     "(figure 6; \"in ideal the all round is about 21s\")", "measure": "time at which the "
     "heading change reaches 360°, adaptive LSSVM", "bound": 25.0, "about": True,
     "readings": ("vehicle", "current", "heading")},
    {"id": "robustness", "paper": "\"good tracking performance and a certain robustness "
     "against modelling errors\" (abstract, conclusions)", "measure": "max position error and "
     "cruise RMS error with the model errors beside the same seeds with a perfect nominal "
     "model", "bound": 1.0, "about": False, "readings": ("model_errors", "vehicle", "current", "waves",
                                          "law")},
)


def heading_360_time(time: np.ndarray, psi: np.ndarray) -> float:
    """First time at which the unwrapped heading change |psi - psi[0]| reaches 2 pi (nan if never).

    Linear interpolation between the two samples around the crossing.

    Examples
    --------
    >>> t = np.linspace(0.0, 10.0, 11)
    >>> round(heading_360_time(t, t * (2 * np.pi / 8.0)), 6)
    8.0
    """
    change = np.abs(np.asarray(psi, dtype=float) - float(psi[0]))
    hit = np.flatnonzero(change >= 2.0 * math.pi)
    if not hit.size:
        return float("nan")
    k = int(hit[0])
    if k == 0:
        return float(time[0])
    c0, c1 = change[k - 1], change[k]
    return float(time[k - 1] + (2.0 * math.pi - c0) / (c1 - c0) * (time[k] - time[k - 1]))


def _stats(values: list[float]) -> dict[str, float]:
    a = np.asarray(values, dtype=float)
    ok = a[np.isfinite(a)]
    if not ok.size:
        return {"mean": float("nan"), "min": float("nan"), "max": float("nan"), "n": 0}
    return {"mean": float(ok.mean()), "min": float(ok.min()), "max": float(ok.max()),
            "n": int(ok.size)}


def _run_metrics(outcome, name: str) -> dict[str, float]:
    m = outcome.metrics[name]
    res = outcome.results[name]
    return {
        "max_abs_error_x_m": m["max_abs_error_x_m"], "max_abs_error_y_m": m["max_abs_error_y_m"],
        "max_position_error_m": m["max_position_error_m"],
        "rms_position_error_cruise_m": m["rms_position_error_cruise_m"],
        "distance_to_reach_speed_m": m["distance_to_reach_speed_m"],
        "heading_360_time_s": heading_360_time(res.time, res["psi"]),
        "heading_change_deg": m["heading_change_deg"],
        "status": m["status"],
    }


def measure_reproduction(seeds: tuple[int, ...], scenario: str = "paper", progress=None,
                         ) -> dict[str, Any]:
    """Fly ``scenario`` (with and without model errors) on every seed; the numbers of the page.

    Parameters
    ----------
    seeds : tuple of int
        Run seeds (each >= 0).
    scenario : str
        A shipped scenario name or a TOML file (default ``"paper"``).
    progress : callable, optional
        Called with one line per finished seed.

    Returns
    -------
    dict
        ``runs`` (per variant, controller and seed the metrics), ``summary`` (mean, min, max
        over the seeds), ``claims`` (each with ``holds_on`` and ``holds_on_about``), the plan's
        reference values and the versions.

    Examples
    --------
    >>> doc = measure_reproduction((1,))  # doctest: +SKIP
    """
    from auvtrack import __version__
    from auvtrack.analysis.runs import run_scenario
    from auvtrack.scenarios.config import load_scenario
    from auvtrack.simulation.scenario import trajectory_of

    seeds = tuple(int(s) for s in seeds)
    if not seeds:
        raise ValueError("seeds must hold at least one seed")
    if min(seeds) < 0:
        raise ValueError(f"seeds must be >= 0, got {min(seeds)}")
    variants = {"as configured": [], "perfect nominal model": list(PERFECT_MODEL)}
    runs: dict[str, dict[str, dict[str, dict[str, float]]]] = {}
    for label, overrides in variants.items():
        sc = load_scenario(scenario, overrides)
        runs[label] = {c: {} for c in CONTROLLERS}
        for seed in seeds:
            out = run_scenario(sc, seed, controllers=CONTROLLERS)
            for c in CONTROLLERS:
                runs[label][c][str(seed)] = _run_metrics(out, c)
            if progress:
                a = runs[label]["adaptive-lssvm"][str(seed)]
                progress(f"{label}, seed {seed}: max|e_x| {a['max_abs_error_x_m']:.3f} m, "
                         f"max|e_y| {a['max_abs_error_y_m']:.3f} m")
    keys = [k for k in next(iter(runs["as configured"]["adaptive-lssvm"].values())) if k != "status"]
    summary = {label: {c: {k: _stats([r[k] for r in per_seed.values()]) for k in keys}
                       for c, per_seed in by_c.items()} for label, by_c in runs.items()}
    sc = load_scenario(scenario)
    traj = trajectory_of(sc)
    plan = {"lap_length_m": float(traj.path.length), "duration_s": float(traj.duration),
            "accel_distance_m": float(traj.profile.accel_distance),
            "decel_distance_m": float(traj.profile.decel_distance),
            "lap_time_at_cruise_speed_s": float(traj.path.length / traj.profile.peak_speed)}
    ad = runs["as configured"]["adaptive-lssvm"]
    perfect = runs["perfect nominal model"]["adaptive-lssvm"]
    # strict: the paper's number as a bound; "about": within ABOUT (10 %) of it, the one reading
    # of "about" used for every claim
    tol = 1.0 + ABOUT
    holds = {
        "max_error": [max(r["max_abs_error_x_m"], r["max_abs_error_y_m"]) for r in ad.values()],
        "speed_distance": [r["distance_to_reach_speed_m"] for r in ad.values()],
        "heading_360": [r["heading_360_time_s"] for r in ad.values()],
        "robustness": [r["max_position_error_m"] for r in ad.values()],
    }
    claims = []
    for c in CLAIMS:
        claims.append({**{k: v for k, v in c.items() if k != "readings"},
                       "readings": [READINGS[r] for r in c["readings"]],
                       "holds_on": int(sum(v <= c["bound"] for v in holds[c["id"]])),
                       "holds_on_about": int(sum(v <= c["bound"] * tol for v in holds[c["id"]]))
                       if c["about"] else None,
                       "of": len(seeds)})
    return {
        "format": 1, "scenario": scenario, "seeds": list(seeds), "engine": "compiled",
        "controllers": list(CONTROLLERS), "variants": {k: v for k, v in variants.items()},
        "runs": runs, "summary": summary, "plan": plan, "claims": claims,
        "perfect_model_max_position_error_m": _stats([r["max_position_error_m"]
                                                      for r in perfect.values()]),
        "versions": {"auvtrack": __version__, "python": platform.python_version(),
                     "numpy": np.__version__},
    }


def _range(s: dict[str, float], fmt: str = ".2f", unit: str = "") -> str:
    if not s["n"]:
        return "n/a"
    u = f" {unit}" if unit else ""
    return f"{s['mean']:{fmt}}{u} ({s['min']:{fmt}}–{s['max']:{fmt}})"


def _holds(c: dict[str, Any]) -> str:
    about = "— (no \"about\" in the claim)" if c["holds_on_about"] is None else \
        f"{c['holds_on_about']} of {c['of']} seeds"
    return f"{c['holds_on']} of {c['of']} seeds | {about}"


#: The reproduced paper, as its copy names it (the copy gives no authors, venue or year).
PAPER_TITLE = ("Research on adaptive AUV tracking control system based on least squares "
               "support vector machine")


def _measured(runs: dict[str, dict[str, Any]]) -> dict[str, list[float]]:
    """Per claim, the value each seed's run is judged by."""
    return {
        "max_error": [max(r["max_abs_error_x_m"], r["max_abs_error_y_m"]) for r in runs.values()],
        "speed_distance": [r["distance_to_reach_speed_m"] for r in runs.values()],
        "heading_360": [r["heading_360_time_s"] for r in runs.values()],
        "robustness": [r["max_position_error_m"] for r in runs.values()],
    }


def _verdicts(claim: dict[str, Any], values: list[float]) -> tuple[int, int | None]:
    """(seeds at most the paper's number, seeds within ``ABOUT`` of it or None)."""
    strict = int(sum(v <= claim["bound"] for v in values))
    about = int(sum(v <= claim["bound"] * (1.0 + ABOUT) for v in values)) \
        if claim["about"] else None
    return strict, about


def theory_link(out: str | Path | None) -> str | None:
    """The link from a page written in folder ``out`` to the theory page: ``theory.md`` beside
    it (the docs folder), else the relative path to the ``docs/theory.md`` of the source tree
    auvtrack runs from, else None (an installed package has no docs folder: the page names it
    without a link).

    Examples
    --------
    >>> import tempfile
    >>> link = theory_link(tempfile.mkdtemp())
    >>> link is None or link.endswith("docs/theory.md")
    True
    """
    if out is None:
        return "theory.md"
    out = Path(out).resolve()
    if (out / "theory.md").is_file():
        return "theory.md"
    docs = Path(__file__).resolve().parents[3] / "docs" / "theory.md"
    if docs.is_file():
        import os

        return Path(os.path.relpath(docs, out)).as_posix()
    return None


def reproduction_markdown(doc: dict[str, Any], command: str, theory: str | None = "theory.md"
                          ) -> str:
    """The Markdown page of :func:`measure_reproduction`'s result (every number from ``doc``).

    Values are written as ``mean (min–max)`` over the seeds. Each claim is judged on the
    adaptive LSSVM and, beside it, on DI + PD (no learning element): whether the scenario
    separates them. ``theory`` is the link to the theory page (:func:`theory_link`; None: named
    without a link).

    Examples
    --------
    >>> doc = measure_reproduction((1,))  # doctest: +SKIP
    >>> print(reproduction_markdown(doc, "auvtrack reproduce --seeds 1"))  # doctest: +SKIP
    """
    S = doc["summary"]
    a, d = S["as configured"]["adaptive-lssvm"], S["as configured"]["di-pd"]
    pa = S["perfect nominal model"]["adaptive-lssvm"]
    pd_ = S["perfect nominal model"]["di-pd"]
    n = len(doc["seeds"])
    seeds = doc["seeds"]
    seed_txt = f"{seeds[0]}–{seeds[-1]}" if seeds == list(range(seeds[0], seeds[-1] + 1)) \
        else ", ".join(map(str, seeds))
    plan = doc["plan"]
    claims = {c["id"]: c for c in doc["claims"]}
    L = []
    w = L.append
    w("# Reproduction of the paper's claims")
    w("")
    w(f"*Generated by `{command}` (auvtrack {doc['versions']['auvtrack']}); do not edit by "
      "hand. The numbers are in `reproduction.json` beside this page.*")
    w("")
    theory_ref = f"[the theory page]({theory})" if theory else \
        "the theory page (docs/theory.md of the auvtrack sources)"
    w(f"The reproduced paper: **\"{PAPER_TITLE}\"**, a paper in five sections "
      "(problem formulation, the robust adaptive LSSVM controller with its equations (1)–(30), "
      "a simulation study with figures 3–9, conclusions). The copy reproduced names neither "
      "its authors, nor its venue, nor its year; cite it by its title (see the Cite page and "
      "`CITATION.cff`). It proposes approximate dynamic inversion of a nominal model, a linear "
      "(PD) controller on the reference-model error, and an LSSVM compensator of the inversion "
      "error trained offline and adapted online by a Lyapunov law with a dead zone. Its "
      "simulation study flies a circle of radius 4.8 m centred at (0, 4.8) at 1.4 m/s, "
      "accelerating and braking at 0.2 m/s², in a current and waves, with 300 training and 200 "
      "test samples for the LSSVM. The equations, their sign convention and the misprints "
      f"resolved are on {theory_ref}.")
    w("")
    w(f"Measured on the `{doc['scenario']}` scenario, seeds {seed_txt} ({n} seeds), compiled "
      f"engine; every value is the **mean (min–max) over the seeds**.")
    w("")
    w("## Claims")
    w("")
    w("| paper's claim | controller | measured | at most the paper's number on | "
      "\"about\": within 10 % of it on |")
    w("|---|---|---|---|---|")
    dpd_runs = doc["runs"]["as configured"]["di-pd"]
    dpd_vals = _measured(dpd_runs)
    dpd_holds = {cid: _verdicts(claims[cid], dpd_vals[cid]) for cid in claims}

    def dpd_row(cid: str, text: str) -> None:
        strict, about = dpd_holds[cid]
        c = claims[cid]
        w(f"| | DI + PD | {text} | "
          + _holds({**c, "holds_on": strict, "holds_on_about": about}) + " |")

    c = claims["max_error"]
    w(f"| {c['paper']} | adaptive LSSVM | max \\|e_x\\| "
      f"{_range(a['max_abs_error_x_m'], '.3f', 'm')}; max \\|e_y\\| "
      f"{_range(a['max_abs_error_y_m'], '.3f', 'm')} | {_holds(c)} |")
    dpd_row("max_error", f"max \\|e_x\\| {_range(d['max_abs_error_x_m'], '.3f', 'm')}; max "
            f"\\|e_y\\| {_range(d['max_abs_error_y_m'], '.3f', 'm')}")
    c = claims["speed_distance"]
    w(f"| {c['paper']} | adaptive LSSVM | {_range(a['distance_to_reach_speed_m'], '.2f', 'm')} "
      f"(the plan's ramp is {plan['accel_distance_m']:.2f} m) | {_holds(c)} |")
    dpd_row("speed_distance", _range(d["distance_to_reach_speed_m"], ".2f", "m"))
    c = claims["heading_360"]
    w(f"| {c['paper']} | adaptive LSSVM | {_range(a['heading_360_time_s'], '.2f', 's')} (the "
      f"plan ends at {plan['duration_s']:.2f} s; a lap of {plan['lap_length_m']:.2f} m at "
      f"1.4 m/s takes {plan['lap_time_at_cruise_speed_s']:.2f} s) | {_holds(c)} |")
    dpd_row("heading_360", _range(d["heading_360_time_s"], ".2f", "s"))
    c = claims["robustness"]
    w(f"| {c['paper']} | adaptive LSSVM | max position error "
      f"{_range(a['max_position_error_m'], '.3f', 'm')} with the model errors, "
      f"{_range(pa['max_position_error_m'], '.3f', 'm')} with a perfect nominal model | "
      f"{_holds(c)} |")
    dpd_row("robustness", f"max position error {_range(d['max_position_error_m'], '.3f', 'm')} "
            f"with the model errors, {_range(pd_['max_position_error_m'], '.3f', 'm')} with a "
            "perfect nominal model")
    w("")
    short = {"max_error": "errors within 1 m", "speed_distance": "speed within 5 m",
             "heading_360": "360° by 25 s", "robustness": "robustness"}
    gaps = {cid: claims[cid]["holds_on"] - dpd_holds[cid][0] for cid in claims}
    tie = max(1, round(0.2 * n))
    if all(abs(g) <= tie for g in gaps.values()):
        w(f"**The paper's scenario does not separate the two controllers**: DI + PD, with no "
          f"learning element, meets every claim on as many seeds as the adaptive LSSVM, give or "
          f"take {tie} of the {n} (seeds at most the paper's number, adaptive LSSVM against "
          "DI + PD: " + "; ".join(
              f"{short.get(cid, cid)} {claims[cid]['holds_on']} against {dpd_holds[cid][0]}"
              for cid in claims) + "). The claims hold or fail with the plan, the vehicle and "
          "the sea, not with the LSSVM; the `learning` scenario is where the learning element "
          "shows what it does (the README's table of its last-lap errors).")
    else:
        w("Against DI + PD (no learning element) on the same seeds, the adaptive LSSVM meets "
          "the claims on " + "; ".join(
              f"{short.get(cid, cid)} {claims[cid]['holds_on']} against {dpd_holds[cid][0]} "
              "seeds" for cid in claims) + ".")
    w("")
    w("A claim \"holds\" on a seed when the measured value is at most the paper's number "
      "(1 m, 5 m, 25 s; for robustness: the maximum position error with the model errors below "
      "1 m); for the claims the paper words with \"about\", the last column reads it as at "
      "most 10 % above its number.")
    w("")
    w("## All measured values")
    w("")
    w("| metric | adaptive LSSVM | DI + PD | adaptive LSSVM, perfect model | DI + PD, perfect "
      "model |")
    w("|---|---|---|---|---|")
    rows = (("max_abs_error_x_m", "max \\|e_x\\| over the lap [m]", ".3f"),
            ("max_abs_error_y_m", "max \\|e_y\\| over the lap [m]", ".3f"),
            ("max_position_error_m", "max position error over the lap [m]", ".3f"),
            ("rms_position_error_cruise_m", "cruise RMS position error [m]", ".3f"),
            ("distance_to_reach_speed_m", "distance to reach 1.4 m/s [m]", ".2f"),
            ("heading_360_time_s", "time to a heading change of 360° [s]", ".2f"),
            ("heading_change_deg", "heading change over the lap [deg]", ".1f"))
    for key, label, fmt in rows:
        w(f"| {label} | " + " | ".join(_range(s[key], fmt) for s in (a, d, pa, pd_)) + " |")
    w("")
    w("## Readings of the paper each number depends on")
    w("")
    for c in doc["claims"]:
        w(f"- **{c['measure']}**:")
        for r in c["readings"]:
            w(f"  - {r}")
    w("")
    w("## What this shows")
    w("")
    w("- Where a claim holds on fewer seeds than were flown, the table says so; nothing here is "
      "tuned to the claims. The start from rest is part of the lap, so the largest errors are "
      "those of the first metres, where the rudder has little authority.")
    w("- DI + PD flies the same seeds without a learning element: the gap between the two "
      "columns is what the LSSVM (offline fit and online adaptation together) adds. "
      "`auvtrack budget paper` separates the offline fit from the adaptation and shows what "
      "limits the error; the nonlinear MPC (`nmpc`) on the same nominal model and "
      "actuators shows that most of what is left is the DI + PD structure, not the "
      "actuators' saturation.")
    w("- The paper's \"360° at about 25 s\" against an ideal of \"about 21 s\" is the "
      "trapezoidal plan: the ramps at both ends make the lap longer than the constant-speed "
      f"{plan['lap_time_at_cruise_speed_s']:.1f} s.")
    w("")
    w("## Reproduce")
    w("")
    w("```bash")
    w(command)
    w("```")
    w("")
    return "\n".join(L)


def write_reproduction(out: str | Path, seeds: tuple[int, ...], command: str,
                       scenario: str = "paper", progress=None) -> list[Path]:
    """Measure and write ``out/reproduction.json`` and ``out/reproduction.md``.

    Examples
    --------
    >>> import tempfile
    >>> paths = write_reproduction(tempfile.mkdtemp(), (1,), "auvtrack reproduce")  # doctest: +SKIP
    """
    from auvtrack.simulation.io import atomic_write_json, atomic_write_text

    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out} exists and is not a folder")
    doc = measure_reproduction(seeds, scenario, progress)
    doc["command"] = command
    out.mkdir(parents=True, exist_ok=True)
    page = reproduction_markdown(doc, command, theory_link(out))
    return [atomic_write_json(out / "reproduction.json", doc),
            atomic_write_text(out / "reproduction.md", page)]
