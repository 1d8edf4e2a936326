"""Offline training of the LSSVM element from a data-collection run (paper Sec. 4).

The inversion error is estimated from measurements only: for each channel,
Delta_k = (measured acceleration over [t_k, t_k+1]) - v_ach,k, where the acceleration is the
forward difference of the measured rate (along-track ground speed, or gyro yaw rate) smoothed
with a Savitzky-Golay filter, and v_ach is the pseudo-control the (modified) inversion delivered
in the nominal model.  The target that cancels it is y = -Delta (docs/theory.md, sec. 5).  500 samples
are drawn evenly from the run, split at random (the run's generator) into 300 for training and
200 for testing; (C, sigma) come from ``auvtrack.learning.tune`` (exact leave-one-out) on the
standardised training inputs.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from scipy.signal import savgol_filter

from auvtrack.control.adaptive import INPUT_KINDS, LSSVMElement
from auvtrack.learning import tune
from auvtrack.learning.tuning import default_sigmas

FEATURES = {
    "speed": ("s_vehicle", "s_rate_vehicle", "e_s", "ed_s", "vbar_s"),
    "heading": ("psi_unwrapped", "meas_r", "e_psi", "ed_psi", "vbar_psi"),
}
# "stationary" inputs: cos psi and sin psi of the controller's heading, then FEATURES[ch][1:]
HEADING = "psi_unwrapped"
RATE = {"speed": "s_rate_vehicle", "heading": "meas_r"}
ACHIEVED = {"speed": "vach_s", "heading": "vach_psi"}


class LoggedRun(Protocol):
    """What ``channel_dataset`` reads of a logged run: its sample times and its signals by
    label (``auvtrack.simulation.result.SimulationResult`` is one; the control layer does not
    import the simulation layer)."""

    @property
    def time(self) -> np.ndarray: ...

    def __getitem__(self, label: str) -> np.ndarray: ...


def channel_dataset(result: LoggedRun, channel: str, inputs: str = "stationary",
                    smoothing_window_s: float = 0.6) -> tuple[np.ndarray, np.ndarray]:
    """Inputs x_bar (n, 5 or 6, ``LSSVMElement.features``' order for ``inputs``) and targets
    -Delta (n,) of one channel from a logged run."""
    if channel not in FEATURES:
        raise ValueError(f"channel must be one of {tuple(FEATURES)}, got {channel!r}")
    if inputs not in INPUT_KINDS:
        raise ValueError(f"inputs must be one of {INPUT_KINDS}, got {inputs!r}")
    dt = float(result.time[1] - result.time[0])
    cols = [result[k] for k in FEATURES[channel]]
    if inputs == "stationary":
        psi = result[HEADING]
        cols = [np.cos(psi), np.sin(psi)] + cols[1:]
    x = np.column_stack(cols)[:-1]
    rate = result[RATE[channel]]
    acc = np.diff(rate) / dt
    win = max(5, int(round(smoothing_window_s / dt)) | 1)
    if acc.shape[0] > win:
        acc = savgol_filter(acc, win, 2)
    delta = acc - result[ACHIEVED[channel]][:-1]
    return x, -delta


@dataclass(frozen=True)
class TrainingReport:
    channel: str
    n_train: int
    n_test: int
    C: float
    sigma: float
    train_rmse: float
    test_rmse: float
    target_std: float
    X_train: np.ndarray
    y_train: np.ndarray
    X_test: np.ndarray
    y_test: np.ndarray
    pred_train: np.ndarray
    pred_test: np.ndarray

    def summary(self) -> dict:
        return {"channel": self.channel, "n_train": self.n_train, "n_test": self.n_test,
                "C": self.C, "sigma": self.sigma, "train_rmse": self.train_rmse,
                "test_rmse": self.test_rmse, "target_std": self.target_std}


def train_element(X: np.ndarray, y: np.ndarray, rng: np.random.Generator, channel: str,
                  v_saturation: float, n_train: int = 300, n_test: int = 200,
                  mask: np.ndarray | None = None, inputs: str = "stationary", min_sigma: float = 1.0
                  ) -> tuple[LSSVMElement, TrainingReport, object]:
    """Fit the channel's LSSVM on ``n_train`` samples, test on ``n_test`` held-out ones.

    ``min_sigma`` > 0 keeps the (C, sigma) search to widths of at least that many standard
    deviations of the (standardised) inputs. Why: the samples of one lap are correlated in time,
    so leave-one-out rewards kernels narrow enough to interpolate between neighbouring samples;
    such an element fits the lap it saw but its kernels hardly overlap along the path, and an
    online update at one point then teaches it nothing about the next (on `learning`, seeds
    16 and 18 chose a heading sigma of 0.45 and plateaued at 1.4x the ideal compensator; with
    widths >= 1 they reached 1.0x).
    """
    n_total = n_train + n_test
    idx_all = np.flatnonzero(np.all(np.isfinite(X), axis=1) & np.isfinite(y)
                             & (mask if mask is not None else True))
    if idx_all.shape[0] < n_total:
        raise ValueError(f"the data-collection run gave {idx_all.shape[0]} usable samples for the "
                         f"{channel} channel; {n_total} are needed (n_train + n_test)")
    pick = idx_all[np.round(np.linspace(0, idx_all.shape[0] - 1, n_total)).astype(int)]
    perm = rng.permutation(n_total)
    tr, te = pick[np.sort(perm[:n_train])], pick[np.sort(perm[n_train:])]
    mean = X[tr].mean(axis=0)
    scale = X[tr].std(axis=0)
    scale = np.where(scale > 1e-9, scale, 1.0)
    zs_tr = (X[tr] - mean) / scale
    zs_te = (X[te] - mean) / scale
    sigmas = None
    if min_sigma > 0:
        grid = np.asarray(default_sigmas(zs_tr), dtype=float)
        sigmas = grid[grid >= min_sigma] if np.any(grid >= min_sigma) else np.array([min_sigma])
    model, _table = tune(zs_tr, y[tr], sigmas=sigmas)
    p_tr, p_te = model.predict(zs_tr), model.predict(zs_te)
    element = LSSVMElement.from_lssvr(model, mean, scale, v_saturation, inputs)
    rep = TrainingReport(channel=channel, n_train=n_train, n_test=n_test, C=float(model.C),
                         sigma=float(model.sigma),
                         train_rmse=float(np.sqrt(np.mean((p_tr - y[tr]) ** 2))),
                         test_rmse=float(np.sqrt(np.mean((p_te - y[te]) ** 2))),
                         target_std=float(np.std(y[te])), X_train=X[tr], y_train=y[tr],
                         X_test=X[te], y_test=y[te], pred_train=p_tr, pred_test=p_te)
    return element, rep, model
