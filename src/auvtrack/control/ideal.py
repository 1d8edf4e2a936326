"""The ideal compensator: a bound on what any compensator of the inversion error can do.

DI + PD whose compensation is the inversion error itself, measured exactly one controller
period late (noise-free measurements). Used by ``auvtrack budget`` and as the
``ideal-compensator`` row of ``auvtrack compare``: a bound, not a controller one could build
(it knows the waves' phase, for one).
"""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass

import numpy as np

from auvtrack._layout import layout
from auvtrack.control.controllers import DIController, DIState
from auvtrack.vehicles.measurements import MEAS

__all__ = ["IdealCompensator"]

# what the compensator keeps of the last period: the two channel rates (along-track ground
# speed, yaw rate) and the nominal model's accelerations at the actual actuator positions
MEMORY = layout("IdealMemory", "along_rate along_accel_nominal yaw_rate yaw_accel_nominal",
                units="m/s m/s^2 rad/s rad/s^2")


@dataclass(frozen=True)
class IdealCompensator:
    """DI + PD with v_ad = -Delta, Delta measured exactly from the last period.

    Delta_k-1 = (channel rate now - channel rate one period ago) / T - f_bar(y_k-1): the
    channel acceleration the plant actually had over the last period minus what the nominal
    model gives for the state and the *actual* actuator positions (measured shaft speed and
    rudder angle) at its start; the speed channel's rate is the along-track ground speed, the
    heading channel's the yaw rate. With v_ad = -Delta_k-1 the inversion is corrected, one
    period late, for everything the nominal model leaves out: coefficient errors, neglected
    coupling, current and waves. Not for the actuators' lag and limits, which are not an error
    of f_bar (a compensator that tried would chase its own commands). Measurements must be
    noise-free for this to mean anything (the finite difference amplifies noise).
    """

    inner: DIController
    name: str = "ideal-compensator"

    @property
    def output_labels(self) -> tuple[str, ...]:
        return self.inner.output_labels

    @property
    def output_units(self) -> tuple[str, ...]:
        return self.inner.output_units

    @property
    def period(self) -> float:
        return self.inner.period

    def initial_state(self, t0: float, y0: np.ndarray) -> tuple[DIState, np.ndarray | None]:
        st = self.inner.initial_state(t0, y0)
        st.w_s, st.w_psi = np.zeros(1), np.zeros(1)
        return st, None

    def update(self, t: float, y: np.ndarray, state):
        st, prev = state
        i_rate = self.inner.output_labels.index("s_rate_vehicle")
        nom = self.inner.nominal
        if prev is not None:
            # this period's along-track rate, from a throw-away update (the guidance state moves)
            _, _, probe = self.inner.update(t, y, copy.deepcopy(st))
            period = self.inner.period
            delta_s = ((probe[i_rate] - prev[MEMORY.along_rate]) / period
                       - prev[MEMORY.along_accel_nominal])
            delta_p = ((float(y[MEAS.r]) - prev[MEMORY.yaw_rate]) / period
                       - prev[MEMORY.yaw_accel_nominal])
            st = dataclasses.replace(st, w_s=np.array([-delta_s]), w_psi=np.array([-delta_p]))
        cmd, new, out = self.inner.update(t, y, st)
        u, v, r, shaft, rudder = (float(y[i]) for i in (MEAS.u, MEAS.v, MEAS.r, MEAS.shaft_speed,
                                                        MEAS.rudder_angle))
        memory = np.empty(len(MEMORY))
        memory[MEMORY.along_rate] = out[i_rate]
        memory[MEMORY.along_accel_nominal] = nom.speed_accel(u, shaft)
        memory[MEMORY.yaw_rate] = r
        memory[MEMORY.yaw_accel_nominal] = nom.yaw_accel(u, v, r, rudder)
        return cmd, (new, memory), out
