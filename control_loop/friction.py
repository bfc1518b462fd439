"""Smoothly regularised friction laws: pure functions of a velocity, floats or numpy arrays.

Discontinuous Coulomb friction (``sign(v)``) makes an ODE solver chatter or stall at v = 0;
here ``sign`` is replaced by ``tanh(v / v_reg)``, which is exact for ``|v| >> v_reg`` and a
steep viscous law inside ``|v| < v_reg``. Sticking is then approximated by slow creep. A smaller
``v_reg`` is closer to true sticking and makes the equations stiffer.

The functions return the friction force (or torque) magnitude with the sign of ``v``: the
caller subtracts it, ``F_on_body = -friction(v_rel, ...)``. Which body, lever and normal force
belong to each law is the models' business (``control_loop.lagrange``, ``control_loop.newton``).
"""
from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike


def smooth_sign(v: ArrayLike, v_reg: float) -> ArrayLike:
    """``tanh(v / v_reg)``, the regularised ``sign(v)``.

    Parameters
    ----------
    v : float or array
        Relative velocity (any unit).
    v_reg : float
        Regularisation velocity (same unit as ``v``), > 0.

    Returns
    -------
    float or array
        In (-1, 1), slope ``1 / v_reg`` at 0.
    """
    if isinstance(v, float):
        return math.tanh(v / v_reg)
    return np.tanh(np.asarray(v) / v_reg)


def stribeck(v: ArrayLike, f_c: float, f_s: float, v_s: float, v_reg: float) -> ArrayLike:
    """Regularised Coulomb + Stribeck friction.

    ``(f_c + f_s exp(-(v / v_s)^2)) tanh(v / v_reg)``: the breakaway level ``f_c + f_s`` near
    ``|v| ~ 2 v_reg`` falls to the Coulomb level ``f_c`` for ``|v| >> v_s``.

    Parameters
    ----------
    v : float or array
        Relative velocity.
    f_c : float
        Coulomb level, >= 0.
    f_s : float
        Stribeck excess (static minus Coulomb), >= 0.
    v_s : float
        Stribeck velocity, > 0.
    v_reg : float
        Regularisation velocity, > 0 (should be well below ``v_s``).
    """
    if isinstance(v, float):
        return (f_c + f_s * math.exp(-((v / v_s) ** 2))) * math.tanh(v / v_reg)
    v = np.asarray(v)
    return (f_c + f_s * np.exp(-((v / v_s) ** 2))) * np.tanh(v / v_reg)


def viscous(v: ArrayLike, c: float) -> ArrayLike:
    """Viscous friction ``c v``."""
    return c * v


def stribeck_viscous(v: ArrayLike, f_c: float, f_s: float, v_s: float, v_reg: float,
                     c: float) -> ArrayLike:
    """Coulomb + Stribeck + viscous: ``stribeck(v, ...) + c v``."""
    return stribeck(v, f_c, f_s, v_s, v_reg) + c * v


def dissipated_power(v: ArrayLike, friction: ArrayLike) -> ArrayLike:
    """``friction * v``: the power a friction law takes out of the system (>= 0 for these laws)."""
    return friction * v
