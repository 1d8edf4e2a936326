"""Campaign files: a base scenario, controllers, a run count, a seed and parameter distributions.

A campaign file is TOML::

    scenario = "paper"                  # shipped name, or a path relative to this file
    controllers = ["di-pd", "adaptive-lssvm"]
    runs = 24
    seed = 2024
    failure_bound_m = 10.0              # optional: a run beyond this position error diverged
    timeout_s = 600.0                   # optional: a run still going after this is stopped

    [parameters]                        # dotted scenario path -> distribution
    "current.speed_m_s" = {dist = "uniform", low = 0.0, high = 0.3}
    "waves.significant_height_m" = {dist = "normal", mean = 0.3, std = 0.1, low = 0.0}
    "current.model" = {dist = "choice", values = ["constant", "gauss-markov"]}
    "environment.depth_m" = {dist = "list", values = [2.0, 5.0]}   # run k takes values[k % n]
    "waves.peak_period_s" = {dist = "fixed", value = 2.5}

    [scenario_overrides]                # fixed values applied before sampling
    "trajectory.laps" = 1

    [plugins.smc-soft]                  # a plug-in entry: its class and its own options;
    class = "smc.py:SlidingModeHeading" # list its label in controllers (the scenario's
    options = {k = 1.0}                 # [controller.plugins] labels may be listed too)

Run ``k`` draws its parameters and its run seed from
``numpy.random.SeedSequence(seed).spawn(runs)[k]``, so a run's inputs depend on nothing but the
campaign file and ``k`` (not on the executor or the order in which runs finish).
"""

from __future__ import annotations

import copy
import math
import types
import typing
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from auvtrack._safe import BOOL_FOR_NUMBER, NoBoolNumbers
from auvtrack.scenarios.config import (
    CONTROLLER_NAMES,
    OPTIONAL_CONTROLLERS,
    PLUGIN_LABEL,
    PluginConfig,
    Scenario,
    ScenarioError,
    check_controller_name,
    check_plugins,
    controller_keys,
    read_named_toml,
    read_scenario_dict,
    resolve_plugin_classes,
    scenario_from_dict,
    shipped_scenarios,
)
from auvtrack.scenarios.kinds import members

Scalar = bool | int | float | str


class CampaignError(ValueError):
    """A campaign file or campaign folder that cannot be used; the message is one line."""


class _Dist(NoBoolNumbers):
    model_config = ConfigDict(extra="forbid", frozen=True)

    def sample(self, rng: np.random.Generator, k: int) -> Any:  # pragma: no cover - abstract
        raise NotImplementedError

    @property
    def varied(self) -> bool:
        return True


class Uniform(_Dist):
    """Uniform on ``[low, high)``."""

    dist: Literal["uniform"]
    low: float = Field(allow_inf_nan=False)
    high: float = Field(allow_inf_nan=False)

    @model_validator(mode="after")
    def _order(self):
        if not self.low <= self.high:
            raise ValueError(f"low={self.low!r} must not exceed high={self.high!r}")
        return self

    def sample(self, rng, k):
        return float(rng.uniform(self.low, self.high))


class Normal(_Dist):
    """Normal ``N(mean, std^2)``, optionally clipped to ``[low, high]``."""

    dist: Literal["normal"]
    mean: float = Field(allow_inf_nan=False)
    std: float = Field(ge=0, allow_inf_nan=False)
    low: float | None = Field(None, allow_inf_nan=False)
    high: float | None = Field(None, allow_inf_nan=False)

    @model_validator(mode="after")
    def _order(self):
        if self.low is not None and self.high is not None and not self.low <= self.high:
            raise ValueError(f"low={self.low!r} must not exceed high={self.high!r}")
        return self

    def sample(self, rng, k):
        x = float(rng.normal(self.mean, self.std))
        if self.low is not None:
            x = max(x, self.low)
        if self.high is not None:
            x = min(x, self.high)
        return x


class Choice(_Dist):
    """One of ``values``, drawn uniformly at random."""

    dist: Literal["choice"]
    values: list[Scalar] = Field(min_length=1)

    def sample(self, rng, k):
        return self.values[int(rng.integers(len(self.values)))]


class ListDist(_Dist):
    """Run ``k`` takes ``values[k % len(values)]`` (a sweep, not a draw)."""

    dist: Literal["list"]
    values: list[Scalar] = Field(min_length=1)

    def sample(self, rng, k):
        return self.values[k % len(self.values)]


class Fixed(_Dist):
    """The same ``value`` in every run."""

    dist: Literal["fixed"]
    value: Scalar

    def sample(self, rng, k):
        return self.value

    @property
    def varied(self) -> bool:
        return False


Distribution = Annotated[Uniform | Normal | Choice | ListDist | Fixed, Field(discriminator="dist")]


def _check_dotted(key: str) -> list[str]:
    parts = key.split(".")
    if not key or any(not p or not all(c.isalnum() or c in "_-" for c in p) for p in parts):
        raise ValueError(f"expected a dotted scenario path like current.speed_m_s, got {key!r}")
    model: Any = Scenario
    for i, p in enumerate(parts):
        fields = _fields_of(model)
        if fields is None:
            if typing.get_origin(model) is dict:
                break  # below a free-form table (e.g. sensors.noise_std): anything goes
            where = ".".join(parts[:i])
            kind = ("a list" if typing.get_origin(model) in (list, tuple)
                    else "a value, not a section")
            raise ValueError(f"{key!r} is not a scenario field: {where} is {kind}")
        if p not in fields:
            where = ".".join(parts[:i]) or "the scenario"
            raise ValueError(f"{key!r} is not a scenario field ({where} has "
                             f"{', '.join(fields)})")
        model = _section_type(fields[p].annotation)
    return parts


def _fields_of(model: Any) -> dict[str, Any] | None:
    """The fields of a section: a model's, or those of any kind of a family of kinds (which
    kind a run flies depends on its selector); None for a value."""
    if isinstance(model, type) and issubclass(model, BaseModel):
        return dict(model.model_fields)
    if typing.get_origin(model) in (list, tuple):
        return None
    kinds = members(model)
    if not kinds:
        return None
    fields: dict[str, Any] = {}
    for k in kinds:
        fields = {**k.model_fields, **fields}
    return fields


def _section_type(annotation: Any) -> Any:
    """``X`` of an optional ``X | None`` annotation, else the annotation itself."""
    args = [a for a in typing.get_args(annotation) if a is not type(None)]
    if typing.get_origin(annotation) in (typing.Union, types.UnionType) and len(args) == 1:
        return args[0]
    return annotation


class CampaignSpec(NoBoolNumbers):
    """A validated campaign file. Build it with :func:`load_campaign` or :func:`campaign_from_dict`."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    name: str = Field("campaign", min_length=1, max_length=200)
    description: str = ""
    scenario: str = Field(min_length=1)
    controllers: list[str] = Field(min_length=1)
    runs: int = Field(ge=1, le=10_000_000)
    seed: int = Field(ge=0, le=2**63 - 1)
    failure_bound_m: float | None = Field(None, gt=0, allow_inf_nan=False)
    #: wall time a run may take in its worker [s]; a run still going then is stopped and
    #: recorded with status ``"timeout"`` (``None``: no limit)
    timeout_s: float | None = Field(None, gt=0, allow_inf_nan=False)
    parameters: dict[str, Distribution] = {}
    scenario_overrides: dict[str, Any] = {}
    #: labelled plug-in entries, ``[plugins.LABEL]`` with ``class`` and ``options``, as a
    #: scenario's ``[controller.plugins.LABEL]`` (they are added to the base scenario's, a
    #: label of both taking the campaign's entry)
    plugins: dict[str, PluginConfig] = Field(default_factory=dict, max_length=100)

    @field_validator("controllers")
    @classmethod
    def _controllers_ok(cls, v: list[str]) -> list[str]:
        for name in v:
            if ":" in name:  # a user controller
                check_controller_name(name)
            elif name in OPTIONAL_CONTROLLERS:
                check_controller_name(name)  # its extra installed
            elif name not in CONTROLLER_NAMES and not PLUGIN_LABEL.fullmatch(name):
                raise ValueError(f"{name!r} is not a controller; expected a subset of "
                                 f"{', '.join(CONTROLLER_NAMES + OPTIONAL_CONTROLLERS)}, "
                                 "labels of [plugins] or the scenario's [controller.plugins], "
                                 "or 'package.module:ClassName' / 'path/to/file.py:ClassName'")
        if len(set(v)) != len(v):
            raise ValueError(f"controllers must not repeat, got {v!r}")
        return v

    @field_validator("plugins")
    @classmethod
    def _plugins_ok(cls, v: dict[str, Any]) -> dict[str, Any]:
        return check_plugins(v, "plugins")

    @field_validator("parameters")
    @classmethod
    def _plugins_fixed(cls, v: dict[str, Any]) -> dict[str, Any]:
        for key in v:
            if key.split(".")[:2] == ["controller", "plugins"]:
                raise ValueError(f"{key!r}: the plug-ins a campaign flies are fixed; declare "
                                 "each variant under its own label in [plugins]")
        return v

    @field_validator("parameters", "scenario_overrides")
    @classmethod
    def _keys_ok(cls, v: dict[str, Any]) -> dict[str, Any]:
        for key in v:
            _check_dotted(key)
        return v

    @model_validator(mode="after")
    def _disjoint(self):
        both = sorted(set(self.parameters) & set(self.scenario_overrides))
        if both:
            raise ValueError(f"{both[0]!r} is both in [parameters] and in [scenario_overrides]")
        return self

    @property
    def keys(self) -> tuple[str, ...]:
        """Each controller's key in the rows, summaries and figures
        (:func:`auvtrack.scenarios.config.controller_keys`: a built-in name or a label as it
        is, a plug-in named directly by its class name).

        Examples
        --------
        >>> campaign_from_dict({"scenario": "paper", "runs": 1, "seed": 1,
        ...                     "controllers": ["di-pd", "auvtrack.simulation.loop:OpenLoop"]}).keys
        ('di-pd', 'OpenLoop')
        """
        return controller_keys(self.controllers)

    @property
    def varied_parameters(self) -> list[str]:
        """Dotted names of the parameters that change from run to run."""
        return [k for k, d in self.parameters.items() if d.varied]


# ----- reading ---------------------------------------------------------------------------------
def _flatten(table: dict[str, Any], prefix: str = "", stop_at_dist: bool = False) -> dict[str, Any]:
    # TOML turns bare dotted keys (current.speed_m_s = ...) into nested tables; undo that
    out: dict[str, Any] = {}
    for k, v in table.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict) and not (stop_at_dist and "dist" in v):
            out.update(_flatten(v, key + ".", stop_at_dist))
        else:
            out[key] = v
    return out


def _format_error(exc: ValidationError, source: str) -> str:
    parts = []
    for err in exc.errors()[:3]:
        loc = ".".join(str(p) for p in err["loc"] if not (isinstance(p, str) and p in
                                                            ("uniform", "normal", "choice", "list",
                                                             "fixed")))
        loc = loc or "(top level)"
        msg = err["msg"].removeprefix("Value error, ")
        if err["type"] == "extra_forbidden":
            parts.append(f"unknown key {loc!r}")
        elif err["type"] == BOOL_FOR_NUMBER:  # the message names the field below loc
            parts.append(msg if loc == "(top level)" else f"{loc}.{msg}")
        elif err["type"] == "missing":
            parts.append(f"missing key {loc!r}")
        elif "input" in err and not isinstance(err["input"], dict):
            parts.append(f"{loc}={err['input']!r}: {msg}")
        else:
            parts.append(f"{loc}: {msg}")
    more = len(exc.errors()) - 3
    return f"invalid campaign {source}: " + "; ".join(parts) + (f" (and {more} more)" if more > 0
                                                                 else "")


#: scenario keys naming a file (or a controller's file): relative to the campaign file
_FILE_KEYS = ("controller.name", "vehicle.file", "trajectory.file")


def _is_plugin_class(key: str) -> bool:
    parts = key.split(".")
    return len(parts) == 4 and parts[:2] == ["controller", "plugins"] and parts[3] == "class"


def _files_relative_to(data: dict[str, Any], base: Path) -> dict[str, Any]:
    """The campaign table with the relative files its overrides and parameters name (a user
    controller, a vehicle file, a path file) made absolute against ``base``, the campaign
    file's folder: a file named in a file is relative to it, never to the working directory."""
    from auvtrack.control.user import resolve_controller_spec

    def fix(key: str, v: Any) -> Any:
        if not isinstance(v, str) or not v:
            return v
        if key == "controller.name" or _is_plugin_class(key):
            return resolve_controller_spec(v, base)
        p = Path(v).expanduser()
        return str(p if p.is_absolute() else (base / p).resolve())

    out = dict(data)
    over = out.get("scenario_overrides")
    if isinstance(over, dict):
        out["scenario_overrides"] = {k: fix(k, v) if k in _FILE_KEYS or _is_plugin_class(k)
                                     else v for k, v in over.items()}
    params = out.get("parameters")
    if isinstance(params, dict):
        new = {}
        for k, d in params.items():
            if k in _FILE_KEYS and isinstance(d, dict):
                d = dict(d)
                if isinstance(d.get("values"), list):
                    d["values"] = [fix(k, v) for v in d["values"]]
                if "value" in d:
                    d["value"] = fix(k, d["value"])
            new[k] = d
        out["parameters"] = new
    return out


def shipped_campaigns() -> list[str]:
    """Names of the example campaigns shipped in the package."""
    root = resources.files("auvtrack.campaigns").joinpath("examples")
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".toml"))


def campaign_from_dict(data: dict[str, Any], source: str = "", base_dir: Path | None = None
                       ) -> CampaignSpec:
    """Validate a campaign table; a relative scenario path is resolved against ``base_dir``."""
    if not isinstance(data, dict):
        raise CampaignError(f"invalid campaign {source}: expected a table")
    data = dict(data)
    if base_dir is not None and isinstance(data.get("controllers"), list):
        # a user controller's file is relative to the campaign file
        from auvtrack.control.user import resolve_controller_spec

        data["controllers"] = [resolve_controller_spec(c, base_dir) if isinstance(c, str) else c
                               for c in data["controllers"]]
    if base_dir is not None and isinstance(data.get("plugins"), dict):  # relative to the file
        data["plugins"] = resolve_plugin_classes(data["plugins"], base_dir)
    for key, stop in (("parameters", True), ("scenario_overrides", False)):
        if isinstance(data.get(key), dict):
            data[key] = _flatten(data[key], stop_at_dist=stop)
    if base_dir is not None:
        data = _files_relative_to(data, base_dir)
    try:
        spec = CampaignSpec.model_validate(data)
    except ValidationError as exc:
        raise CampaignError(_format_error(exc, repr(source) if source else "")) from None
    if spec.scenario not in shipped_scenarios():
        path = Path(spec.scenario)
        if not path.is_absolute() and base_dir is not None:
            path = base_dir / path
        if not path.is_file():
            raise CampaignError(f"invalid campaign {source!r}: scenario={spec.scenario!r} is "
                                f"neither a shipped scenario ({', '.join(shipped_scenarios())}) "
                                f"nor a file (looked for {str(path)!r})")
        spec = spec.model_copy(update={"scenario": str(path.resolve())})
    check_labels(spec, source)
    return spec


def _labels_of(spec: CampaignSpec) -> list[str]:
    """The controllers of ``spec`` that are plug-in labels (not built-ins, not specs)."""
    return [c for c in spec.controllers if ":" not in c
            and c not in CONTROLLER_NAMES + OPTIONAL_CONTROLLERS]


def check_labels(spec: CampaignSpec, source: str = "", base: dict[str, Any] | None = None
                 ) -> None:
    """:class:`CampaignError` (one line) if a controller of ``spec`` is a label that neither
    its ``[plugins]`` nor its base scenario's ``[controller.plugins]`` defines.

    Examples
    --------
    >>> check_labels(load_campaign("paper-mc"))
    >>> campaign_from_dict({"scenario": "paper", "runs": 1, "seed": 1, "controllers": ["mine"]})
    Traceback (most recent call last):
    ...
    auvtrack.campaigns.spec.CampaignError: invalid campaign '': controllers: 'mine' is not a controller; ...
    """
    labels = _labels_of(spec)
    if not labels:
        return
    plugins = _base_plugins(spec, base)
    for label in labels:
        if label not in plugins:
            raise CampaignError(f"invalid campaign {source!r}: controllers: {label!r} is not a "
                                "controller; expected a subset of "
                                f"{', '.join(CONTROLLER_NAMES + OPTIONAL_CONTROLLERS)}, labels of "
                                "[plugins] or of the scenario's [controller.plugins] "
                                f"({', '.join(plugins) or 'none'}), or "
                                "'package.module:ClassName' / 'path/to/file.py:ClassName'")


def _base_plugins(spec: CampaignSpec, base: dict[str, Any] | None = None) -> dict[str, Any]:
    if base is None:
        try:
            base, _ = base_scenario_dict(spec)
        except ScenarioError as exc:
            raise CampaignError(str(exc)) from None
    ctrl = base.get("controller")
    plugins = ctrl.get("plugins") if isinstance(ctrl, dict) else None
    return plugins if isinstance(plugins, dict) else {}


def campaign_code(spec: CampaignSpec, base: dict[str, Any] | None = None) -> list:
    """What each controller of the campaign would run, for the trust check
    (:func:`auvtrack.cli._trust.refuse_code`): ``(label, class)`` for a plug-in label (its
    class from ``[plugins]`` or the base scenario ``base``, default the campaign's own), the
    name otherwise. Nothing is imported.

    Examples
    --------
    >>> campaign_code(load_campaign("paper-mc"))
    ['di-pd', 'adaptive-lssvm']
    """
    labels = _labels_of(spec)
    if not labels:
        return list(spec.controllers)
    check_labels(spec, spec.name, base)
    plugins = _base_plugins(spec, base)
    out: list = []
    for c in spec.controllers:
        cls = plugins[c].get("class") if c in labels and isinstance(plugins[c], dict) else None
        if c in labels and not (isinstance(cls, str) and ":" in cls):
            raise CampaignError(f"campaign {spec.name!r}: plug-in {c!r} has no class "
                                "('path/to/file.py:ClassName')")
        out.append((c, cls) if c in labels else c)
    return out


def load_campaign(name_or_path: str | Path) -> CampaignSpec:
    """Load a shipped campaign by name (e.g. ``"paper-mc"``) or a campaign TOML file.

    Examples
    --------
    >>> spec = load_campaign("paper-mc")
    >>> spec.controllers
    ['di-pd', 'adaptive-lssvm']
    """
    root = resources.files("auvtrack.campaigns").joinpath("examples")
    data, label, path = read_named_toml(str(name_or_path), root, shipped_campaigns(), "campaign",
                                        CampaignError)
    base = path.resolve().parent if path is not None else None
    return campaign_from_dict(data, label, base)


# ----- sampling --------------------------------------------------------------------------------
def set_dotted(data: dict[str, Any], key: str, value: Any) -> None:
    """Set ``data[a][b][c] = value`` for ``key = "a.b.c"``, creating tables as needed."""
    parts = key.split(".")
    node = data
    for p in parts[:-1]:
        nxt = node.get(p)
        if nxt is None:
            nxt = node[p] = {}
        if not isinstance(nxt, dict):
            raise CampaignError(f"{key}: {p!r} is a value, not a section")
        node = nxt
    node[parts[-1]] = value


def base_scenario_dict(spec: CampaignSpec) -> tuple[dict[str, Any], str]:
    """The base scenario table with the fixed overrides applied and the campaign's
    ``[plugins]`` added to its ``controller.plugins``."""
    data, label = read_scenario_dict(spec.scenario)
    data = copy.deepcopy(data)
    for key, value in spec.scenario_overrides.items():
        set_dotted(data, key, value)
    if spec.plugins:  # the campaign's plug-in entries beside (over) the scenario's
        ctrl = data.setdefault("controller", {})
        if not isinstance(ctrl, dict):
            raise CampaignError(f"scenario {label!r}: controller is a value, not a section")
        old = ctrl.get("plugins")
        ctrl["plugins"] = {**(old if isinstance(old, dict) else {}),
                           **{k: p.model_dump(mode="json") for k, p in spec.plugins.items()}}
    return data, label


@dataclass(frozen=True)
class RunPlan:
    """The inputs of one campaign run: its index, its run seed and its sampled parameters."""

    index: int
    run_seed: int
    parameters: dict[str, Any]


def plan_run(spec: CampaignSpec, k: int) -> RunPlan:
    """Parameters and run seed of run ``k``, from ``SeedSequence(spec.seed).spawn(runs)[k]``."""
    if not 0 <= k < spec.runs:
        raise CampaignError(f"run index must be in 0..{spec.runs - 1}, got {k}")
    # the k-th child of SeedSequence(seed).spawn(runs), built directly (spawn is O(runs))
    child = np.random.SeedSequence(spec.seed, spawn_key=(k,))
    params_seq, seed_seq = child.spawn(2)  # independent streams for the draws and the run seed
    rng = np.random.default_rng(params_seq)
    params = {key: dist.sample(rng, k) for key, dist in spec.parameters.items()}
    run_seed = int(seed_seq.generate_state(1, np.uint64)[0] >> np.uint64(1))  # < 2**63
    return RunPlan(k, run_seed, params)


def scenario_for_run(base: dict[str, Any], plan: RunPlan, label: str = "") -> Scenario:
    """The validated scenario of a run; raises :class:`ScenarioError` if the sample is invalid."""
    data = copy.deepcopy(base)
    for key, value in plan.parameters.items():
        if isinstance(value, float) and not math.isfinite(value):
            raise ScenarioError(f"{key}={value!r}: sampled value is not finite")
        set_dotted(data, key, value)
    return scenario_from_dict(data, f"{label} run {plan.index}".strip())
