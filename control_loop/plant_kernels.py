"""The loop's compiled kernels (numba, nopython, ``cache=True``): one sample of the no-slip
Lagrange model with dry friction, integrated by fixed-step RK4 under zero-order hold; and (from
``control_loop.filter_kernels``, ``filt``) the Kalman filter's update and predict, a latency
bank's filters stacked, (from ``control_loop.controller_kernels``, ``ctl``) the default
controller's feedback law.

What this module is for: :func:`control_loop.simulate.rk4_zoh` with the default right-hand side
(``control_loop.lagrange.rhs``), and :func:`control_loop.simulate.rk4_zoh_motor` (the plant with
the motor's lag), in one call per sample. The arithmetic is the reference's, in
the same order (``lagrange._accelerations``, ``friction.stribeck``, ``rk4_zoh``'s stages), and
``math``'s sin, cos, tanh and exp are the C library's here as in Python: the states agree
bit for bit (the tests compare). Import it only through
:data:`control_loop.compiled.PLANT_KERNELS` (it imports numba). Not for the model's derivation
(``control_loop.lagrange``).

``p`` packs the :class:`control_loop.params.PlantParams` fields the model reads
(:func:`pack`'s order).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit
from numba import types as nt

from control_loop import controller_kernels as ctl      # (one kernel set for the loop)
from control_loop import filter_kernels as filt
from control_loop.controller_kernels import SIGNATURES as _CONTROLLER_SIGNATURES
from control_loop.filter_kernels import SIGNATURES as _FILTER_SIGNATURES

_JIT = dict(cache=True, nogil=True, error_model="numpy")

#: PlantParams fields in the order of the packed array
FIELDS = ("m_ball_kg", "g_mps2", "h_ball_m", "r_roll_m", "R_ball_m", "I_w_kgm2", "l_m", "M_beam_kg",
          "beam_cg_below_pivot_m", "k_Npm", "b_Nspm", "bearing_coulomb_Nm", "bearing_stribeck_Nm",
          "bearing_stribeck_radps", "bearing_reg_radps", "rolling_resistance", "rolling_reg_mps")


def pack(params) -> np.ndarray:
    """The fields of ``params`` (a PlantParams) the kernels read, float64, in FIELDS' order."""
    return np.array([float(getattr(params, f)) for f in FIELDS])


@njit(**_JIT)
def _rhs(x, xd, a, ad, u, p):
    """lagrange.rhs: (x'dot, x'ddot, alphadot, alphaddot), the reference's operations in order."""
    m, g, h, r = p[0], p[1], p[2], p[3]
    R = p[4]
    I_b = 0.4 * m * R * R
    sa, ca = math.sin(a), math.cos(a)
    a1 = m + I_b / (r * r)
    c = m * h + I_b / r
    J = p[5] + m * h * h + I_b + m * x * x
    f_x = m * x * ad * ad + m * g * sa
    l = p[6]
    f_a = (u * l * ca - 2.0 * m * x * xd * ad + m * g * (x * ca + h * sa)
           - p[7] * g * p[8] * sa
           - (p[9] * a + p[10] * ad) * l * l)
    f_c, f_s, v_s, v_reg = p[11], p[12], p[13], p[14]
    if f_c > 0.0 or f_s > 0.0:
        q = ad / v_s
        f_a -= (f_c + f_s * math.exp(-(q * q))) * math.tanh(ad / v_reg)     # friction.stribeck
    N0 = m * (g * ca - h * ad * ad - 2.0 * xd * ad)
    q = -p[15] * math.tanh(xd / p[16]) if p[15] else 0.0
    c_x = c + q * m * x
    rhs_x = f_x + q * N0
    det = a1 * J - c * c_x
    xdd = (J * rhs_x - c_x * f_a) / det
    add = (a1 * f_a - c * rhs_x) / det
    return xd, xdd, ad, add


@njit(**_JIT)
def rk4_zoh(x0, x1, x2, x3, u, p, Ts, substeps):
    """simulate.rk4_zoh with lagrange.rhs: the state after one sample with the force held."""
    h = Ts / substeps
    for _ in range(substeps):
        k10, k11, k12, k13 = _rhs(x0, x1, x2, x3, u, p)
        k20, k21, k22, k23 = _rhs(x0 + 0.5 * h * k10, x1 + 0.5 * h * k11, x2 + 0.5 * h * k12,
                                  x3 + 0.5 * h * k13, u, p)
        k30, k31, k32, k33 = _rhs(x0 + 0.5 * h * k20, x1 + 0.5 * h * k21, x2 + 0.5 * h * k22,
                                  x3 + 0.5 * h * k23, u, p)
        k40, k41, k42, k43 = _rhs(x0 + h * k30, x1 + h * k31, x2 + h * k32, x3 + h * k33, u, p)
        w = h / 6.0
        x0 = x0 + w * (k10 + 2.0 * k20 + 2.0 * k30 + k40)
        x1 = x1 + w * (k11 + 2.0 * k21 + 2.0 * k31 + k41)
        x2 = x2 + w * (k12 + 2.0 * k22 + 2.0 * k32 + k42)
        x3 = x3 + w * (k13 + 2.0 * k23 + 2.0 * k33 + k43)
    return x0, x1, x2, x3


@njit(**_JIT)
def _force_rate(F, u, tau, slew):
    """motor.force_rate: the belt force's lag towards the command, slew-limited."""
    rate = (u - F) / tau
    return slew if rate > slew else (-slew if rate < -slew else rate)


@njit(**_JIT)
def rk4_zoh_motor(x0, x1, x2, x3, x4, u, p, tau, slew, Ts, substeps):
    """simulate.rk4_zoh_motor: plant + motor ``[x', x'dot, alpha, alphadot, F]`` after one
    sample with the command ``u`` held; the belt force ``x4`` drives the plant."""
    h = Ts / substeps
    for _ in range(substeps):
        k10, k11, k12, k13 = _rhs(x0, x1, x2, x3, x4, p)
        k14 = _force_rate(x4, u, tau, slew)
        y0, y1, y2, y3, y4 = (x0 + 0.5 * h * k10, x1 + 0.5 * h * k11, x2 + 0.5 * h * k12,
                              x3 + 0.5 * h * k13, x4 + 0.5 * h * k14)
        k20, k21, k22, k23 = _rhs(y0, y1, y2, y3, y4, p)
        k24 = _force_rate(y4, u, tau, slew)
        y0, y1, y2, y3, y4 = (x0 + 0.5 * h * k20, x1 + 0.5 * h * k21, x2 + 0.5 * h * k22,
                              x3 + 0.5 * h * k23, x4 + 0.5 * h * k24)
        k30, k31, k32, k33 = _rhs(y0, y1, y2, y3, y4, p)
        k34 = _force_rate(y4, u, tau, slew)
        y0, y1, y2, y3, y4 = (x0 + h * k30, x1 + h * k31, x2 + h * k32, x3 + h * k33, x4 + h * k34)
        k40, k41, k42, k43 = _rhs(y0, y1, y2, y3, y4, p)
        k44 = _force_rate(y4, u, tau, slew)
        w = h / 6.0
        x0 = x0 + w * (k10 + 2.0 * k20 + 2.0 * k30 + k40)
        x1 = x1 + w * (k11 + 2.0 * k21 + 2.0 * k31 + k41)
        x2 = x2 + w * (k12 + 2.0 * k22 + 2.0 * k32 + k42)
        x3 = x3 + w * (k13 + 2.0 * k23 + 2.0 * k33 + k43)
        x4 = x4 + w * (k14 + 2.0 * k24 + 2.0 * k34 + k44)
    return x0, x1, x2, x3, x4


_f64 = nt.float64
# (the filter's first: its update and correction are the largest; a first run's helper takes
# the list from its end while this process compiles them)
SIGNATURES = _FILTER_SIGNATURES + _CONTROLLER_SIGNATURES + [
    (rk4_zoh, [nt.UniTuple(_f64, 4)(_f64, _f64, _f64, _f64, _f64, nt.Array(_f64, 1, "C"), _f64, nt.int64)]),
    (rk4_zoh_motor, [nt.UniTuple(_f64, 5)(_f64, _f64, _f64, _f64, _f64, _f64, nt.Array(_f64, 1, "C"),
                                          _f64, _f64, _f64, nt.int64)]),
]


#: each listed kernel's compile time, s (one after the other from an empty cache, this project's
#: 2-core machine, `benchmarks/bench_startup.py --per-kernel`): only their order matters, for the first run's pool
#: (``calibration.compiled._schedule``: the longest first; under 0.3 s compiled by every process)
COMPILE_SECONDS = {"stack_correct": 3.7, "stack_predict": 0.45, "incremental_law": 1.3, "rk4_zoh": 0.37,
                   "rk4_zoh_motor": 0.24}
