"""The result of one simulation: labelled, time-major arrays plus the run's configuration."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np


@dataclass
class SimulationResult:
    """Time-major logs of one run.

    Attributes
    ----------
    time : ndarray (n,)
        Sample times [s] (controller samples).
    data : ndarray (n, m)
        All logged signals, one column each, named by ``labels`` with ``units``.
    config : dict
        The run's full configuration (JSON-serialisable), including the seed.
    status : str
        ``"ok"``, ``"diverged"``, ``"nonfinite"``, ``"failed"`` (a user controller's code
        failed) or (path following that did not reach the path's end by the time limit)
        ``"incomplete"``; ``message`` says why.
    engine : str
        The loop that actually produced the run: ``"compiled"`` (the Numba fast path) or
        ``"python"`` (the reference loop, also where the fast path fell back to it).

    Examples
    --------
    >>> import numpy as np
    >>> r = SimulationResult(np.arange(3.0), np.ones((3, 1)), ("a",), ("m",))
    >>> r["a"].shape
    (3,)
    """

    time: np.ndarray
    data: np.ndarray
    labels: tuple[str, ...]
    units: tuple[str, ...]
    config: dict[str, Any] = field(default_factory=dict)
    seed: int | None = None
    status: str = "ok"
    message: str = ""
    engine: str = "python"
    final_weights: dict[str, Any] | None = None  # element weights W at the end, per channel

    def __post_init__(self) -> None:
        self.labels = tuple(self.labels)
        self.units = tuple(self.units)
        if self.data.shape != (self.time.shape[0], len(self.labels)):
            raise ValueError(f"data shape {self.data.shape} does not match time "
                             f"{self.time.shape} and {len(self.labels)} labels")
        if len(set(self.labels)) != len(self.labels):
            raise ValueError(f"duplicate labels in {self.labels}")
        self._index = {k: i for i, k in enumerate(self.labels)}

    def __getitem__(self, label: str) -> np.ndarray:
        try:
            return self.data[:, self._index[label]]
        except KeyError:
            raise KeyError(f"no signal {label!r}; signals are {self.labels}") from None

    def __contains__(self, label: str) -> bool:
        return label in self._index

    def unit(self, label: str) -> str:
        return self.units[self._index[label]]

    def to_dataframe(self):
        """A pandas DataFrame indexed by time, columns named ``label [unit]``-free labels."""
        import pandas as pd

        df = pd.DataFrame(self.data, columns=list(self.labels))
        df.insert(0, "time", self.time)
        df.attrs["units"] = dict(zip(self.labels, self.units, strict=True))
        return df

    def save(self, path: str | os.PathLike) -> Path:
        """Write to a NumPy ``.npz`` (no pickle) with the metadata as JSON; atomically."""
        path = Path(path)
        meta = {"labels": list(self.labels), "units": list(self.units), "config": self.config,
                "seed": self.seed, "status": self.status, "message": self.message,
                "engine": self.engine}
        path.parent.mkdir(parents=True, exist_ok=True)
        from auvtrack.simulation.io import mkstemp_for

        fd, tmp = mkstemp_for(path, prefix=path.name)
        try:
            with os.fdopen(fd, "wb") as fh:
                np.savez(fh, time=self.time, data=self.data,
                         meta=np.array(json.dumps(meta, default=_json_default)))
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        return path

    @classmethod
    def load(cls, path: str | os.PathLike) -> SimulationResult:
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(str(z["meta"]))
            return cls(time=z["time"], data=z["data"], labels=tuple(meta["labels"]),
                       units=tuple(meta["units"]), config=meta["config"], seed=meta["seed"],
                       status=meta["status"], message=meta["message"],
                       engine=meta.get("engine", "python"))

    def write_csv(self, path: str | os.PathLike) -> Path:
        """Time series as CSV with a ``label [unit]`` header; written atomically."""
        from auvtrack.simulation.io import atomic_write_text

        header = ",".join(["time [s]"] + [f"{k} [{u}]" for k, u in zip(self.labels, self.units,
                                                                     strict=True)])
        body = np.column_stack([self.time, self.data])
        import io

        buf = io.StringIO()
        np.savetxt(buf, body, delimiter=",", header=header, comments="", fmt="%.10g")
        return atomic_write_text(path, buf.getvalue())


def _json_default(o: Any) -> Any:
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")
