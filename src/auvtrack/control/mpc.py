"""Nonlinear model predictive control (NMPC) of the horizontal plane with CasADi: multiple
shooting, a Gauss-Newton real-time iteration per sample (or SQP / IPOPT to convergence),
warm-started from the last plan.

Prediction model
    The scenario's *nominal* vehicle (:func:`nominal_vehicle`: the true coefficients with
    ``controller.model_errors``) in the plant's own equations: surge, sway and yaw on the
    velocity through the water, the current in the kinematics, the first-order shaft lag, the
    rudder servo. :func:`vehicle_rhs` writes :func:`auvtrack.vehicles.remus100.dynamics_kernel`
    once more, as a CasADi expression of the vehicle record, because the optimiser needs its
    derivatives (tests/control/test_mpc.py checks it against the compiled kernel at random
    states). Inside the optimal control problem the servo's clips would leave kinks no
    optimiser converges on, so there the decision is the rudder *rate*, bounded by the rate
    limit, the rudder angle a state bounded by the stops, and :func:`servo_command` turns the
    planned motion into the servo's command (its first-order lag inverted over one period).
    Two estimates from the measurements close the loop:

    * the current, V_c = (ground velocity) - R(psi) (u, v), low-pass filtered
      (``current_filter_s``), in the predicted kinematics;
    * offset-free: the model's acceleration error on u', v', r', measured one period late as
      (nu_k - nu_pred,k) / T, nu_pred,k the model's prediction from the previous measurement
      under the command applied since, low-pass filtered (``disturbance_filter_s``; 0: raw)
      and held over the horizon.

Optimal control problem (N = horizon_s / step_s intervals of h = step_s, RK4 inside each)
    min  sum_{j=1..N} h [ w_along e_along,j^2 + w_cross e_cross,j^2 + w_vel |v_g,j - v_d,j|^2
                          + w_psi f_j (1 - cos(psi_j - psi_d,j)) ]   (node N x terminal_weight)
         + sum_{j=0..N-1} h [ w_n ((n_cmd,j - n_j) / (100 rad/s T_shaft))^2 + w_r rate_j^2 ]
    s.t. x_0 = x(t), x_{j+1} = F(x_j, u_j), |n_cmd| <= n_max, |rate| <= R, |delta| <= delta_max

    e_along, e_cross the position error along and across the planned heading psi_d at the
    node's time (the trajectory sampled over the horizon), v_g the predicted ground velocity,
    v_d the planned one, and f_j the guidance's fade of the planned speed (0 below
    ``controller.guidance.fade_start_m_s``, 1 above ``fade_speed_m_s``): the heading is held
    to the path only where the rudder has authority. Every residual belongs to one stage, so
    the Gauss-Newton Hessian is block diagonal and the QP (HPIPM) is solved by a Riccati
    recursion.

Timing (the loop's zero-order hold)
    Each sample solves from the measured state and applies the first command. With
    ``computation_delay`` the command computed at t_k is applied at t_{k+1}: the problem
    starts from the model's prediction of x(t_{k+1}) under the command already on its way.
    A solve that fails keeps the last plan, shifted, and is counted; one longer than the
    controller period is counted as an overrun (with ``discard_late`` its result is dropped as
    well, which makes a run depend on the machine's speed; off by default, so that a run is
    reproducible bit for bit except the logged solve times ``mpc_solve_ms``).

CasADi is an optional dependency (``pip install "auvtrack[mpc]"``), imported when a controller
is built. The solver is built once per problem structure and process: the vehicle's
coefficients, the weights, the estimates and the references are parameters of one NLP, so a
campaign's runs share it whatever they draw.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, fields, replace
from functools import lru_cache
from typing import Any, NamedTuple

import numpy as np

from auvtrack._layout import layout, units
from auvtrack.control.nominal import ModelErrors, nominal_vehicle  # noqa: F401 (re-exported)
from auvtrack.environment.current import CURRENT
from auvtrack.guidance.outer_loop import GuidanceParams
from auvtrack.guidance.trajectory import TRAJ, Trajectory
from auvtrack.vehicles.measurements import MEAS
from auvtrack.vehicles.remus100 import STATE, Remus100Params, VehicleRecord

#: the vehicle record's fields, in the order of the NLP's coefficient parameters
VEHICLE_FIELDS = VehicleRecord._fields
SHAFT_SCALE = 100.0  # [rad/s]: the shaft speed's unit inside the NLP (the rest are O(1) in SI)
X_SCALE = np.array([1.0, 1.0, 1.0, 1.0, 1.0, 1.0, SHAFT_SCALE, 1.0])
U_SCALE = np.array([SHAFT_SCALE, 1.0])
MAX_RK4_STEP_S = 0.1  # longest RK4 step inside a shooting interval [s]
WEIGHTS = ("along_weight", "cross_weight", "velocity_weight", "heading_weight",
           "shaft_accel_weight", "rudder_rate_weight", "terminal_weight")
W = layout("MPCWeights", WEIGHTS)
SOLVERS = ("sqp", "ipopt")
#: the reference's rows per node: the planned position, heading (cos, sin), ground velocity and
#: the square root of the guidance's speed fade
NODE = layout("MPCNodeReference", "north east cos_heading sin_heading vel_north vel_east "
              "sqrt_fade s accel yaw_rate yaw_accel heading",
              units="m m - - m/s m/s - m m/s^2 rad/s rad/s^2 rad")
N_REF = len(NODE)
#: the NLP's controls per interval: the shaft-speed command (per SHAFT_SCALE), the rudder rate
CTRL = layout("MPCControl", "shaft_cmd rudder_rate", units="- rad/s")
#: the weights' slots in the NLP's parameters (``WEIGHTS`` order)

#: the controller's logged outputs (``mpc_solve_ms`` is wall-clock time: the one logged signal
#: a rerun does not reproduce)
OUT = layout("MPCOutput", "mpc_solve_ms mpc_solve_cpu_ms mpc_status mpc_iterations mpc_cost "
             "dist_u dist_v dist_r current_north_est current_east_est north_ref east_ref",
             units="ms ms - - - m/s^2 m/s^2 rad/s^2 m/s m/s m m")
MPC_OUTPUT_LABELS, MPC_OUTPUT_UNITS = OUT._fields, units(OUT)
#: ``mpc_status`` codes: converged, the iterate used without convergence (the iteration limit
#: with the dynamics satisfied, or a real-time iteration), failed (the previous plan flown)
CONVERGED, UNCONVERGED, FAILED = 0, 1, 2


def _check(name: str, value, *, positive=False, nonneg=False, integer=False) -> None:
    bad = isinstance(value, bool) or not isinstance(value, (int, float)) \
        or not math.isfinite(value)
    if integer:
        bad = bad or not isinstance(value, int)
    if bad or (positive and value <= 0) or (nonneg and value < 0):
        what = "an integer" if integer else "a finite number"
        cond = " > 0" if positive else " >= 0" if nonneg else ""
        raise ValueError(f"controller.mpc.{name} must be {what}{cond}, got {value!r}")


@dataclass(frozen=True)
class MPCParams:
    """Settings of the NMPC (the ``[controller.mpc]`` scenario section; defaults here).

    Attributes
    ----------
    horizon_s, step_s : float
        Prediction horizon and shooting interval [s] (N = round(horizon_s / step_s) intervals,
        RK4 steps of at most 0.1 s inside each).
    along_weight, cross_weight : float
        Position error along / across the planned heading [1/(m^2 s)].
    velocity_weight : float
        Ground-velocity error against the plan [1/((m/s)^2 s)].
    heading_weight : float
        (1 - cos(psi - psi_d)) against the path heading [1/s], times the guidance's fade of
        the planned speed.
    shaft_accel_weight : float
        Shaft acceleration, (n_cmd - n) / T_shaft per 100 rad/s, squared [s].
    rudder_rate_weight : float
        Rudder rate [rad/s] squared [s].
    terminal_weight : float
        The last node's stage cost multiplier.
    sway_yaw_coupling : bool
        The prediction model's yaw equation sees the sway velocity (N_uv, N_v|v|, N_vdot, with
        the declared errors) even where ``controller.model_errors.sway_yaw_coupling`` is false:
        that flag describes the DI controller's one-degree-of-freedom heading model, and a
        three-degree-of-freedom model without the Munk moment mispredicts every turn
        (:func:`nominal_vehicle`). False: neglected, as the DI's model neglects it.
    disturbance_estimate : bool
        Offset-free: the model's acceleration error on u', v', r', one period late.
    disturbance_filter_s, current_filter_s : float
        Time constants of the disturbance and current estimates [s] (0: unfiltered).
    computation_delay : bool
        Apply each command one period after the measurement it was computed from.
    solver : str
        ``"sqp"``: Gauss-Newton SQP (CasADi's ``sqpmethod``, the HPIPM QP solver on the
        problem's stage structure); ``"ipopt"``: IPOPT with the exact Hessian.
    real_time_iteration : bool
        One SQP iteration per sample (the real-time iteration; ``solver = "sqp"`` only).
    max_iter : int
        The solver's iteration limit per sample.
    tolerance : float
        The solver's convergence tolerance.
    discard_late : bool
        Drop a solve that took longer than the controller period (keep the previous plan).

    Examples
    --------
    >>> MPCParams().horizon_s, MPCParams().intervals, MPCParams(horizon_s=3.0).intervals
    (6.0, 30, 15)
    >>> MPCParams(step_s=0.0)
    Traceback (most recent call last):
    ...
    ValueError: controller.mpc.step_s must be a finite number > 0, got 0.0
    """

    horizon_s: float = 6.0
    step_s: float = 0.2
    along_weight: float = 10.0
    cross_weight: float = 10.0
    velocity_weight: float = 5.0
    heading_weight: float = 10.0
    shaft_accel_weight: float = 0.001
    rudder_rate_weight: float = 0.001
    terminal_weight: float = 5.0
    sway_yaw_coupling: bool = True
    disturbance_estimate: bool = True
    disturbance_filter_s: float = 2.0
    current_filter_s: float = 3.0
    computation_delay: bool = False
    solver: str = "sqp"
    real_time_iteration: bool = True
    max_iter: int = 30
    tolerance: float = 1e-4
    discard_late: bool = False

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name == "solver":
                if v not in SOLVERS:
                    raise ValueError(f"controller.mpc.solver must be one of "
                                     f"{', '.join(SOLVERS)}, got {v!r}")
            elif f.type in ("bool", bool):
                if not isinstance(v, bool):
                    raise ValueError(f"controller.mpc.{f.name} must be true or false, got {v!r}")
            elif f.name == "max_iter":
                _check(f.name, v, positive=True, integer=True)
            elif f.name in ("horizon_s", "step_s", "tolerance"):
                _check(f.name, v, positive=True)
            else:
                _check(f.name, v, nonneg=True)
        if self.step_s > self.horizon_s:
            raise ValueError(f"controller.mpc.step_s={self.step_s} must not exceed "
                             f"controller.mpc.horizon_s={self.horizon_s}")
        if not 1 <= self.intervals <= 500:
            raise ValueError(f"controller.mpc.horizon_s / step_s = {self.intervals} intervals; "
                             "expected 1 to 500")
        if self.real_time_iteration and self.solver != "sqp":
            raise ValueError("controller.mpc.real_time_iteration needs solver = \"sqp\", got "
                             f"solver = {self.solver!r}")

    @property
    def intervals(self) -> int:
        """N, the number of shooting intervals."""
        return max(1, round(self.horizon_s / self.step_s))

    @property
    def iterations(self) -> int:
        """The iteration limit the solver gets (1 for the real-time iteration)."""
        return 1 if self.real_time_iteration else self.max_iter

    def weights(self) -> np.ndarray:
        """The square roots of the weights, in the NLP's order (``WEIGHTS``: the NLP is a sum
        of squared residuals)."""
        return np.sqrt(np.array([float(getattr(self, k)) for k in WEIGHTS]))


@dataclass(frozen=True)
class MPCElementParams:
    """The learning element inside the NMPC (``lssvm-mpc``; the ``[controller.mpc_element]``
    scenario section; defaults here).

    The element (:class:`ModelErrorElement`) predicts what the NMPC's own model gets wrong:
    the one-period acceleration error (nu_{k+1} - nu_pred,k) / T on (u', v', r') the
    offset-free estimate measures, from the NMPC's own state (u, v, r, rudder, shaft). It is
    fitted offline on the scenario's data-collection run flown by ``nmpc`` with a dither on its
    commands (a random level, uniform within +/- the amplitudes, held ``dither_hold_s``): on a
    flight that only follows the plan the regressors are collinear and the optimiser exploits
    where a fit is wrong. ``lssvm-mpc`` then adapts the weights online by recursive least
    squares on the same error (forgetting factor, covariance trace bounded); ``lssvm-mpc-frozen``
    keeps the offline ones.

    Attributes
    ----------
    basis : str
        ``"physical"``: the 8 ``PHYSICAL_TERMS`` (u|u|, v|v|, r|r|, uv, ur, vr, u^2 delta,
        n|n|) per acceleration; ``"rbf"``: a fixed-size LSSVM (bias + ``centres`` Gaussian
        kernels of width ``sigma`` on the standardised inputs), about 3x the solve time.
    centres : int
        Kernel centres of ``"rbf"`` (farthest-point sampling of the training inputs).
    sigma : float
        Kernel width of ``"rbf"`` (in standard deviations of the inputs).
    ridge : float
        Ridge of the offline least squares, per sample: the fit minimises the mean squared
        error plus ``ridge`` |W|^2 (on a circle the regressors are nearly collinear even with
        the dither; 1e-4 per sample let the optimiser find diverging plans on ``paper``).
    initial_weights : str
        ``"offline"``: ``lssvm-mpc`` starts from the offline fit; ``"zero"``: from zero weights
        (no data-collection run; ``"physical"`` only).
    forgetting : float
        The identifier's forgetting factor lambda (0 < lambda <= 1).
    initial_covariance : float
        P_0 = this x identity when the identifier starts from zero weights; from the offline
        weights it starts from the offline fit's own covariance (Phi^T Phi + ridge n I)^-1, so
        that the online law continues the offline least squares (weighting each new sample as
        one of the collection run's).
    trace_max : float
        The covariance is scaled down whenever its trace exceeds this (no wind-up, and so no
        drift, in directions the flight does not excite).
    dither_rudder_deg, dither_shaft_rad_s, dither_hold_s : float
        The data-collection run's dither.
    smoothing_samples : int
        The offline targets are smoothed by a centred moving average of this many samples (the
        raw one-period error is mostly measurement noise / T).
    skip_s : float
        The data-collection run's first seconds, left out of the fit (the start-up).

    Examples
    --------
    >>> MPCElementParams().basis, MPCElementParams(forgetting=0.99).forgetting
    ('physical', 0.99)
    >>> MPCElementParams(forgetting=1.5)
    Traceback (most recent call last):
    ...
    ValueError: controller.mpc_element.forgetting must be in (0, 1], got 1.5
    """

    basis: str = "physical"
    centres: int = 10
    sigma: float = 2.0
    ridge: float = 0.02
    initial_weights: str = "offline"
    forgetting: float = 0.999
    initial_covariance: float = 10.0
    trace_max: float = 1.0
    dither_rudder_deg: float = 10.0
    dither_shaft_rad_s: float = 50.0
    dither_hold_s: float = 1.0
    smoothing_samples: int = 10
    skip_s: float = 5.0

    def __post_init__(self) -> None:
        pre = "controller.mpc_element."
        if self.basis not in BASES:
            raise ValueError(f"{pre}basis must be one of {', '.join(BASES)}, got {self.basis!r}")
        if self.initial_weights not in ("offline", "zero"):
            raise ValueError(f"{pre}initial_weights must be 'offline' or 'zero', got "
                             f"{self.initial_weights!r}")
        if self.initial_weights == "zero" and self.basis != "physical":
            raise ValueError(f"{pre}initial_weights='zero' needs basis='physical' (the rbf "
                             "basis's centres come from the offline data), got basis="
                             f"{self.basis!r}")
        f = self.forgetting
        if isinstance(f, bool) or not isinstance(f, (int, float)) or not 0 < f <= 1:
            raise ValueError(f"{pre}forgetting must be in (0, 1], got {f!r}")
        for k in ("centres", "smoothing_samples"):
            v = getattr(self, k)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"{pre}{k} must be an integer >= 1, got {v!r}")
        for k in ("sigma", "initial_covariance", "trace_max"):
            v = getattr(self, k)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (
                    math.isfinite(v) and v > 0):
                raise ValueError(f"{pre}{k} must be a finite number > 0, got {v!r}")
        for k in ("ridge", "dither_rudder_deg", "dither_shaft_rad_s", "dither_hold_s", "skip_s"):
            v = getattr(self, k)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (
                    math.isfinite(v) and v >= 0):
                raise ValueError(f"{pre}{k} must be a finite number >= 0, got {v!r}")

    @property
    def needs_collection(self) -> bool:
        """Whether ``lssvm-mpc`` needs the data-collection run (``lssvm-mpc-frozen`` always
        does)."""
        return self.initial_weights == "offline"


def rls_step(w: np.ndarray, p: np.ndarray, phi: np.ndarray, err: np.ndarray,
             forgetting: float, trace_max: float) -> tuple[np.ndarray, np.ndarray]:
    """One step of recursive least squares with forgetting for err ~ W^T phi (W (n, 3), one
    covariance P (n, n) shared by the three outputs), P scaled down to ``trace_max``.

    Examples
    --------
    >>> w, p = np.zeros((2, 3)), 1e8 * np.eye(2)
    >>> for phi in ([1.0, 0.0], [0.0, 1.0], [1.0, 1.0]) * 20:
    ...     w, p = rls_step(w, p, np.array(phi), np.array(phi) @ [[1, 2, 3], [4, 5, 6]], 1.0,
    ...                     1e9)  # lambda = 1: least squares
    >>> np.round(w, 6).tolist()
    [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]
    """
    pp = p @ phi
    k = pp / (forgetting + phi @ pp)
    w = w + np.outer(k, err - phi @ w)
    p = (p - np.outer(k, pp)) / forgetting
    tr = float(np.trace(p))
    if tr > trace_max:
        p = p * (trace_max / tr)
    return w, p


def vehicle_vector(rec: VehicleRecord) -> np.ndarray:
    """The record's values in ``VEHICLE_FIELDS`` order (the NLP's coefficient parameters)."""
    return np.array([float(getattr(rec, f)) for f in VEHICLE_FIELDS])


def require_casadi():
    """The ``casadi`` module, or :class:`auvtrack._optional.MissingExtraError` naming the
    ``mpc`` extra (the command line prints it as one ``error:`` line)."""
    from auvtrack._optional import require

    return require("casadi", "mpc", "the nmpc controller")


_casadi = require_casadi


def vehicle_rhs(ca, x, cmd, vp, current, accel, rudder: str = "servo"):
    """x' (8,) of the plant as a CasADi expression: the equations of
    :func:`auvtrack.vehicles.remus100.dynamics_kernel` on the coefficient vector ``vp``
    (``VEHICLE_FIELDS`` order), the current (north, east) [m/s] and an acceleration
    ``accel`` (u', v', r') added to the rigid body's (the disturbance estimate).

    ``rudder = "servo"`` is the plant exactly: ``cmd`` the shaft-speed and rudder-angle
    commands, clipped to their limits, the rate-limited first-order servo. The optimiser
    cannot converge on the clips' kinks, so the NLP uses ``rudder = "rate"``: ``cmd[1]`` is the
    rudder rate [rad/s] itself and the commands are not clipped (the NLP's bounds hold the
    shaft command, the rudder rate and the rudder angle within their limits, where the clips
    do nothing); :func:`servo_command` turns the planned rudder motion into the servo's
    command.
    """
    c = {name: vp[i] for i, name in enumerate(VEHICLE_FIELDS)}
    psi, u, v, r = x[STATE.psi], x[STATE.u], x[STATE.v], x[STATE.r]
    n, delta = x[STATE.shaft_speed], x[STATE.rudder_angle]
    fabs = ca.fabs
    sc = c["fin_scale"]
    fx = (c["m"] * v * r + c["x_uu"] * u * fabs(u) + c["x_vr"] * v * r + c["x_rr"] * r * r
          + c["kt"] * n * fabs(n))
    fy = (-c["m"] * u * r + c["y_vv"] * v * fabs(v) + c["y_rr"] * r * fabs(r) + c["y_uv"] * u * v
          + c["y_ur"] * u * r + sc * c["y_uudr"] * u * u * delta)
    fn = (c["n_vv"] * v * fabs(v) + c["n_rr"] * r * fabs(r) + c["n_uv"] * u * v
          + c["n_ur"] * u * r + sc * c["n_uudr"] * u * u * delta)
    cpsi, spsi = ca.cos(psi), ca.sin(psi)
    if rudder == "servo":
        rate = c["rudder_rate"]
        n_cmd = ca.fmin(ca.fmax(cmd[0], -c["n_max"]), c["n_max"])
        d_cmd = ca.fmin(ca.fmax(cmd[1], -c["rudder_limit"]), c["rudder_limit"])
        d_rate = ca.fmin(ca.fmax((d_cmd - delta) / c["t_rudder"], -rate), rate)
    elif rudder == "rate":
        n_cmd, d_rate = cmd[0], cmd[1]
    else:
        raise ValueError(f"rudder must be 'servo' or 'rate', got {rudder!r}")
    return ca.vertcat(
        cpsi * u - spsi * v + current[CURRENT.north],
        spsi * u + cpsi * v + current[CURRENT.east],
        r,
        fx / c["m11"] + accel[0],
        (c["m33"] * fy - c["m23"] * fn) / c["det"] + accel[1],
        (c["m22"] * fn - c["m32"] * fy) / c["det"] + accel[2],
        (n_cmd - n) / c["t_shaft"],
        d_rate)


def rhs_function(rudder: str = "servo"):
    """The CasADi function ``f(x[8], cmd[2], vp[27], current[2], accel[3]) -> x'[8]`` of
    :func:`vehicle_rhs` (one per process and ``rudder``)."""
    return _rhs_function(len(VEHICLE_FIELDS), rudder)


@lru_cache(maxsize=4)
def _rhs_function(n_coef: int, rudder: str):
    ca = _casadi()
    x, cmd, vp = ca.SX.sym("x", 8), ca.SX.sym("cmd", 2), ca.SX.sym("vp", n_coef)
    cur, acc = ca.SX.sym("current", 2), ca.SX.sym("accel", 3)
    return ca.Function("vehicle_rhs", [x, cmd, vp, cur, acc],
                       [vehicle_rhs(ca, x, cmd, vp, cur, acc, rudder)])


def servo_command(delta0: float, target: float, period: float, rec: VehicleRecord) -> float:
    """The rudder-angle command that takes the plant's servo (rate-limited first order,
    ``dynamics_kernel``) from ``delta0`` to ``target`` [rad] in ``period`` [s], clipped to
    the rudder limit; the command held, the servo reaches sign(d) min(|d|, R T) at most
    (R the rate limit, T the period).

    Unclipped, delta(T) = d + (delta0 - d) e^(-T/T_r); where that needs a rate above R, the
    servo runs at R until d - delta = R T_r, then relaxes: delta(T) = d - R T_r
    e^(-(T + T_r - (d - delta0)/R)/T_r), solved for d by bisection (monotone in d).

    Examples
    --------
    >>> rec = Remus100Params.paper_fins().record
    >>> d = servo_command(0.0, 0.01, 0.05, rec)  # a small step: the lag inverted exactly
    >>> round(d + (0.0 - d) * math.exp(-0.05 / rec.t_rudder), 12)
    0.01
    """
    tr, rate = rec.t_rudder, rec.rudder_rate
    step = target - delta0
    a, s = abs(step), (1.0 if step >= 0 else -1.0)
    a = min(a, rate * period)
    k = 1.0 - math.exp(-period / tr)
    d = a / k
    if d > rate * tr:  # the rate limit binds at first
        lo, hi = rate * tr, rate * (period + tr)
        for _ in range(50):
            d = 0.5 * (lo + hi)
            reached = d - rate * tr * math.exp(-(period + tr - d / rate) / tr)
            lo, hi = (d, hi) if reached < a else (lo, d)
        d = hi
    return min(max(delta0 + s * d, -rec.rudder_limit), rec.rudder_limit)


def _rk4(f, x, u, h: float, steps: int):
    for _ in range(steps):
        k1 = f(x, u)
        k2 = f(x + 0.5 * h * k1, u)
        k3 = f(x + 0.5 * h * k2, u)
        k4 = f(x + h * k3, u)
        x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


class _Problem(NamedTuple):
    """A built NLP and its layout (one per structure and process, :func:`_problem`)."""

    solver: Any
    step: Any  # x(t + period) = step(x, cmd, vp, current, accel)
    n: int  # intervals
    h: float  # interval [s]
    nx_var: int  # number of decision variables
    n_par: int
    rti: bool


def _stage_residuals(ca, xk, ref, cur, w, scale):
    """The stage cost's residuals at one node (their squares sum to the stage cost; ``w``
    the square roots of the weights, ``ref[6]`` that of the fade)."""
    dn, de = xk[STATE.x_n] - ref[NODE.north], xk[STATE.y_e] - ref[NODE.east]
    cd, sd = ref[NODE.cos_heading], ref[NODE.sin_heading]
    cpsi, spsi = ca.cos(xk[STATE.psi]), ca.sin(xk[STATE.psi])
    u, v = xk[STATE.u], xk[STATE.v]
    vgn = cpsi * u - spsi * v + cur[CURRENT.north] - ref[NODE.vel_north]
    vge = spsi * u + cpsi * v + cur[CURRENT.east] - ref[NODE.vel_east]
    # |(cos psi, sin psi) - (cos psi_d, sin psi_d)|^2 = 2 (1 - cos(psi - psi_d))
    wh = scale * w[W.heading_weight] * ref[NODE.sqrt_fade] / math.sqrt(2.0)
    return ca.vertcat(scale * w[W.along_weight] * (dn * cd + de * sd),
                      scale * w[W.cross_weight] * (-dn * sd + de * cd),
                      scale * w[W.velocity_weight] * vgn, scale * w[W.velocity_weight] * vge,
                      wh * (cpsi - cd), wh * (spsi - sd))


#: the model-error element's inputs (``lssvm-mpc``): the NMPC's own state, the shaft speed
#: per ``SHAFT_SCALE``
ELEMENT_IN = layout("MPCElementInput", "u v r rudder_angle shaft_speed",
                    units="m/s m/s rad/s rad 100rad/s")
ELEMENT_STATES = np.array([getattr(STATE, f) for f in ELEMENT_IN._fields])
ELEMENT_SCALE = np.array([SHAFT_SCALE if f == "shaft_speed" else 1.0 for f in ELEMENT_IN._fields])
#: the physical basis: the terms of the surge, sway and yaw equations (zero at rest)
PHYSICAL_TERMS = ("u|u|", "v|v|", "r|r|", "u v", "u r", "v r", "u^2 delta", "n|n|")
BASES = ("physical", "rbf")
#: the element's logged outputs: its accelerations at the measured state, the change of its
#: weights from the offline ones, the trace of the identifier's covariance (0: frozen), and the
#: model's one-period acceleration error the identifier learns from (0 before it is measured)
COMP_OUT = layout("MPCElementOutput", "element_u element_v element_r element_w_change p_trace "
                  "model_error_u model_error_v model_error_r",
                  units="m/s^2 m/s^2 rad/s^2 - - m/s^2 m/s^2 rad/s^2")
COMP_UNITS = units(COMP_OUT)


def element_inputs(x):
    """The element's input z (``ELEMENT_IN``) of a plant state (``STATE``): numpy or CasADi."""
    return [x[i] / s for i, s in zip(ELEMENT_STATES, ELEMENT_SCALE, strict=True)]


def element_features(ops, z, basis: str, centres=None, mean=None, scale=None, inv2s2=None):
    """phi(z), the element's features, written once for numpy (``ops = NUMPY_OPS``) and CasADi
    (``ops`` the ``casadi`` module): ``"physical"``, the 8 ``PHYSICAL_TERMS``;
    ``"rbf"``, a fixed-size LSSVM's primal features [1, exp(-||c_i - (z - mean) / scale||^2
    inv2s2)] over the N columns c_i of ``centres`` (d, N), inv2s2 = 1 / (2 sigma^2).

    Examples
    --------
    >>> z = element_inputs(np.array([0, 0, 0, 1.5, 0.1, -0.2, 120.0, 0.05]))  # STATE order
    >>> np.round(element_features(NUMPY_OPS, z, "physical"), 4).tolist()
    [2.25, 0.01, -0.04, 0.15, -0.3, -0.02, 0.1125, 1.44]
    """
    if basis == "physical":
        u, v, r, d, n = z
        f = ops.fabs
        return ops.vertcat(u * f(u), v * f(v), r * f(r), u * v, u * r, v * r, u * u * d, n * f(n))
    if basis != "rbf":
        raise ValueError(f"controller.mpc_element.basis must be one of {', '.join(BASES)}, got "
                         f"{basis!r}")
    terms = [1.0]
    zs = [(z[j] - mean[j]) / scale[j] for j in range(len(z))]
    for i in range(centres.shape[1]):
        d2 = sum((centres[j, i] - zs[j]) ** 2 for j in range(len(z)))
        terms.append(ops.exp(-inv2s2 * d2))
    return ops.vertcat(*terms)


class _NumpyOps:
    """The few operations :func:`element_features` needs, on floats."""

    fabs = staticmethod(abs)
    exp = staticmethod(math.exp)

    @staticmethod
    def vertcat(*terms):
        return np.array([float(t) for t in terms])


NUMPY_OPS = _NumpyOps()


@dataclass(frozen=True)
class ModelErrorElement:
    """The learning element inside the NMPC (``lssvm-mpc``): an acceleration W^T phi(z) added
    to the prediction model's (u', v', r') at every shooting interval, z the NMPC's own state
    (``ELEMENT_IN``), phi :func:`element_features`.

    ``weights0`` (n_features, 3) the offline weights; ``covariance0`` (n_features, n_features)
    the offline fit's (Phi^T Phi + ridge n I)^-1, from which the online identifier continues
    (None: no fit); ``centres`` (d, N), ``mean``, ``scale`` and ``sigma`` the ``"rbf"``
    basis's (unused by ``"physical"``).

    Examples
    --------
    >>> el = ModelErrorElement.zero()
    >>> el.n_features, el.accel(np.array([0, 0, 0, 1.5, 0, 0, 0, 100.0])).tolist()
    (8, [0.0, 0.0, 0.0])
    """

    basis: str = "physical"
    weights0: np.ndarray = None  # type: ignore[assignment]
    centres: np.ndarray = None  # type: ignore[assignment]
    mean: np.ndarray = None  # type: ignore[assignment]
    scale: np.ndarray = None  # type: ignore[assignment]
    sigma: float = 1.0
    covariance0: np.ndarray | None = None

    def __post_init__(self) -> None:
        d = len(ELEMENT_IN)
        if self.basis not in BASES:
            raise ValueError(f"controller.mpc_element.basis must be one of {', '.join(BASES)}, "
                             f"got {self.basis!r}")
        if self.centres is None:
            object.__setattr__(self, "centres", np.zeros((d, 0)))
        for k, default in (("mean", np.zeros(d)), ("scale", np.ones(d))):
            if getattr(self, k) is None:
                object.__setattr__(self, k, default)
        if self.weights0 is None:
            object.__setattr__(self, "weights0", np.zeros((self.n_features, 3)))
        w = np.asarray(self.weights0, dtype=float)
        if w.shape != (self.n_features, 3):
            raise ValueError(f"weights0 must have shape ({self.n_features}, 3), got {w.shape}")
        object.__setattr__(self, "weights0", w)

    @classmethod
    def zero(cls, basis: str = "physical") -> ModelErrorElement:
        """The physical-basis element with zero weights (the NMPC's model unchanged)."""
        return cls(basis)

    @property
    def n_centres(self) -> int:
        return 0 if self.basis == "physical" else int(self.centres.shape[1])

    @property
    def n_features(self) -> int:
        return len(PHYSICAL_TERMS) if self.basis == "physical" else 1 + self.n_centres

    @property
    def structure(self) -> tuple[str, int]:
        """What fixes the NLP: the basis and its number of centres."""
        return (self.basis, self.n_centres)

    @property
    def inv2s2(self) -> float:
        return 1.0 / (2.0 * self.sigma**2)

    def features(self, x: np.ndarray) -> np.ndarray:
        """phi at a plant state (8,)."""
        return element_features(NUMPY_OPS, element_inputs(np.asarray(x, dtype=float)),
                                self.basis, self.centres, self.mean, self.scale, self.inv2s2)

    def features_of_inputs(self, z) -> np.ndarray:
        """phi at an element input z (``ELEMENT_IN``)."""
        return element_features(NUMPY_OPS, list(z), self.basis, self.centres, self.mean,
                                self.scale, self.inv2s2)

    def accel(self, x: np.ndarray, weights: np.ndarray | None = None) -> np.ndarray:
        """(u', v', r') the element adds at a plant state (``weights`` or ``weights0``)."""
        w = self.weights0 if weights is None else weights
        return self.features(x) @ w

    def basis_vector(self) -> np.ndarray:
        """The basis's NLP parameters: vec(centres), mean, scale, 1 / (2 sigma^2) (rbf only)."""
        if self.basis == "physical":
            return np.zeros(0)
        return np.concatenate([self.centres.reshape(-1, order="F"), self.mean, self.scale,
                               [self.inv2s2]])

    @classmethod
    def fit(cls, Z: np.ndarray, A: np.ndarray, basis: str = "physical", centres: int = 10,
            sigma: float = 2.0, ridge: float = 0.02) -> ModelErrorElement:
        """Ridge least squares of the accelerations ``A`` (n, 3) on phi of the inputs ``Z`` (n,
        d; ``ELEMENT_IN``): min (1/n) sum |A - W^T phi|^2 + ridge |W|^2; ``"rbf"``:
        ``centres`` centres by farthest-point sampling of the standardised inputs
        (deterministic), the bias not regularised.

        Examples
        --------
        >>> rng = np.random.default_rng(0)
        >>> Z = rng.uniform(-1, 1, (200, 5))
        >>> A = np.column_stack([0.3 * Z[:, 0] * abs(Z[:, 0]), -0.1 * Z[:, 3] * Z[:, 0] ** 2,
        ...                      0.2 * Z[:, 1] * Z[:, 2]])
        >>> (np.round(ModelErrorElement.fit(Z, A, ridge=0.0).weights0[[0, 6, 5]], 6) + 0.0).tolist()
        [[0.3, 0.0, 0.0], [0.0, -0.1, 0.0], [0.0, 0.0, 0.2]]
        """
        Z, A = np.asarray(Z, dtype=float), np.asarray(A, dtype=float)
        if Z.ndim != 2 or Z.shape[1] != len(ELEMENT_IN) or A.shape != (Z.shape[0], 3):
            raise ValueError(f"fit needs Z (n, {len(ELEMENT_IN)}) and A (n, 3), got {Z.shape} "
                             f"and {A.shape}")
        if basis == "physical":
            el = cls("physical")
        else:
            mean, scale = Z.mean(0), Z.std(0) + 1e-9
            zs = (Z - mean) / scale
            idx = [0]
            d2 = np.sum((zs - zs[0]) ** 2, 1)
            for _ in range(min(centres, len(zs)) - 1):
                i = int(np.argmax(d2))
                idx.append(i)
                d2 = np.minimum(d2, np.sum((zs - zs[i]) ** 2, 1))
            el = cls("rbf", np.zeros((1 + len(idx), 3)), zs[idx].T.copy(), mean, scale, sigma)
        P = np.array([el.features_of_inputs(z) for z in Z])
        reg = ridge * len(Z) * np.eye(el.n_features)
        if basis == "rbf":
            reg[0, 0] = 0.0
        cov = np.linalg.inv(P.T @ P + reg)
        cov = 0.5 * (cov + cov.T)
        return replace(el, weights0=cov @ (P.T @ A), covariance0=cov)


def _element_parameters(ca, structure: tuple[str, int]):
    """The element's NLP parameters (basis, then W (n_features, 3) column-major) and the
    pieces :func:`element_features` takes."""
    basis, n_c = structure
    d = len(ELEMENT_IN)
    nf = len(PHYSICAL_TERMS) if basis == "physical" else 1 + n_c
    w = ca.SX.sym("element_w", nf, 3)
    if basis == "physical":
        return (None, None, None, None), w, ca.vec(w)
    cen, mean = ca.SX.sym("element_centres", d, n_c), ca.SX.sym("element_mean", d)
    scale, inv = ca.SX.sym("element_scale", d), ca.SX.sym("element_inv2s2")
    return (cen, mean, scale, inv), w, ca.vertcat(ca.vec(cen), mean, scale, inv, ca.vec(w))


def element_function(structure: tuple[str, int]):
    """CasADi ``(x[8], element parameters) -> (u', v', r')`` of the element (its NLP
    expression; tests check it against :meth:`ModelErrorElement.accel`)."""
    return _element_function(*structure)


@lru_cache(maxsize=8)
def _element_function(basis: str, n_c: int):
    ca = _casadi()
    x = ca.SX.sym("x", 8)
    pieces, w, vec = _element_parameters(ca, (basis, n_c))
    phi = element_features(ca, element_inputs(x), basis, *pieces)
    return ca.Function("element", [x, vec], [ca.mtimes(w.T, phi)])


def element_vector(el: ModelErrorElement, weights: np.ndarray) -> np.ndarray:
    """An element's NLP parameter values (:func:`_element_parameters`' order)."""
    return np.concatenate([el.basis_vector(), np.asarray(weights, dtype=float)
                           .reshape(-1, order="F")])


def _nlp(n: int, h: float, element: tuple | None = None):
    """The NLP {x, p, f, g} of N = ``n`` intervals of ``h`` [s] (the module docstring's), and
    its residual vector r (f = r^T r) for the Gauss-Newton Hessian.

    Decision variables, stage by stage (the structure HPIPM's Riccati recursion takes):
    z = (x_0, u_0, x_1, u_1, ..., x_N), x the plant state (shaft speed in units of
    ``SHAFT_SCALE``), u the shaft-speed command (same unit) and the rudder rate [rad/s]
    (``vehicle_rhs(..., rudder="rate")``). Constraints: the intervals' RK4 gaps
    F(x_k, u_k) - x_{k+1} = 0; x_0 is fixed by its bounds. Every residual depends on one
    stage's variables only, so the Gauss-Newton Hessian is block diagonal.
    """
    ca = _casadi()
    n_coef = len(VEHICLE_FIELDS)
    f = _rhs_function(n_coef, "rate")
    xs, us = ca.DM(X_SCALE), ca.DM(U_SCALE)  # physical = scaled * scale
    X = [ca.SX.sym(f"x{k}", 8) for k in range(n + 1)]
    U = [ca.SX.sym(f"u{k}", 2) for k in range(n)]
    vp = ca.SX.sym("vp", n_coef)
    cur = ca.SX.sym("current", 2)
    acc = ca.SX.sym("accel", 3)
    w = ca.SX.sym("w", len(WEIGHTS))
    ref = ca.SX.sym("ref", N_REF, n + 1)
    steps = max(1, math.ceil(h / MAX_RK4_STEP_S - 1e-9))
    t_shaft = vp[VEHICLE_FIELDS.index("t_shaft")]

    extra, w_el, pieces = [], None, None
    if element is not None:  # the model-error element (``lssvm-mpc``): basis, N centres
        pieces, w_el, vec = _element_parameters(ca, element)
        extra = [vec]

    z, g, res = [], [], []
    for k in range(n):
        z += [X[k], U[k]]
        # the element at the interval's start, held over it (as the estimates are)
        a_k = acc if element is None else acc + ca.mtimes(w_el.T, element_features(
            ca, element_inputs(X[k] * xs), element[0], *pieces))

        def fx(x, u, a_k=a_k):
            return f(x, u, vp, cur, a_k)

        g.append(_rk4(fx, X[k] * xs, U[k] * us, h / steps, steps) / xs - X[k + 1])
        # shaft acceleration (per SHAFT_SCALE) and rudder rate, integrated over the interval
        res.append(math.sqrt(h) * ca.vertcat(
            w[W.shaft_accel_weight] * (U[k][CTRL.shaft_cmd] - X[k][STATE.shaft_speed]) / t_shaft,
            w[W.rudder_rate_weight] * U[k][CTRL.rudder_rate]))
        scale = math.sqrt(h) * (w[W.terminal_weight] if k + 1 == n else 1.0)
        res.append(_stage_residuals(ca, X[k + 1] * xs, ref[:, k + 1], cur, w, scale))
    z.append(X[n])
    r = ca.vertcat(*res)
    p = ca.vertcat(vp, cur, acc, w, ca.vec(ref), *extra)
    return {"x": ca.vertcat(*z), "p": p, "f": ca.dot(r, r), "g": ca.vertcat(*g)}, r


def _gauss_newton(ca, nlp, r, triu: bool):
    """The solver's ``hess_lag``: the Gauss-Newton approximation 2 sigma J_r^T J_r (the
    dynamics' curvature left out; positive semi-definite)."""
    z, p = nlp["x"], nlp["p"]
    lam_f = ca.SX.sym("lam_f")
    lam_g = ca.SX.sym("lam_g", nlp["g"].shape[0])
    jr = ca.jacobian(r, z)
    hess = 2.0 * lam_f * ca.mtimes(jr.T, jr)
    if triu:  # IPOPT takes the upper triangle, sqpmethod the whole matrix
        hess = ca.triu(hess)
    return ca.Function("nlp_hess_l", [z, p, lam_f, lam_g], [hess],
                       ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x" if triu else
                                                      "hess_gamma_x_x"])


@lru_cache(maxsize=8)
def _problem(n: int, h: float, period: float, solver_name: str, max_iter: int,
             tol: float, element: tuple | None = None) -> _Problem:
    """The solver of one problem structure (built once per process: the vehicle, the
    weights, the estimates and the references are its parameters; ``element``: the
    model-error element's structure (basis, N centres), its basis and weights parameters
    too)."""
    ca = _casadi()
    nlp, r = _nlp(n, h, element)
    if solver_name == "sqp":
        qp = {"N": n, "nx": [8] * (n + 1), "nu": [2] * n + [0], "ng": [0] * (n + 1),
              "hpipm": {"iter_max": 100, "warm_start": 0}, "error_on_fail": False}
        opts = {"qpsol": "hpipm", "qpsol_options": qp, "hess_lag": _gauss_newton(ca, nlp, r, False),
                "max_iter": max_iter, "tol_pr": tol, "tol_du": tol, "print_header": False,
                "print_iteration": False, "print_status": False, "print_time": False,
                "error_on_fail": False, "expand": True}
        if max_iter == 1:
            opts["max_iter_ls"] = 0  # a real-time iteration takes the full step
        solver = ca.nlpsol("nmpc", "sqpmethod", nlp, opts)
    else:
        opts = {"ipopt": {"print_level": 0, "sb": "yes", "max_iter": max_iter, "tol": tol,
                          # the primal warm start only: the last solution's multipliers,
                          # unshifted, mislead the barrier method
                          "acceptable_tol": max(tol, 1e-4), "warm_start_init_point": "no",
                          "mu_init": 1e-5, "warm_start_bound_push": 1e-6,
                          "warm_start_mult_bound_push": 1e-6},
                "print_time": False, "expand": True, "error_on_fail": False}
        solver = ca.nlpsol("nmpc", "ipopt", nlp, opts)
    # one controller period of the plant's own equations (the disturbance estimate, the
    # delayed start), RK4 at the plant's default step
    f = _rhs_function(len(VEHICLE_FIELDS), "servo")
    xa, ua = ca.SX.sym("x", 8), ca.SX.sym("u", 2)
    vp, cur, acc = ca.SX.sym("vp", len(VEHICLE_FIELDS)), ca.SX.sym("c", 2), ca.SX.sym("a", 3)
    ps = max(1, math.ceil(period / 0.025 - 1e-9))
    step = ca.Function("period_step", [xa, ua, vp, cur, acc],
                       [_rk4(lambda x, u: f(x, u, vp, cur, acc), xa, ua, period / ps, ps)])
    return _Problem(solver=solver, step=step, n=n, h=h, nx_var=int(nlp["x"].shape[0]),
                    n_par=int(nlp["p"].shape[0]), rti=solver_name == "sqp" and max_iter == 1)


@dataclass
class MPCState:
    """What the NMPC carries from sample to sample (owned by the loop)."""

    plan_x: np.ndarray  # (N + 1, 8) the last plan's states, physical units
    plan_u: np.ndarray  # (N, 2) its controls: shaft-speed command, rudder rate
    plan_t: float  # the time of the plan's first node [s]
    lam_g: np.ndarray | None  # the constraints' multipliers (warm start)
    lam_x: np.ndarray | None
    current: np.ndarray  # (2,) estimate [m/s]
    dist: np.ndarray  # (3,) acceleration error estimate (u', v', r')
    last_x: np.ndarray | None  # the previous sample's measured state
    last_cmd: np.ndarray  # the plant command applied since the previous sample
    pending: np.ndarray  # with computation_delay: the plant command to apply next
    weights: np.ndarray | None = None  # the element's weights W (n_features, 3)
    covariance: np.ndarray | None = None  # the identifier's P (n_features, n_features)


#: the plant state's body velocities (u, v, r), the disturbance estimate's slots
_NU = np.array([STATE.u, STATE.v, STATE.r])  # ACC order
#: an acceleration on (u', v', r'): the disturbance estimate, the element's, the model error
ACC = layout("MPCBodyAcceleration", "u v r", units="m/s^2 m/s^2 rad/s^2")
#: the measurement's slots that make the plant state (``STATE`` order)
_STATE_FROM_MEAS = np.array([getattr(MEAS, f) for f in STATE._fields])


def _x_of(y: np.ndarray) -> np.ndarray:
    """The plant state (8,) from a measurement (10,): position, heading, nu, shaft, rudder."""
    return np.asarray(y, dtype=float)[_STATE_FROM_MEAS]


def _current_of(y: np.ndarray) -> np.ndarray:
    """The current (north, east) [m/s]: ground velocity minus the water-relative one."""
    psi, u, v = y[MEAS.psi], y[MEAS.u], y[MEAS.v]
    c, s = math.cos(psi), math.sin(psi)
    return np.array([y[MEAS.vel_north] - (c * u - s * v), y[MEAS.vel_east] - (s * u + c * v)])


class NMPCController:
    """The NMPC of this module's docstring, a controller of the loop's protocol
    (:class:`auvtrack.simulation.loop.Controller`; flown by the Python loop).

    Parameters
    ----------
    trajectory : Trajectory
        The reference, sampled at the horizon's node times.
    vehicle : Remus100Params
        The prediction model (:func:`nominal_vehicle` of the scenario's vehicle).
    params : MPCParams
    period_s : float
        Controller period [s].
    fade_start_m_s, fade_speed_m_s : float
        The guidance's fade of the heading cost with the planned speed [m/s].
    name : str

    Examples
    --------
    >>> from auvtrack.guidance.trajectory import Trajectory
    >>> traj = Trajectory.circle(4.8, (0.0, 4.8), 1.4, 0.2)
    >>> ctrl = NMPCController(traj, Remus100Params.paper_fins(), MPCParams(horizon_s=1.0))
    >>> y0 = np.zeros(10)
    >>> st = ctrl.initial_state(0.0, y0)
    >>> cmd, st, out = ctrl.update(0.0, y0, st)
    >>> bool(cmd[0] > 0), out.shape == (len(ctrl.output_labels),)  # it speeds up
    (True, True)
    """

    output_labels = MPC_OUTPUT_LABELS
    output_units = MPC_OUTPUT_UNITS

    def __init__(self, trajectory: Trajectory, vehicle: Remus100Params,
                 params: MPCParams | None = None, period_s: float = 0.05,
                 fade_start_m_s: float = 0.3, fade_speed_m_s: float = 1.0, name: str = "nmpc",
                 element: ModelErrorElement | None = None,
                 learning: MPCElementParams | None = None):
        require_casadi()
        if not (isinstance(period_s, (int, float)) and math.isfinite(period_s) and period_s > 0):
            raise ValueError(f"period_s must be a finite number > 0, got {period_s!r}")
        self.trajectory = trajectory
        self.vehicle = vehicle
        self.params = params or MPCParams()
        self.period = float(period_s)
        self.fade = (float(fade_start_m_s), float(fade_speed_m_s))
        self.name = name
        p = self.params
        # the model-error element (``lssvm-mpc``), adapted with ``learning`` (None: frozen)
        self.element = element
        self.learning = learning if element is not None else None
        structure = None if element is None else element.structure
        if element is not None:
            self.output_labels = MPC_OUTPUT_LABELS + COMP_OUT._fields
            self.output_units = MPC_OUTPUT_UNITS + COMP_UNITS
        self.problem = _problem(p.intervals, p.horizon_s / p.intervals, self.period, p.solver,
                                p.iterations, p.tolerance, structure)
        rec = self.rec = vehicle.record
        self.vp = vehicle_vector(rec)
        n = self.problem.n
        # bounds, stage by stage (x_k, u_k), then x_N; x_0 is set to the state at each solve
        lo = np.concatenate([np.full(7, -np.inf), [-rec.rudder_limit],
                             [-rec.n_max / SHAFT_SCALE, -rec.rudder_rate]])
        self.lbx = np.concatenate([np.tile(lo, n), lo[:8]])
        self.ubx = -self.lbx
        self.weights = p.weights()
        self.a_current = 1.0 if p.current_filter_s == 0 else min(1.0, self.period /
                                                                  p.current_filter_s)
        self.a_dist = 1.0 if p.disturbance_filter_s == 0 else min(1.0, self.period /
                                                                  p.disturbance_filter_s)

    # ----- the problem's pieces ------------------------------------------------------------
    def references(self, t0: float) -> np.ndarray:
        """(N_REF, N + 1) reference columns at the node times t0 + j h (the fade as its
        square root, as the residuals take it)."""
        pr = self.problem
        rows = self.trajectory.sample(t0 + pr.h * np.arange(pr.n + 1))
        heading, speed = rows[:, TRAJ.heading], rows[:, TRAJ.speed]
        lo, hi = self.fade
        fade = np.clip((speed - lo) / (hi - lo), 0.0, 1.0)
        c, s = np.cos(heading), np.sin(heading)
        cols = {"north": rows[:, TRAJ.north], "east": rows[:, TRAJ.east], "cos_heading": c,
                "sin_heading": s, "vel_north": speed * c, "vel_east": speed * s,
                "sqrt_fade": np.sqrt(fade), "s": rows[:, TRAJ.s], "accel": rows[:, TRAJ.accel],
                "yaw_rate": rows[:, TRAJ.yaw_rate], "yaw_accel": rows[:, TRAJ.yaw_accel],
                "heading": heading}
        return np.vstack([cols[f] for f in NODE._fields])

    def _predict(self, x, cmd, current, dist) -> np.ndarray:
        """The plant model's state one period on from ``x`` under plant command ``cmd``."""
        return np.asarray(self.problem.step(x, cmd, self.vp, current, dist)).reshape(-1)

    def _guess(self, x0: np.ndarray, ref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """A cold-start plan: the reference's positions and heading at the planned speed."""
        pr = self.problem
        X = np.empty((pr.n + 1, 8))
        X[:, STATE.x_n], X[:, STATE.y_e] = ref[NODE.north], ref[NODE.east]
        psi0 = x0[STATE.psi]
        X[:, STATE.psi] = psi0 + np.unwrap(np.arctan2(ref[NODE.sin_heading],
                                                      ref[NODE.cos_heading]) - psi0)
        speed = np.hypot(ref[NODE.vel_north], ref[NODE.vel_east])
        X[:, STATE.u], X[:, STATE.v], X[:, STATE.r] = speed, 0.0, 0.0
        X[:, STATE.shaft_speed] = np.sqrt(-self.rec.x_uu * speed**2 / self.rec.kt)
        X[:, STATE.rudder_angle] = 0.0
        X[0] = x0
        return X, np.column_stack([X[1:, STATE.shaft_speed], np.zeros(pr.n)])

    def _shift(self, st: MPCState, t0: float) -> tuple[np.ndarray, np.ndarray]:
        """The last plan moved to start at t0 (states linear in time, controls held, the end
        held)."""
        pr = self.problem
        tau = (t0 - st.plan_t) / pr.h + np.arange(pr.n + 1)
        idx = np.clip(tau, 0.0, pr.n)
        lo = np.minimum(np.floor(idx).astype(int), pr.n - 1)
        frac = (idx - lo)[:, None]
        X = st.plan_x[lo] * (1 - frac) + st.plan_x[lo + 1] * frac
        ui = np.clip(np.floor(tau[:-1] + 1e-9).astype(int), 0, pr.n - 1)
        return X, st.plan_u[ui].copy()

    def _element_accel(self, x: np.ndarray, weights) -> np.ndarray:
        """The element's (u', v', r') at plant state x (zero without an element)."""
        if self.element is None or weights is None:
            return np.zeros(3)
        return self.element.accel(x, weights)

    def _solve(self, x0, ref, current, dist, X, U, lam_g, lam_x, weights=None):
        pr = self.problem
        n = pr.n
        z0 = np.concatenate([np.column_stack([X[:n] / X_SCALE, U / U_SCALE]).reshape(-1),
                             X[n] / X_SCALE])
        lbx, ubx = self.lbx.copy(), self.ubx.copy()
        lbx[:8] = ubx[:8] = x0 / X_SCALE
        z0 = np.clip(z0, lbx, ubx)
        extra = [] if self.element is None else [element_vector(self.element, weights)]
        p = np.concatenate([self.vp, current, dist, self.weights, ref.T.reshape(-1), *extra])
        args = {"x0": z0, "p": p, "lbx": lbx, "ubx": ubx, "lbg": 0.0, "ubg": 0.0}
        if lam_g is not None:
            args["lam_g0"], args["lam_x0"] = lam_g, lam_x
        t_start = time.perf_counter()
        c_start = time.process_time()
        sol = pr.solver(**args)
        cpu = (time.process_time() - c_start) * 1e3
        ms = (time.perf_counter() - t_start) * 1e3
        stats = pr.solver.stats()
        z = np.asarray(sol["x"]).reshape(-1)
        stages = z[:10 * n].reshape(n, 10)
        Xn = np.vstack([stages[:, :8], z[10 * n:]]) * X_SCALE
        Un = stages[:, 8:] * U_SCALE
        g = np.asarray(sol["g"]).reshape(-1)
        finite = bool(np.all(np.isfinite(z)) and np.all(np.isfinite(g)))
        gap = float(np.max(np.abs(g))) if finite else math.inf
        if stats.get("success", False):
            status = CONVERGED
        else:  # the iterate is used if its gaps are small (a real-time iteration's: finite)
            status = UNCONVERGED if finite and gap < (1.0 if pr.rti else 1e-2) else FAILED
        iters = int(stats.get("iter_count", 0))
        return (status, ms, cpu, iters, float(sol["f"]), Xn, Un,
                np.asarray(sol["lam_g"]).reshape(-1), np.asarray(sol["lam_x"]).reshape(-1))

    def _command(self, X: np.ndarray, U: np.ndarray) -> np.ndarray:
        """The plant command of a plan's first interval: its shaft-speed command and the
        servo command that follows its rudder over one period (:func:`servo_command`)."""
        n_cmd = min(max(U[0, CTRL.shaft_cmd], -self.rec.n_max), self.rec.n_max)
        delta0 = X[0, STATE.rudder_angle]
        target = delta0 + U[0, CTRL.rudder_rate] * self.period
        return np.array([n_cmd, servo_command(delta0, target, self.period, self.rec)])

    # ----- the loop's protocol -------------------------------------------------------------
    def initial_state(self, t0: float, y0: np.ndarray) -> MPCState:
        """Solve to convergence from the first measurement (before the run starts)."""
        y0 = np.asarray(y0, dtype=float)
        x0 = _x_of(y0)
        ok = bool(np.all(np.isfinite(y0)))
        current = _current_of(y0) if ok else np.zeros(2)
        dist = np.zeros(3)
        ref = self.references(t0)
        X, U = self._guess(x0, ref)
        cmd0 = np.array([x0[STATE.shaft_speed], x0[STATE.rudder_angle]])
        weights = cov = None
        if self.element is not None:
            weights = self.element.weights0.copy()
            if self.learning is not None:
                cov = self.element.covariance0
                cov = self.learning.initial_covariance * np.eye(self.element.n_features) \
                    if cov is None else cov.copy()
        st = MPCState(plan_x=X, plan_u=U, plan_t=t0, lam_g=None, lam_x=None, current=current,
                      dist=dist, last_x=None, last_cmd=cmd0, pending=cmd0.copy(),
                      weights=weights, covariance=cov)
        if ok:
            # iterations to convergence from a cold start (a real-time iteration is one)
            for _ in range(30 if self.problem.rti else 3):
                out = self._solve(x0, ref, current, dist, st.plan_x, st.plan_u, st.lam_g,
                                  st.lam_x, weights)
                if out[0] != FAILED:
                    st = replace(st, plan_x=out[5], plan_u=out[6], lam_g=out[7], lam_x=out[8])
                if out[0] == CONVERGED:
                    break
        return st

    def update(self, t: float, y: np.ndarray, state: MPCState):
        p = self.params
        y = np.asarray(y, dtype=float)
        x = _x_of(y)
        ok_meas = bool(np.all(np.isfinite(y)))
        current, dist = state.current.copy(), state.dist.copy()
        weights, cov = state.weights, state.covariance
        model_err = np.zeros(3)
        if ok_meas and state.last_x is not None:
            # the model's acceleration error over the last period (the element's target)
            pred = self._predict(state.last_x, state.last_cmd, state.current, np.zeros(3))
            model_err = (x[_NU] - pred[_NU]) / self.period
            if self.learning is not None and np.all(np.isfinite(model_err)):
                phi = self.element.features(state.last_x)
                if np.all(np.isfinite(phi)):
                    weights, cov = rls_step(weights, cov, phi, model_err,
                                            self.learning.forgetting, self.learning.trace_max)
        if ok_meas:
            current += self.a_current * (_current_of(y) - current)
            if p.disturbance_estimate and state.last_x is not None:
                # the residual the element leaves (its prediction as the estimate's prior)
                prior = self._element_accel(state.last_x, weights)
                pred = self._predict(state.last_x, state.last_cmd, current, prior)
                err = (x[_NU] - pred[_NU]) / self.period
                if np.all(np.isfinite(err)):
                    dist += self.a_dist * (err - dist)
        comp = self._element_accel(x, weights) if ok_meas else np.zeros(3)
        t0, x0 = t, x
        if p.computation_delay:
            t0 = t + self.period
            x0 = self._predict(x, state.pending, current, dist + comp)
        X, U = self._shift(state, t0)
        ref = self.references(t0)
        status, ms, cpu, iters, cost = FAILED, 0.0, 0.0, 0, math.nan
        lam_g, lam_x = state.lam_g, state.lam_x
        if ok_meas and np.all(np.isfinite(x0)):
            status, ms, cpu, iters, cost, Xn, Un, lg, lx = self._solve(
                x0, ref, current, dist, X, U, state.lam_g, state.lam_x, weights)
            if status != FAILED and not (ms > self.period * 1e3 and p.discard_late):
                X, U, lam_g, lam_x = Xn, Un, lg, lx
            else:
                status = FAILED
        if status == FAILED and np.all(np.isfinite(x0)):
            X = X.copy()
            X[0] = x0  # the previous plan's controls, from where the vehicle is
        cmd = self._command(X, U)
        if p.computation_delay:
            applied, pending = state.pending.copy(), cmd
        else:
            applied, pending = cmd, cmd
        new = MPCState(plan_x=X, plan_u=U, plan_t=t0, lam_g=lam_g, lam_x=lam_x,
                       current=current, dist=dist, last_x=x if ok_meas else None,
                       last_cmd=applied, pending=pending, weights=weights, covariance=cov)
        vals = {"mpc_solve_ms": ms, "mpc_solve_cpu_ms": cpu, "mpc_status": float(status),
                "mpc_iterations": float(iters), "mpc_cost": cost, "dist_u": dist[ACC.u],
                "dist_v": dist[ACC.v], "dist_r": dist[ACC.r],
                "current_north_est": current[CURRENT.north],
                "current_east_est": current[CURRENT.east], "north_ref": ref[NODE.north, 0],
                "east_ref": ref[NODE.east, 0]}
        out = np.array([vals[f] for f in OUT._fields])
        if self.element is not None:
            vals = {"element_u": comp[ACC.u], "element_v": comp[ACC.v],
                    "element_r": comp[ACC.r],
                    "element_w_change": float(np.linalg.norm(weights - self.element.weights0)),
                    "p_trace": 0.0 if cov is None else float(np.trace(cov)),
                    "model_error_u": model_err[ACC.u], "model_error_v": model_err[ACC.v],
                    "model_error_r": model_err[ACC.r]}
            out = np.concatenate([out, [vals[f] for f in COMP_OUT._fields]])
        return applied, new, out


def build_nmpc(trajectory: Trajectory, vehicle: Remus100Params, errors: ModelErrors,
               params: MPCParams, period_s: float, guidance: GuidanceParams,
               name: str = "nmpc") -> NMPCController:
    """The ``nmpc`` controller of a scenario: its trajectory, its vehicle with the declared
    model errors (:func:`nominal_vehicle`; the sway-yaw coupling kept if either
    ``params.sway_yaw_coupling`` or ``errors.sway_yaw_coupling`` says so), the guidance's
    speed fade.

    Examples
    --------
    >>> from auvtrack.guidance.trajectory import Trajectory
    >>> traj = Trajectory.circle(4.8, (0.0, 4.8), 1.4, 0.2)
    >>> ctrl = build_nmpc(traj, Remus100Params.paper_fins(), ModelErrors(), MPCParams(),
    ...                   0.05, GuidanceParams())
    >>> ctrl.name, round(ctrl.vehicle.fin_lift_scale, 12)  # the declared +30 % fin lift
    ('nmpc', 2.6)
    """
    coupling = params.sway_yaw_coupling or errors.sway_yaw_coupling
    return NMPCController(trajectory, nominal_vehicle(vehicle, errors, coupling), params,
                          period_s, guidance.fade_start_m_s, guidance.fade_speed_m_s, name)


def build_lssvm_nmpc(trajectory: Trajectory, vehicle: Remus100Params, errors: ModelErrors,
                     params: MPCParams, period_s: float, guidance: GuidanceParams,
                     element: ModelErrorElement, learning: MPCElementParams | None,
                     name: str = "lssvm-mpc") -> NMPCController:
    """``lssvm-mpc`` (``learning``: the identifier's settings) or ``lssvm-mpc-frozen``
    (``learning`` None): the NMPC of :func:`build_nmpc` whose prediction model adds, at every
    interval of the horizon, the model-error element's (u', v', r') (:class:`ModelErrorElement`,
    fitted offline by :func:`fit_element`), the element's weights NLP parameters.

    Examples
    --------
    >>> from auvtrack.guidance.trajectory import Trajectory
    >>> traj = Trajectory.circle(4.8, (0.0, 4.8), 1.4, 0.2)
    >>> ctrl = build_lssvm_nmpc(traj, Remus100Params.paper_fins(), ModelErrors(),
    ...                         MPCParams(horizon_s=1.0), 0.05, GuidanceParams(),
    ...                         ModelErrorElement.zero(), MPCElementParams())
    >>> ctrl.name, ctrl.output_labels[-3:]
    ('lssvm-mpc', ('model_error_u', 'model_error_v', 'model_error_r'))
    """
    coupling = params.sway_yaw_coupling or errors.sway_yaw_coupling
    return NMPCController(trajectory, nominal_vehicle(vehicle, errors, coupling), params,
                          period_s, guidance.fade_start_m_s, guidance.fade_speed_m_s, name,
                          element, learning)


class DitheredNMPC:
    """The data-collection flight of the element's offline fit: an :class:`NMPCController` whose
    commands get a dither (a level uniform within +/- (``dither_shaft_rad_s``,
    ``dither_rudder_deg``), a new one every ``dither_hold_s``, drawn from ``rng``), recording
    per sample the measured state, the applied command and the current estimate (``rows``)."""

    def __init__(self, base: NMPCController, params: MPCElementParams, rng: np.random.Generator):
        self.base, self.params, self.rng = base, params, rng
        self.name = base.name
        self.output_labels, self.output_units = base.output_labels, base.output_units
        self.amplitude = np.array([params.dither_shaft_rad_s,
                                   math.radians(params.dither_rudder_deg)])
        self.level, self.t_next = np.zeros(2), -math.inf
        self.rows: list[tuple[float, np.ndarray, np.ndarray, np.ndarray]] = []

    def initial_state(self, t0: float, y0: np.ndarray) -> MPCState:
        return self.base.initial_state(t0, y0)

    def update(self, t: float, y: np.ndarray, state: MPCState):
        cmd, new, out = self.base.update(t, y, state)
        if t >= self.t_next:
            self.level = self.amplitude * self.rng.uniform(-1.0, 1.0, 2)
            self.t_next = t + self.params.dither_hold_s
        rec = self.base.rec
        cmd = np.array([min(max(cmd[0] + self.level[0], -rec.n_max), rec.n_max),
                        min(max(cmd[1] + self.level[1], -rec.rudder_limit), rec.rudder_limit)])
        new = replace(new, last_cmd=cmd.copy(), pending=cmd.copy())
        self.rows.append((float(t), _x_of(np.asarray(y, dtype=float)), cmd.copy(),
                          new.current.copy()))
        return cmd, new, out


def element_dataset(ctrl: NMPCController, rows, params: MPCElementParams
                    ) -> tuple[np.ndarray, np.ndarray]:
    """The offline fit's inputs Z (n, d) and targets A (n, 3) from a :class:`DitheredNMPC`'s
    rows: the NMPC model's one-period acceleration error (nu_{k+1} - nu_pred(x_k, cmd_k)) / T,
    smoothed by a centred moving average of ``smoothing_samples`` (the ends dropped), the
    first ``skip_s`` left out."""
    Z, A = [], []
    for (t, x, cmd, cur), (_, x1, _, _) in zip(rows[:-1], rows[1:], strict=False):
        if t < params.skip_s or not (np.all(np.isfinite(x)) and np.all(np.isfinite(x1))):
            continue
        pred = ctrl._predict(x, cmd, cur, np.zeros(3))
        Z.append(element_inputs(x))
        A.append((x1[_NU] - pred[_NU]) / ctrl.period)
    Z, A = np.array(Z, dtype=float).reshape(-1, len(ELEMENT_IN)), np.array(A).reshape(-1, 3)
    m = params.smoothing_samples
    if m > 1 and len(A) > 2 * m:
        k = np.ones(m) / m
        A = np.column_stack([np.convolve(A[:, j], k, mode="same") for j in range(3)])
        Z, A = Z[m:-m], A[m:-m]
    return Z, A


def fit_element(Z: np.ndarray, A: np.ndarray, params: MPCElementParams) -> ModelErrorElement:
    """The offline element of :class:`MPCElementParams`' basis, fitted to (Z, A)."""
    if len(Z) < 2 * len(PHYSICAL_TERMS):
        raise ValueError(f"the element's data-collection run gave {len(Z)} usable samples; "
                         "expected at least 16 (a longer training.laps or a shorter "
                         "controller.mpc_element.skip_s)")
    return ModelErrorElement.fit(Z, A, params.basis, params.centres, params.sigma, params.ridge)


def solve_statistics(solve_ms: np.ndarray, status: np.ndarray, period_s: float) -> dict:
    """The metrics of an NMPC run's logged solve times [ms] and status codes.

    ``mpc_solve_median_ms``, ``_p95_ms``, ``_max_ms`` (wall-clock: they depend on the
    machine), ``mpc_solve_failures`` (solves whose plan was not used), ``mpc_unconverged``
    (plans used without convergence), ``mpc_overruns`` (solves longer than the period).

    Examples
    --------
    >>> m = solve_statistics(np.array([1.0, 2.0, 60.0]), np.array([0, 2, 0]), 0.05)
    >>> m["mpc_solve_median_ms"], m["mpc_solve_failures"], m["mpc_overruns"]
    (2.0, 1, 1)
    """
    ms = np.asarray(solve_ms, dtype=float)
    st = np.asarray(status)
    if ms.size == 0:
        return {}
    return {"mpc_solve_median_ms": float(np.median(ms)),
            "mpc_solve_p95_ms": float(np.percentile(ms, 95)),
            "mpc_solve_max_ms": float(np.max(ms)),
            "mpc_solve_failures": int(np.sum(st == FAILED)),
            "mpc_unconverged": int(np.sum(st == UNCONVERGED)),
            "mpc_overruns": int(np.sum(ms > period_s * 1e3))}
