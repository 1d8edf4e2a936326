"""Compiled kernels of the fast closed loop (see :mod:`auvtrack.simulation.fast`).

Every function here works on plain float64 arrays and scalars, so that Numba compiles it in
nopython mode; each mirrors one function of the reference path operation for operation (same
order of floating-point operations wherever it matters), and says which. Parameter vectors are
packed by :mod:`auvtrack.simulation.fast`; the index constants below name their slots.

Without Numba (not installed, or ``NUMBA_DISABLE_JIT=1``) the same functions run as plain
Python, slowly; without a writable cache directory they are compiled on every process start.
A one-line notice on stderr says which.
"""

from __future__ import annotations

import math
import os
import sys

import numpy as np

JIT_MODE = "numba"  # "numba" (cached), "numba-nocache" or "python"


def _notice(msg: str) -> None:
    print(f"auvtrack: {msg}", file=sys.stderr)


try:  # pragma: no cover - depends on the environment
    import numba as _numba
except ImportError:  # pragma: no cover
    _numba = None
    JIT_MODE = "python"
    _notice("numba is not installed; the fast path runs uncompiled (slow)")

if _numba is not None and os.environ.get("NUMBA_DISABLE_JIT", "0") not in ("", "0"):
    JIT_MODE = "python"
    _notice("NUMBA_DISABLE_JIT is set; the fast path runs uncompiled (slow)")


def _jit(fn):
    """``numba.njit(cache=True)``, or without cache if no cache dir is writable, or plain."""
    global JIT_MODE
    if _numba is None or JIT_MODE == "python":
        return fn
    if JIT_MODE == "numba":
        try:
            return _numba.njit(cache=True)(fn)
        except RuntimeError as exc:  # no writable cache locator
            JIT_MODE = "numba-nocache"
            _notice(f"numba cannot cache ({exc}); compiling on every start")
    return _numba.njit(cache=False)(fn)


# ----- vehicle parameter slots (vehicles/remus100.py) -------------------------------------------
(V_M, V_XUU, V_XVR, V_XRR, V_YVV, V_YRR, V_YUV, V_YUR, V_YUUDR, V_NVV, V_NRR, V_NUV, V_NUR,
 V_NUUDR, V_S, V_KT, V_M11, V_M22, V_M23, V_M32, V_M33, V_DET, V_NMAX, V_TSHAFT, V_RLIM,
 V_TRUDDER, V_RATE, N_VEHICLE) = range(28)

# ----- trajectory slots (guidance/trajectory.py) --------------------------------------------------
# header; a tabulated path (T_KIND 1) follows it: T_NROW rows of north, east, heading,
# curvature at s_i = i T_DS; a timed profile (T_PMODE 1) then T_PNROW rows of s, ds/dt,
# d2s/dt2 at t_j = j T_PDT from offset T_POFF (guidance/paths.py, TimedProfile)
(T_A, T_D, T_VP, T_TA, T_TC, T_DUR, T_ACCD, T_LEN, T_PHI0, T_SIGN, T_R, T_CN, T_CE, T_K,
 T_KIND, T_PLEN, T_CLOSED, T_DH, T_DS, T_NROW, T_PMODE, T_PDT, T_PNROW, T_POFF,
 N_TRAJ) = range(25)

# ----- guidance slots (guidance/outer_loop.py) ----------------------------------------------------
# G_MODE: 0 tracking, 1 LOS, 2 ILOS; G_KAPPA the ILOS gain
(G_LOOK, G_SMAX, G_FSTART, G_FSPEED, G_ACUR, G_ADRIFT, G_CURCOMP, G_DRIFTCOMP, G_MODE, G_KAPPA,
 N_GUID) = range(11)

# ----- controller slots (control/*.py) ------------------------------------------------------------
# per channel (offset 0 speed, C_CH heading): reference model, saturation, element, law
(CH_KP, CH_KD, CH_P00, CH_P01, CH_P10, CH_P11, CH_G0, CH_G1, CH_VSAT, CH_HAS_EL, CH_INV2S2,
 CH_HAS_LAW, CH_GAMMA_DT, CH_DEADZONE, CH_P12, CH_P22, CH_BASE, CH_SIGMA, CH_KAPPA, CH_PROJ_R,
 CH_PROJ_EPS, CH_DZ_DELTA, CH_FREEZE, CH_INPUTS, CH_NORM, CH_RAMP_HOLD, C_CH) = range(27)
C_HEAD = C_CH
_C0 = 2 * C_CH
(C_M11, C_XUU, C_KT, C_NMAX, C_IZZ, C_NRR, C_NUR, C_NUV, C_RGAIN, C_RLIM, C_MINU, C_HEDGE,
 C_WFILT, C_WFA, C_PERIOD, C_PID_KP, C_PID_KI, C_PID_KD, C_PID_KPU, C_PID_KIU, C_PID_KALONG,
 C_PID_LIM, C_PID_ULIM, C_TC_MARGIN, C_TC_LEAD, C_VPEAK, C_TRAMP, C_TSTOP, N_CTRL) = range(_C0,
                                                                              _C0 + 29)

# controller state slots: guidance estimator, reference models, unwrapped heading, PID integrals
# path following: S_SPATH the projection's arc length, S_YINT the ILOS integral
(S_CN, S_CE, S_DRIFT, S_INIT, S_XMS0, S_XMS1, S_XMP0, S_XMP1, S_PSI, S_INTPSI, S_INTU,
 S_SPATH, S_YINT, N_CSTATE) = range(14)

N_DI_OUT = 35
N_PID_OUT = 9


@_jit
def wrap_pi(a):
    """controllers.wrap_pi: wrap to [-pi, pi) (Numba's float % has Python's semantics)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@_jit
def current_ned(t, cur_speed, cur_dir, cur_dt, has_current, steps, out):
    """CurrentRealisation.velocity_ned (scalar branch of _interp), or (0, 0) without current;
    then SteppedCurrent's ``current-step`` faults, rows of ``steps``: start, end, delta speed,
    delta direction [rad], direction [rad] to use where the base current is zero."""
    vn = 0.0
    ve = 0.0
    if has_current:
        n = cur_speed.shape[0]
        s = t / cur_dt
        if s <= 0.0 or s >= n - 1:
            k = 0 if s <= 0.0 else n - 1
            sp = cur_speed[k]
            di = cur_dir[k]
        else:
            k = min(int(s), n - 2)
            f = s - k
            v0, v1 = cur_speed[k], cur_speed[k + 1]
            b0, b1 = cur_dir[k], cur_dir[k + 1]
            sp = v0 + f * (v1 - v0)
            di = b0 + f * (b1 - b0)
        vn = sp * math.cos(di)
        ve = sp * math.sin(di)
    active = False
    for i in range(steps.shape[0]):
        if steps[i, 0] <= t < steps[i, 1]:
            active = True
    if active:
        speed = math.hypot(vn, ve)
        direction = math.atan2(ve, vn) if speed > 1e-12 else steps[0, 4]
        for i in range(steps.shape[0]):
            if steps[i, 0] <= t < steps[i, 1]:
                speed = max(0.0, speed + steps[i, 2])
                direction += steps[i, 3]
        vn = speed * math.cos(direction)
        ve = speed * math.sin(direction)
    out[0] = vn
    out[1] = ve


# fault kinds in the ``faults`` rows (kind, start, end, value, signal index): FaultHooks
F_JAM, F_THRUST, F_DROPOUT, F_NOISE = 1.0, 2.0, 3.0, 4.0


@_jit
def measurement_faults(t, y, faults, fstate, fnoise, ptr):
    """FaultHooks.measurement in place on ``y``; returns the advanced pointer into ``fnoise``.

    ``fstate`` rows: 0 the raw measurement of the previous sample (``_last``), 1 the held
    values per fault, 2 whether a value is held, 3[0] whether there is a previous sample, 4 a
    copy of this sample's raw measurement. ``fnoise``: the noise bursts' standard normal draws,
    in the order the reference draws them (sample by sample, fault by fault).
    """
    raw = fstate[4]
    for q in range(10):
        raw[q] = y[q]
    for i in range(faults.shape[0]):
        kind = faults[i, 0]
        if kind != F_DROPOUT and kind != F_NOISE:
            continue
        j = int(faults[i, 4])
        if not (faults[i, 1] <= t < faults[i, 2]):
            fstate[2, i] = 0.0
            continue
        if kind == F_DROPOUT:
            if fstate[2, i] == 0.0:  # the last good value, from the previous sample
                fstate[1, i] = fstate[0, j] if fstate[3, 0] != 0.0 else raw[j]
                fstate[2, i] = 1.0
            y[j] = fstate[1, i]
        elif faults[i, 3] > 0.0:
            y[j] += faults[i, 3] * fnoise[ptr]
            ptr += 1
    for q in range(10):
        fstate[0, q] = raw[q]
    fstate[3, 0] = 1.0
    return ptr


@_jit
def command_faults(t, cmd, faults):
    """FaultHooks.command in place: a jam replaces the rudder command, a thrust loss scales the
    shaft command by sqrt(1 - fraction) (``value``)."""
    for i in range(faults.shape[0]):
        if not (faults[i, 1] <= t < faults[i, 2]):
            continue
        if faults[i, 0] == F_JAM:
            cmd[1] = faults[i, 3]
        elif faults[i, 0] == F_THRUST:
            cmd[0] *= faults[i, 3]


# 1/((2m)(2m+1)) and 1/((2m-1)(2m)), m = 11..1: Horner form of the sine and cosine series
_SIN_C = tuple(1.0 / ((2 * m) * (2 * m + 1)) for m in range(11, 0, -1))
_COS_C = tuple(1.0 / ((2 * m - 1) * (2 * m)) for m in range(11, 0, -1))
SMALL_ANGLE = 1.5  # [rad] the series to degree 22/23 is exact to < 1e-19 below this


def _sincos_small(b):
    """(sin b, cos b) by the series to degree 23/22, for |b| <= SMALL_ANGLE.

    Written out with constant indices: a loop over the coefficient tuple is not unrolled by
    Numba and runs about five times slower (the loops calling this vectorise).
    """
    b2 = b * b
    sn = 1.0 - b2 * _SIN_C[0]
    cs = 1.0 - b2 * _COS_C[0]
    sn = 1.0 - b2 * _SIN_C[1] * sn
    cs = 1.0 - b2 * _COS_C[1] * cs
    sn = 1.0 - b2 * _SIN_C[2] * sn
    cs = 1.0 - b2 * _COS_C[2] * cs
    sn = 1.0 - b2 * _SIN_C[3] * sn
    cs = 1.0 - b2 * _COS_C[3] * cs
    sn = 1.0 - b2 * _SIN_C[4] * sn
    cs = 1.0 - b2 * _COS_C[4] * cs
    sn = 1.0 - b2 * _SIN_C[5] * sn
    cs = 1.0 - b2 * _COS_C[5] * cs
    sn = 1.0 - b2 * _SIN_C[6] * sn
    cs = 1.0 - b2 * _COS_C[6] * cs
    sn = 1.0 - b2 * _SIN_C[7] * sn
    cs = 1.0 - b2 * _COS_C[7] * cs
    sn = 1.0 - b2 * _SIN_C[8] * sn
    cs = 1.0 - b2 * _COS_C[8] * cs
    sn = 1.0 - b2 * _SIN_C[9] * sn
    cs = 1.0 - b2 * _COS_C[9] * cs
    sn = 1.0 - b2 * _SIN_C[10] * sn
    cs = 1.0 - b2 * _COS_C[10] * cs
    return b * sn, cs


if _numba is not None and JIT_MODE != "python":  # inlined into its callers (cached with them)
    _sincos_small = _numba.njit(inline="always")(_sincos_small)


@_jit
def wave_loads(t, x_n, y_e, psi, wv, strip_x, strip_vol, strip_volx, uniform, strip_dx,
               coef_axial, coef_lateral, anchor, wbuf, wa, out):
    """waves._wave_loads with the depth factor precomputed.

    ``wv`` rows: omega, g = -omega^2 A e^{-k z}, kx, ky, phase, cos(beta), sin(beta); ``wbuf``
    is scratch (9, N), ``wa`` (3,) the anchor's (t, x_n, y_e). With uniformly spaced strips
    (``hull_strips`` makes them so) sin(theta_i - k_ax,i x_j) is advanced strip to strip by a
    rotation (angle addition), the rotation's sin/cos of the small step angle by its Taylor
    series, and the strip loop runs over all components at once (SIMD).

    Anchoring: with ``anchor`` true the strip-0 phases theta_a,i are evaluated with libm and kept
    (rows 6-8 of ``wbuf``, the point in ``wa``); a later call with ``anchor`` false (the other
    RK4 stages of the same step) rotates them by the small phase change
    d_i = omega_i (t - t_a) - kx_i (x - x_a) - ky_i (y - y_a) - (k_ax,i - k_ax,a,i) x_0, again
    by the series (no libm call), or falls back to libm if some |d_i| exceeds SMALL_ANGLE. Two
    libm calls per component and RK4 step instead of per component and stage. The rounding
    differs from the reference by ~1e-13 relative.
    """
    c = math.cos(psi)
    s = math.sin(psi)
    n_comp = wv.shape[1]
    m = strip_x.shape[0]
    fx = 0.0
    fy = 0.0
    fn = 0.0
    sa, ca, sb, cb, sv, svx = wbuf[0], wbuf[1], wbuf[2], wbuf[3], wbuf[4], wbuf[5]
    s_an, c_an, k_an = wbuf[6], wbuf[7], wbuf[8]
    if uniform:
        x0 = strip_x[0]
        bmax = 0.0
        dmax = 0.0
        dt = t - wa[0]
        dxn = x_n - wa[1]
        dye = y_e - wa[2]
        for i in range(n_comp):
            k_axial = wv[2, i] * c + wv[3, i] * s
            if anchor:
                sa[i] = wv[0, i] * t - wv[2, i] * x_n - wv[3, i] * y_e + wv[4, i] - k_axial * x0
                k_an[i] = k_axial
            else:  # phase change since the anchor
                d = wv[0, i] * dt - wv[2, i] * dxn - wv[3, i] * dye - (k_axial - k_an[i]) * x0
                sa[i] = d
                dmax = max(dmax, abs(d))
            sb[i] = k_axial * strip_dx  # theta_{j+1} = theta_j - b
            bmax = max(bmax, abs(sb[i]))
        if bmax <= SMALL_ANGLE:
            for i in range(n_comp):  # vectorisable: no calls
                sb[i], cb[i] = _sincos_small(sb[i])
        else:
            for i in range(n_comp):
                b = sb[i]
                sb[i] = math.sin(b)
                cb[i] = math.cos(b)
        if anchor or dmax > SMALL_ANGLE:
            for i in range(n_comp):
                if not anchor:  # fallback: the phase itself
                    sa[i] = (wv[0, i] * t - wv[2, i] * x_n - wv[3, i] * y_e + wv[4, i]
                             - (wv[2, i] * c + wv[3, i] * s) * x0)
                a = sa[i]
                sa[i] = math.sin(a)
                ca[i] = math.cos(a)
            if anchor:
                for i in range(n_comp):
                    s_an[i] = sa[i]
                    c_an[i] = ca[i]
                wa[0] = t
                wa[1] = x_n
                wa[2] = y_e
        else:
            for i in range(n_comp):  # vectorisable: rotate the anchor by d
                sn, cs = _sincos_small(sa[i])
                sa[i] = s_an[i] * cs + c_an[i] * sn
                ca[i] = c_an[i] * cs - s_an[i] * sn
        for i in range(n_comp):
            sv[i] = 0.0
            svx[i] = 0.0
        for j in range(m):
            vol = strip_vol[j]
            volx = strip_volx[j]
            for i in range(n_comp):  # vectorisable over components
                si, ci = sa[i], ca[i]
                sv[i] += si * vol
                svx[i] += si * volx
                sa[i] = si * cb[i] - ci * sb[i]
                ca[i] = ci * cb[i] + si * sb[i]
    else:
        for i in range(n_comp):
            theta0 = wv[0, i] * t - wv[2, i] * x_n - wv[3, i] * y_e + wv[4, i]
            k_axial = wv[2, i] * c + wv[3, i] * s
            acc = 0.0
            accx = 0.0
            for j in range(m):
                st = math.sin(theta0 - k_axial * strip_x[j])
                acc += st * strip_vol[j]
                accx += st * strip_volx[j]
            sv[i] = acc
            svx[i] = accx
    for i in range(n_comp):
        g = wv[1, i]
        cos_rel = wv[5, i] * c + wv[6, i] * s
        sin_rel = wv[6, i] * c - wv[5, i] * s
        g_lat = g * sin_rel
        fx += g * cos_rel * sv[i]
        fy += g_lat * sv[i]
        fn += g_lat * svx[i]
    out[0] = coef_axial * fx
    out[1] = coef_lateral * fy
    out[2] = coef_lateral * fn


@_jit
def derivative(t, x, cmd, vp, cur_speed, cur_dir, cur_dt, has_current, steps, has_waves, wv,
               strip_x, strip_vol, strip_volx, uniform, strip_dx, coef_axial, coef_lateral,
               anchor, wbuf, wa, cbuf, tau, out):
    """Plant.derivative -> remus100.dynamics (+ hydrodynamic_forces, thrust, actuator_rates).

    ``anchor``: this is an RK4 step's first stage (see ``wave_loads``)."""
    if has_waves:
        wave_loads(t, x[0], x[1], x[2], wv, strip_x, strip_vol, strip_volx, uniform, strip_dx,
                   coef_axial, coef_lateral, anchor, wbuf, wa, tau)
    else:
        tau[0] = 0.0
        tau[1] = 0.0
        tau[2] = 0.0
    current_ned(t, cur_speed, cur_dir, cur_dt, has_current, steps, cbuf)
    psi, u, v, r, delta = x[2], x[3], x[4], x[5], x[7]
    cpsi, spsi = math.cos(psi), math.sin(psi)
    m = vp[V_M]
    sc = vp[V_S]
    fx = m * v * r + vp[V_XUU] * u * abs(u) + vp[V_XVR] * v * r + vp[V_XRR] * r * r
    fy = (-m * u * r + vp[V_YVV] * v * abs(v) + vp[V_YRR] * r * abs(r) + vp[V_YUV] * u * v
          + vp[V_YUR] * u * r + sc * vp[V_YUUDR] * u * u * delta)
    fn = (vp[V_NVV] * v * abs(v) + vp[V_NRR] * r * abs(r) + vp[V_NUV] * u * v
          + vp[V_NUR] * u * r + sc * vp[V_NUUDR] * u * u * delta)
    fx += vp[V_KT] * x[6] * abs(x[6]) + tau[0]
    fy += tau[1]
    fn += tau[2]
    m23, m32 = vp[V_M23], vp[V_M32]
    m22, m33 = vp[V_M22], vp[V_M33]
    det = vp[V_DET]
    out[0] = cpsi * u - spsi * v + cbuf[0]
    out[1] = spsi * u + cpsi * v + cbuf[1]
    out[2] = r
    out[3] = fx / vp[V_M11]
    out[4] = (m33 * fy - m23 * fn) / det
    out[5] = (m22 * fn - m32 * fy) / det
    n_max = vp[V_NMAX]
    n_cmd = min(max(cmd[0], -n_max), n_max)
    out[6] = (n_cmd - x[6]) / vp[V_TSHAFT]
    lim = vp[V_RLIM]
    d_cmd = min(max(cmd[1], -lim), lim)
    rate = vp[V_RATE]
    out[7] = min(max((d_cmd - x[7]) / vp[V_TRUDDER], -rate), rate)


@_jit
def profile_at(t, tp, out):
    """TrapezoidalSpeedProfile.evaluate or TimedProfile.evaluate: out[0:3] = s, ds/dt, d2s/dt2."""
    if tp[T_PMODE] != 0.0:
        o = int(tp[T_POFF])
        n = int(tp[T_PNROW])
        if t <= 0.0:
            out[0], out[1], out[2] = tp[o], 0.0, 0.0
            return
        if t >= tp[T_PDT] * (n - 1):
            out[0], out[1], out[2] = tp[o + 3 * (n - 1)], 0.0, 0.0
            return
        x = t / tp[T_PDT]
        i = min(int(x), n - 2)
        f = x - i
        j = o + 3 * i
        out[0] = tp[j] + f * (tp[j + 3] - tp[j])
        out[1] = tp[j + 1] + f * (tp[j + 4] - tp[j + 1])
        out[2] = tp[j + 2] + f * (tp[j + 5] - tp[j + 2])
        return
    a, d, vp = tp[T_A], tp[T_D], tp[T_VP]
    ta, tc = tp[T_TA], tp[T_TC]
    if t <= 0:
        s, ds, dds = 0.0, 0.0, 0.0
    elif t < ta:
        s, ds, dds = 0.5 * a * t * t, a * t, a
    elif t < ta + tc:
        s, ds, dds = tp[T_ACCD] + vp * (t - ta), vp, 0.0
    elif t < tp[T_DUR]:
        tau = t - ta - tc
        s = tp[T_ACCD] + vp * tc + vp * tau - 0.5 * d * tau * tau
        ds = vp - d * tau
        dds = -d
    else:
        s, ds, dds = tp[T_LEN], 0.0, 0.0
    out[0] = s
    out[1] = ds
    out[2] = dds


@_jit
def path_at(s, tp, out):
    """CirclePath.point / paths.table_point: out[0:4] = north, east, heading, curvature."""
    if tp[T_KIND] == 0.0:
        sign = tp[T_SIGN]
        phi = tp[T_PHI0] + sign * s / tp[T_R]
        out[0] = tp[T_CN] + tp[T_R] * math.cos(phi)
        out[1] = tp[T_CE] + tp[T_R] * math.sin(phi)
        out[2] = phi + sign * 0.5 * math.pi
        out[3] = tp[T_K]
        return
    length = tp[T_PLEN]
    n = int(tp[T_NROW])
    q = 0.0
    if tp[T_CLOSED] != 0.0:
        q = math.floor(s / length)
        s = s - q * length
    s = min(max(s, 0.0), length)
    x = s / tp[T_DS]
    i = min(int(x), n - 2)
    f = x - i
    j = N_TRAJ + 4 * i
    out[0] = tp[j] + f * (tp[j + 4] - tp[j])
    out[1] = tp[j + 1] + f * (tp[j + 5] - tp[j + 1])
    out[2] = tp[j + 2] + f * (tp[j + 6] - tp[j + 2]) + q * tp[T_DH]
    out[3] = tp[j + 3] + f * (tp[j + 7] - tp[j + 3])


@_jit
def trajectory_at(t, tp, out):
    """Trajectory.at: north, east, heading, s, speed, accel, yaw_rate, yaw_accel."""
    profile_at(t, tp, out[3:6])
    s, ds, dds = out[3], out[4], out[5]
    path_at(s, tp, out)
    k = out[3]
    out[3] = s
    out[4] = ds
    out[5] = dds
    out[6] = k * ds
    out[7] = k * dds


@_jit
def project_on_path(xn, ye, tp, s, total, pbuf):
    """outer_loop.project_on_path (``pbuf`` scratch of 4)."""
    for _ in range(3):
        path_at(s, tp, pbuf)
        ch, sh = math.cos(pbuf[2]), math.sin(pbuf[2])
        dn, de = xn - pbuf[0], ye - pbuf[1]
        along = dn * ch + de * sh
        cross = -dn * sh + de * ch
        step = along / max(1.0 - pbuf[3] * cross, 0.5)
        step = min(max(step, -2.0), 2.0)
        s = min(max(s + step, 0.0), total)
    return s


@_jit
def path_speed(t, s, tp):
    """outer_loop.path_speed: (speed, its rate) of path following."""
    a, d, vp = tp[T_A], tp[T_D], tp[T_VP]
    if t <= 0.0:
        u_t, a_t = 0.0, 0.0
    elif t < tp[T_TA]:
        u_t, a_t = a * t, a
    else:
        u_t, a_t = vp, 0.0
    rem = tp[T_LEN] - s
    if rem <= 0.0:
        return 0.0, 0.0
    u_e = math.sqrt(2.0 * d * rem)
    if u_e < u_t:
        return u_e, -d
    return u_t, a_t


@_jit
def guidance(t, y, tp, gp, period, cs, d, ref):
    """outer_loop.guidance_references; updates the estimator slots of ``cs`` in place.

    ``ref``: s_vehicle, s_rate_vehicle, s_ref, s_rate_ref, s_accel_ref, heading_ref,
    heading_rate_ff, heading_accel_ff, e_along, e_cross, water_speed_ref, current_n, current_e.
    """
    xn, ye, psi, u, v = y[0], y[1], y[2], y[3], y[4]
    vgn, vge = y[6], y[7]
    mode = gp[G_MODE]
    if mode == 0.0:
        trajectory_at(t, tp, d)
        ch, sh = math.cos(d[2]), math.sin(d[2])
        dn, de = xn - d[0], ye - d[1]
        e_along = dn * ch + de * sh
        e_cross = -dn * sh + de * ch
        speed = d[4]
        accel = d[5]
        s_ref = d[3]
        s_veh = d[3] + e_along
        k_rate = d[6]
        k_acc = d[7]
        heading_path = d[2]
    else:  # outer_loop._path_following
        s_ref = project_on_path(xn, ye, tp, cs[S_SPATH], tp[T_LEN], d)
        cs[S_SPATH] = s_ref
        path_at(s_ref, tp, d)
        ch, sh = math.cos(d[2]), math.sin(d[2])
        dn, de = xn - d[0], ye - d[1]
        e_cross = -dn * sh + de * ch
        e_along = 0.0
        speed, accel = path_speed(t, s_ref, tp)
        s_veh = s_ref
        k_rate = d[3] * speed
        k_acc = d[3] * accel
        heading_path = d[2]
    cpsi, spsi = math.cos(psi), math.sin(psi)
    cn = vgn - (cpsi * u - spsi * v)
    ce = vge - (spsi * u + cpsi * v)
    beta = math.atan2(v, u) if u > 0.2 else 0.0
    if cs[S_INIT] == 0.0:
        cs[S_CN], cs[S_CE], cs[S_DRIFT] = cn, ce, beta
        cs[S_INIT] = 1.0
    else:
        a = gp[G_ACUR]
        cs[S_CN] += a * (cn - cs[S_CN])
        cs[S_CE] += a * (ce - cs[S_CE])
        b = gp[G_ADRIFT]
        cs[S_DRIFT] += b * (beta - cs[S_DRIFT])
    c_par = cs[S_CN] * ch + cs[S_CE] * sh
    c_perp = -cs[S_CN] * sh + cs[S_CE] * ch
    water_speed = speed - c_par
    fade = min(1.0, max(0.0, (speed - gp[G_FSTART]) / (gp[G_FSPEED] - gp[G_FSTART])))
    look = gp[G_LOOK]
    kappa = gp[G_KAPPA] if mode == 2.0 else 0.0
    y_int = cs[S_YINT]
    if mode == 0.0:
        heading = heading_path - fade * math.atan(e_cross / look)
    else:
        heading = heading_path - fade * math.atan((e_cross + kappa * y_int) / look)
    if gp[G_CURCOMP] != 0.0:
        smax = gp[G_SMAX]
        ratio = -c_perp / max(water_speed, gp[G_FSPEED])
        heading += fade * math.asin(min(max(ratio, -smax), smax))
    if gp[G_DRIFTCOMP] != 0.0:
        heading -= fade * cs[S_DRIFT]
    if mode == 2.0:
        q = e_cross + kappa * y_int
        cs[S_YINT] = y_int + period * look * e_cross / (look * look + q * q)
    ref[0] = s_veh
    ref[1] = vgn * ch + vge * sh
    ref[2] = s_ref
    ref[3] = speed
    ref[4] = accel
    ref[5] = heading
    ref[6] = k_rate
    ref[7] = k_acc
    ref[8] = e_along
    ref[9] = e_cross
    ref[10] = water_speed
    ref[11] = cs[S_CN]
    ref[12] = cs[S_CE]


# exp on a vector of non-positive arguments (the Gaussian kernel's), in a form LLVM vectorises
# (libm's exp is a call per element: no SIMD). exp(a) = 2^k exp(r), k = round(a / ln 2),
# r = a - k ln 2 in two parts (Cody-Waite: k ln2_hi is exact), |r| <= ln 2 / 2, exp(r) by its
# Taylor series to degree 13 (truncation < 4e-18 relative), 2^k built in the exponent bits.
# Within 1 ulp of libm (tests/simulation/test_fast_path.py); arguments below -708 give 0
# (libm: a subnormal < 3.3e-308 or 0), so that no subnormal reaches the W.beta sums, where
# subnormal arithmetic costs ~100 cycles an operation.
_LN2_HI = 6.93147180369123816490e-01
_LN2_LO = 1.90821492927058770002e-10
_INV_LN2 = 1.0 / math.log(2.0)
_EXP_C = tuple(1.0 / math.factorial(q) for q in range(13, -1, -1))  # 1/13!, ..., 1/1!, 1


@_jit
def exp_nonpositive(a, out, kbits):
    """out[i] = exp(a[i]) for a[i] <= 0, i < a.shape[0]; ``kbits`` int64 scratch (>= a.size)."""
    n = a.shape[0]
    kf = kbits.view(np.float64)
    for i in range(n):  # vectorisable: no calls
        x = max(a[i], -708.0)
        k = math.floor(x * _INV_LN2 + 0.5)
        r = (x - k * _LN2_HI) - k * _LN2_LO
        p = _EXP_C[0]  # Horner written out: see _sincos_small for why not a loop
        p = p * r + _EXP_C[1]
        p = p * r + _EXP_C[2]
        p = p * r + _EXP_C[3]
        p = p * r + _EXP_C[4]
        p = p * r + _EXP_C[5]
        p = p * r + _EXP_C[6]
        p = p * r + _EXP_C[7]
        p = p * r + _EXP_C[8]
        p = p * r + _EXP_C[9]
        p = p * r + _EXP_C[10]
        p = p * r + _EXP_C[11]
        p = p * r + _EXP_C[12]
        p = p * r + _EXP_C[13]
        out[i] = p if a[i] >= -708.0 else 0.0
        kbits[i] = (np.int64(k) + 1023) << 52
    for i in range(n):
        out[i] *= kf[i]


@_jit
def element_beta(xb, centres_t, fmean, fscale, inv2s2, beta, z, d2, kbits):
    """LSSVMElement.beta: [1, exp(-|c_i - z|^2 / (2 sigma^2))], z the scaled input (scratch).

    ``centres_t`` is the centres transposed (dim, n) so that the distance loops run over the
    centres (SIMD); ``d2`` float scratch (>= n), ``kbits`` int64 scratch (>= n).
    """
    dim, n = centres_t.shape
    for q in range(dim):
        z[q] = (xb[q] - fmean[q]) / fscale[q]
    for i in range(n):
        d2[i] = 0.0
    for q in range(dim):
        zq = z[q]
        for i in range(n):
            diff = centres_t[q, i] - zq
            d2[i] += diff * diff
    for i in range(n):
        d2[i] = -d2[i] * inv2s2
    beta[0] = 1.0
    exp_nonpositive(d2[:n], beta[1:n + 1], kbits)


@_jit
def channel(cp, o, xm0, xm1, x, xd, r_in, w, centres, fmean, fscale, beta, xb, z, d2, kbits,
            res, psi):
    """controllers.channel_pseudo_control for the channel at offset ``o`` of ``cp``; the input
    kind in CH_INPUTS (0 the paper's [x, x', e, e', v_bar], 1 [cos psi, sin psi, x', e, e',
    v_bar]; ``xb`` holds 6).

    res: v, v_bar, v_ad, e, e'.
    """
    e, ed = x - xm0, xd - xm1
    kp, kd = cp[o + CH_KP], cp[o + CH_KD]
    v_m = -kp * xm0 - kd * xm1 + kp * r_in - 0.0
    v_base = v_m - kp * e - kd * ed
    vsat = cp[o + CH_VSAT]
    vbar = min(max(v_base, -vsat), vsat)
    v_ad = 0.0
    if cp[o + CH_HAS_EL] != 0.0:
        if cp[o + CH_INPUTS] == 0.0:
            xb[0], xb[1], xb[2], xb[3], xb[4] = x, xd, e, ed, vbar
        else:
            xb[0], xb[1], xb[2], xb[3], xb[4], xb[5] = (math.cos(psi), math.sin(psi), xd, e, ed,
                                                        vbar)
        element_beta(xb, centres, fmean, fscale, cp[o + CH_INV2S2], beta, z, d2, kbits)
        acc = 0.0
        for i in range(w.shape[0]):
            acc += w[i] * beta[i]
        v_ad = acc
    res[0] = v_base + v_ad
    res[1] = vbar
    res[2] = v_ad
    res[3] = e
    res[4] = ed


@_jit
def adapt(cp, o, w, w0, beta, e, ed, saturated, dw, ramp):
    """RobustLaw.step in place (PaperLaw.step when every option is off); returns the activity.

    Slots: CH_BASE 0 none / 1 sigma / 2 emod leakage toward ``w0``, CH_PROJ_R the ball's
    radius (inf: no projection), CH_DZ_DELTA the smooth dead zone's delta (< 0: the paper's
    hard one), CH_FREEZE hold W while ``saturated``, CH_RAMP_HOLD hold W while ``ramp``,
    CH_NORM the gain over 1 + beta^T beta (adaptive.law_gain). ``dw`` is scratch (>= w.size).
    """
    if cp[o + CH_HAS_EL] == 0.0 or cp[o + CH_HAS_LAW] == 0.0:
        return 0.0
    if cp[o + CH_FREEZE] != 0.0 and saturated:
        return 0.0
    if cp[o + CH_RAMP_HOLD] != 0.0 and ramp:
        return 0.0
    norm_e = math.hypot(e, ed)
    e0 = cp[o + CH_DEADZONE]
    delta = cp[o + CH_DZ_DELTA]
    if delta < 0.0:
        mu = 1.0 if norm_e > e0 else 0.0
    elif e0 <= 0.0:
        mu = 1.0 if norm_e > 0.0 else 0.0
    else:
        mu = min(max((norm_e - delta * e0) / ((1.0 - delta) * e0), 0.0), 1.0)
    if mu == 0.0:
        return 0.0
    s = e * cp[o + CH_P12] + ed * cp[o + CH_P22]
    g = cp[o + CH_GAMMA_DT]
    n = w.shape[0]
    if cp[o + CH_NORM] != 0.0:
        bb = 0.0
        for i in range(n):
            bb += beta[i] * beta[i]
        g = g / (1.0 + bb)
    a = g * s if mu == 1.0 else g * mu * s
    for i in range(n):
        dw[i] = a * beta[i]
    base = cp[o + CH_BASE]
    if base == 1.0 and cp[o + CH_SIGMA] > 0.0:
        c = g * mu * cp[o + CH_SIGMA]
        for i in range(n):
            dw[i] = dw[i] + c * (w[i] - w0[i])
    elif base == 2.0 and cp[o + CH_KAPPA] > 0.0:
        c = g * mu * cp[o + CH_KAPPA] * abs(s)
        for i in range(n):
            dw[i] = dw[i] + c * (w[i] - w0[i])
    radius = cp[o + CH_PROJ_R]
    if math.isfinite(radius):  # RobustLaw._project with a ball
        r2 = radius * radius
        eps = cp[o + CH_PROJ_EPS]
        t2 = 0.0
        for i in range(n):
            t2 += (w[i] - w0[i]) * (w[i] - w0[i])
        f = ((1.0 + eps) * t2 - r2) / (eps * r2)
        if f > 0.0:
            outward = 0.0
            for i in range(n):
                outward -= (w[i] - w0[i]) * dw[i]
            if outward > 0.0:
                k = outward * min(f, 1.0) / t2
                for i in range(n):
                    dw[i] = dw[i] + (w[i] - w0[i]) * k
        for i in range(n):
            w[i] = w[i] - dw[i]
        nn = 0.0
        for i in range(n):
            nn += (w[i] - w0[i]) * (w[i] - w0[i])
        nn = math.sqrt(nn)
        if nn > radius:  # Euler overshoot: back onto the boundary, radially
            q = radius / nn
            for i in range(n):
                w[i] = w0[i] + (w[i] - w0[i]) * q
        return mu
    for i in range(n):
        w[i] = w[i] - dw[i]
    return mu


@_jit
def norm(w, has):
    if not has:
        return 0.0
    acc = 0.0
    for i in range(w.shape[0]):
        acc += w[i] * w[i]
    return math.sqrt(acc)


@_jit
def learned_part(w, w0, beta, has):
    """controllers.learned_part: (||W - W0||, (W - W0)^T beta)."""
    if not has:
        return 0.0, 0.0
    n2 = 0.0
    dot = 0.0
    for i in range(w.shape[0]):
        d = w[i] - w0[i]
        n2 += d * d
        dot += d * beta[i]
    return math.sqrt(n2), dot


@_jit
def di_update(t, y, cs, yf, cp, tp, gp, w_s, w_p, w0_s, w0_p, cen_s, mean_s, scale_s, cen_p,
              mean_p, scale_p, beta_s, beta_p, ebuf, kbits, work, cmd, out):
    """DIController.update: guidance, reference models, pseudo-controls, inversion, adaptation.

    ``cs`` (controller state) and ``yf`` (filtered measurement), ``w_s``/``w_p`` are updated
    in place; ``work`` is scratch (>= 48), ``ebuf`` (float) and ``kbits`` (int64) scratch of
    the larger element's size; ``cmd`` (2,) and ``out`` (N_DI_OUT,) are written. The element centres
    ``cen_s``/``cen_p`` are transposed, (dim, n).
    """
    d = work[0:8]
    ref = work[8:21]
    res = work[21:26]
    xb = work[26:32]
    ym = work[32:42]
    z = work[42:48]
    period = cp[C_PERIOD]
    st_psi = cs[S_PSI]
    psi = st_psi + wrap_pi(y[2] - st_psi)
    for q in range(10):
        ym[q] = y[q]
    if cp[C_WFILT] > 0.0:
        a = cp[C_WFA]
        for q in range(10):
            yu = psi if q == 2 else y[q]
            yf[q] = yf[q] + a * (yu - yf[q])
            ym[q] = yf[q]
        psi = yf[2]
    guidance(t, ym, tp, gp, period, cs, d, ref)
    u, v, r = ym[3], ym[4], ym[5]
    h = C_HEAD
    # speed channel
    rs = ref[2] + (cp[CH_KD] * ref[3] + ref[4]) / cp[CH_KP]
    xms0, xms1 = cs[S_XMS0], cs[S_XMS1]
    channel(cp, 0, xms0, xms1, ref[0], ref[1], rs, w_s, cen_s, mean_s, scale_s, beta_s, xb, z,
            ebuf, kbits, res, psi)
    vs, vbar_s, vad_s, es, eds = res[0], res[1], res[2], res[3], res[4]
    m11, xuu, kt, nmax = cp[C_M11], cp[C_XUU], cp[C_KT], cp[C_NMAX]
    thrust = m11 * vs - xuu * u * abs(u)
    n = math.copysign(math.sqrt(abs(thrust) / kt), thrust)
    n = min(max(n, -nmax), nmax)
    if cp[C_TC_MARGIN] > 0.0 and ref[4] > 0.0:  # DIController._thrust_critical
        u_end = cp[C_VPEAK] + math.hypot(ref[11], ref[12])
        need = m11 * ref[4] - xuu * u_end * u_end
        if need > (1.0 - cp[C_TC_MARGIN]) * (kt * nmax * nmax):
            if ref[8] < cp[C_TC_LEAD]:
                n = nmax
            else:
                uw = max(0.0, ref[10])
                t_plan = m11 * ref[4] - xuu * uw * uw
                n = max(n, math.copysign(math.sqrt(abs(t_plan) / kt), t_plan))
    shaft_cmd = n
    vach_s = (xuu * u * abs(u) + kt * n * abs(n)) / m11
    # heading channel
    rp = ref[5] + (cp[h + CH_KD] * ref[6] + ref[7]) / cp[h + CH_KP]
    xmp0, xmp1 = cs[S_XMP0], cs[S_XMP1]
    channel(cp, h, xmp0, xmp1, psi, r, rp, w_p, cen_p, mean_p, scale_p, beta_p, xb, z, ebuf,
            kbits, res, psi)
    vp, vbar_p, vad_p, ep, edp = res[0], res[1], res[2], res[3], res[4]
    izz, nrr, nur, nuv = cp[C_IZZ], cp[C_NRR], cp[C_NUR], cp[C_NUV]
    rgain, rlim = cp[C_RGAIN], cp[C_RLIM]
    u_eff = max(abs(u), cp[C_MINU])
    need = izz * vp - nrr * r * abs(r) - nur * u * r - nuv * u * v
    delta = need / (rgain * u_eff * u_eff)
    delta = min(max(delta, -rlim), rlim)
    rudder_cmd = delta
    vach_p = (nrr * r * abs(r) + nur * u * r + nuv * u * v + rgain * u * u * delta) / izz
    sat_s = abs(vs - vach_s) > 1e-9
    sat_p = abs(vp - vach_p) > 1e-9
    ramp = t < cp[C_TRAMP] or t >= cp[C_TSTOP]  # controllers.DIController.update
    has_s, has_p = cp[CH_HAS_EL] != 0.0, cp[h + CH_HAS_EL] != 0.0
    learned_s = learned_part(w_s, w0_s, beta_s, has_s)[1]
    learned_p = learned_part(w_p, w0_p, beta_p, has_p)[1]
    act_s = adapt(cp, 0, w_s, w0_s, beta_s, es, eds, sat_s, ebuf, ramp)
    act_p = adapt(cp, h, w_p, w0_p, beta_p, ep, edp, sat_p, ebuf, ramp)
    hedging = cp[C_HEDGE] != 0.0
    hs = (vs - vach_s) if hedging else 0.0
    hp = (vp - vach_p) if hedging else 0.0
    acc_in = cp[CH_KP] * rs - hs
    cs[S_XMS0] = cp[CH_P00] * xms0 + cp[CH_P01] * xms1 + cp[CH_G0] * acc_in
    cs[S_XMS1] = cp[CH_P10] * xms0 + cp[CH_P11] * xms1 + cp[CH_G1] * acc_in
    acc_in = cp[h + CH_KP] * rp - hp
    cs[S_XMP0] = cp[h + CH_P00] * xmp0 + cp[h + CH_P01] * xmp1 + cp[h + CH_G0] * acc_in
    cs[S_XMP1] = cp[h + CH_P10] * xmp0 + cp[h + CH_P11] * xmp1 + cp[h + CH_G1] * acc_in
    if cp[C_WFILT] <= 0.0:
        cs[S_PSI] = st_psi + wrap_pi(y[2] - st_psi)
    else:
        cs[S_PSI] = psi
    trajectory_at(t, tp, d)
    cmd[0] = shaft_cmd
    cmd[1] = rudder_cmd
    vals = (ref[0], ref[1], ref[2], xms0, xms1, es, eds, vs, vbar_s, vad_s, vach_s,
            psi, ref[5], xmp0, xmp1, ep, edp, vp, vbar_p, vad_p, vach_p)
    for q in range(21):
        out[q] = vals[q]
    out[21] = norm(w_s, cp[CH_HAS_EL] != 0.0)
    out[22] = norm(w_p, cp[h + CH_HAS_EL] != 0.0)
    out[23] = act_s
    out[24] = act_p
    out[25] = ref[8]
    out[26] = ref[9]
    out[27] = d[0]
    out[28] = d[1]
    out[29] = ref[11]
    out[30] = ref[12]
    out[31] = learned_part(w_s, w0_s, beta_s, has_s)[0]
    out[32] = learned_part(w_p, w0_p, beta_p, has_p)[0]
    out[33] = learned_s
    out[34] = learned_p


@_jit
def pid_update(t, y, cs, cp, tp, gp, work, cmd, out):
    """PIDController.update."""
    d = work[0:8]
    ref = work[8:21]
    period = cp[C_PERIOD]
    guidance(t, y, tp, gp, period, cs, d, ref)
    psi = cs[S_PSI] + wrap_pi(y[2] - cs[S_PSI])
    e = ref[5] - psi
    ed = ref[6] - y[5]
    lim = cp[C_PID_LIM]
    int_psi = min(max(cs[S_INTPSI] + e * period, -lim), lim)
    rudder = -(cp[C_PID_KP] * e + cp[C_PID_KI] * int_psi + cp[C_PID_KD] * ed)
    rlim = cp[C_RLIM]
    rudder = min(max(rudder, -rlim), rlim)
    u_ref = max(0.0, ref[10] - cp[C_PID_KALONG] * ref[8])
    eu = u_ref - y[3]
    n_trim = math.sqrt(max(0.0, -cp[C_XUU] * u_ref * u_ref) / cp[C_KT])
    ulim = cp[C_PID_ULIM]
    int_u = min(max(cs[S_INTU] + eu * period, -ulim), ulim)
    shaft = n_trim + cp[C_PID_KPU] * eu + cp[C_PID_KIU] * int_u
    nmax = cp[C_NMAX]
    shaft = min(max(shaft, -nmax), nmax)
    trajectory_at(t, tp, d)
    cmd[0] = shaft
    cmd[1] = rudder
    out[0] = psi
    out[1] = ref[5]
    out[2] = e
    out[3] = u_ref
    out[4] = eu
    out[5] = ref[8]
    out[6] = ref[9]
    out[7] = d[0]
    out[8] = d[1]
    cs[S_PSI] = psi
    cs[S_INTPSI] = int_psi
    cs[S_INTU] = int_u


@_jit
def measure(x, cn, ce, bias, std, noisy, noise_row, y):
    """sensors.measure with the sample's noise row drawn beforehand."""
    psi, u, v = x[2], x[3], x[4]
    c, s = math.cos(psi), math.sin(psi)
    y[0] = x[0]
    y[1] = x[1]
    y[2] = psi
    y[3] = u
    y[4] = v
    y[5] = x[5]
    y[6] = c * u - s * v + cn
    y[7] = s * u + c * v + ce
    y[8] = x[6]
    y[9] = x[7]
    for q in range(10):
        y[q] += bias[q]
    if noisy:
        for q in range(10):
            y[q] += std[q] * noise_row[q]


@_jit
def closed_loop(n, period, substeps, x0, vp, cur_speed, cur_dir, cur_dt, has_current, steps,
                faults, fnoise, has_waves, wv, strip_x, strip_vol, strip_volx, uniform, strip_dx,
                coef_axial, coef_lateral, bias, std, noisy, noise, kind, cs, yf, cp, tp, gp, w_s, w_p, w0_s,
                w0_p, cen_s, mean_s, scale_s, cen_p, mean_p, scale_p, div_mode, div_bound, div_tp,
                div_ref, log):
    """loop.simulate: ZOH controller, RK4 substeps, one log row per sample.

    ``steps`` (n, 5): current-step faults (see ``current_ned``); ``faults`` (m, 5): measurement
    and command faults (see ``measurement_faults``), ``fnoise`` the noise bursts' draws.

    ``vp``: the vehicle's parameters (N_VEHICLE), or those followed by the changed vehicle's
    and the time from which it applies (2 N_VEHICLE + 1; Plant.vehicle_at): each RK4 stage
    uses the set of its own time.

    kind: 1 DI controller, 2 PID. div_mode: 0 none, 1 trajectory ``div_tp``, 2 positions
    ``div_ref`` (n+1, 2). Returns (last index, status: 0 ok, 1 nonfinite, 2 diverged, err).
    ``cs``, ``yf``, ``w_s``, ``w_p`` are the controller state after ``initial_state`` and are
    updated in place.
    """
    x = x0.copy()
    nv = N_VEHICLE
    v_a = vp[:nv]
    v_b = vp[nv:2 * nv] if vp.shape[0] > nv else vp[:nv]
    t_change = vp[2 * nv] if vp.shape[0] > nv else math.inf
    xs = np.empty(8)
    k1 = np.empty(8)
    k2 = np.empty(8)
    k3 = np.empty(8)
    k4 = np.empty(8)
    y = np.empty(10)
    cmd = np.empty(2)
    cbuf = np.empty(2)
    tau = np.empty(3)
    work = np.empty(48)
    dpos = np.empty(8)
    wbuf = np.empty((9, max(wv.shape[1], 1)))
    wa = np.zeros(3)
    n_out = N_DI_OUT if kind == 1 else N_PID_OUT
    out = np.empty(n_out)
    beta_s = np.empty(w_s.shape[0])
    beta_p = np.empty(w_p.shape[0])
    ebuf = np.empty(max(w_s.shape[0], w_p.shape[0]))
    kbits = np.empty(ebuf.shape[0], dtype=np.int64)
    h = period / substeps
    width = 20 + n_out
    has_faults = faults.shape[0] > 0
    fstate = np.zeros((5, max(10, faults.shape[0])))
    ptr = 0
    # sample 0 was measured by the caller for initial_state: redo it identically (same noise row)
    for k in range(n + 1):
        t = k * period
        current_ned(t, cur_speed, cur_dir, cur_dt, has_current, steps, cbuf)
        measure(x, cbuf[0], cbuf[1], bias, std, noisy, noise[k if noisy else 0], y)
        if has_faults:
            ptr = measurement_faults(t, y, faults, fstate, fnoise, ptr)
        if kind == 1:
            di_update(t, y, cs, yf, cp, tp, gp, w_s, w_p, w0_s, w0_p, cen_s, mean_s, scale_s,
                      cen_p, mean_p, scale_p, beta_s, beta_p, ebuf, kbits, work, cmd, out)
        else:
            pid_update(t, y, cs, cp, tp, gp, work, cmd, out)
        if has_faults:
            command_faults(t, cmd, faults)
        row = log[k]
        finite = True
        for q in range(8):
            row[q] = x[q]
        row[8] = cmd[0]
        row[9] = cmd[1]
        for q in range(10):
            row[10 + q] = y[q]
        for q in range(n_out):
            row[20 + q] = out[q]
        for q in range(width):
            if not math.isfinite(row[q]):
                finite = False
                break
        if not finite:
            return k, 1, 0.0
        if div_mode != 0:
            if div_mode == 1:
                trajectory_at(t, div_tp, dpos)
                xr, yr = dpos[0], dpos[1]
            else:
                xr, yr = div_ref[k, 0], div_ref[k, 1]
            err = math.hypot(x[0] - xr, x[1] - yr)
            if err > div_bound:
                return k, 2, err
        if k == n:
            break
        for i in range(substeps):
            ti = t + i * h
            hh = 0.5 * h
            v0 = v_a if ti < t_change else v_b
            vm = v_a if ti + hh < t_change else v_b
            v1 = v_a if ti + h < t_change else v_b
            derivative(ti, x, cmd, v0, cur_speed, cur_dir, cur_dt, has_current, steps,
                       has_waves, wv, strip_x, strip_vol, strip_volx, uniform, strip_dx,
                       coef_axial, coef_lateral, True, wbuf, wa, cbuf, tau, k1)
            for q in range(8):
                xs[q] = x[q] + hh * k1[q]
            derivative(ti + hh, xs, cmd, vm, cur_speed, cur_dir, cur_dt, has_current, steps,
                       has_waves, wv, strip_x, strip_vol, strip_volx, uniform, strip_dx,
                       coef_axial, coef_lateral, False, wbuf, wa, cbuf, tau, k2)
            for q in range(8):
                xs[q] = x[q] + hh * k2[q]
            derivative(ti + hh, xs, cmd, vm, cur_speed, cur_dir, cur_dt, has_current, steps,
                       has_waves, wv, strip_x, strip_vol, strip_volx, uniform, strip_dx,
                       coef_axial, coef_lateral, False, wbuf, wa, cbuf, tau, k3)
            for q in range(8):
                xs[q] = x[q] + h * k3[q]
            derivative(ti + h, xs, cmd, v1, cur_speed, cur_dir, cur_dt, has_current, steps,
                       has_waves, wv, strip_x, strip_vol, strip_volx, uniform, strip_dx,
                       coef_axial, coef_lateral, False, wbuf, wa, cbuf, tau, k4)
            h6 = h / 6.0
            for q in range(8):
                x[q] = x[q] + h6 * (k1[q] + 2.0 * k2[q] + 2.0 * k3[q] + k4[q])
    return n, 0, 0.0


@_jit
def di_update_batch(times, ys, cs, yf, cp, tp, gp, w_s, w_p, w0_s, w0_p, cen_s, mean_s, scale_s,
                    cen_p, mean_p, scale_p):
    """Run ``di_update`` over a sequence of measurements (benchmark of one update)."""
    beta_s = np.empty(w_s.shape[0])
    beta_p = np.empty(w_p.shape[0])
    ebuf = np.empty(max(w_s.shape[0], w_p.shape[0]))
    kbits = np.empty(ebuf.shape[0], dtype=np.int64)
    work = np.empty(48)
    cmd = np.empty(2)
    out = np.empty(N_DI_OUT)
    acc = 0.0
    for k in range(times.shape[0]):
        di_update(times[k], ys[k], cs, yf, cp, tp, gp, w_s, w_p, w0_s, w0_p, cen_s, mean_s,
                  scale_s, cen_p,
                  mean_p, scale_p, beta_s, beta_p, ebuf, kbits, work, cmd, out)
        acc += cmd[1]
    return acc
