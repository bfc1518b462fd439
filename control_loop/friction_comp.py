"""Coulomb-friction compensation for the beam bearing: from the rate the loop is about to give
the beam, at a level learnt while it turns.

What this module is for: the force the default controller (``control_loop.camera_lqg``) adds
to cancel the bearing's dry friction, which a linear loop otherwise meets as a dead zone of
+/-0.3 N (the breakaway) at every reversal of the beam: the beam sticks, the ball rolls off,
the loop hunts. Two choices make it work with a camera in the loop:

* **Which direction.** Friction opposes the motion; a stuck beam has no motion to read the
  direction from. The compensation therefore uses the rate the beam is *about to* have,
  ``w = alphadot_hat + T alphaddot_cmd``: the estimated rate plus the angular acceleration the
  loop's command asks for (the linear model's, friction-free) over one sample ``T``. A stuck
  beam the loop wants to turn gets its breakaway force in that direction; a turning beam gets
  it along its rate. ``level * tanh(w / w_c)`` with a small ``w_c``.
* **How much.** The level is not assumed: it starts at 0 and is learnt online from the
  estimator's input-disturbance state ``d_hat`` (what the model still misses, the
  compensation included): while the beam clearly turns (``|alphadot_hat| > w_adapt``), ``d_hat``
  along the direction of motion is friction not yet cancelled, and
  ``level += -gamma d_hat sign(alphadot_hat)`` (clipped to ``[0, max]``). On a rig without dry
  friction the level stays near 0 (a fixed level would then push the loop into a limit cycle
  of its own). The breakaway excess at low speed is assumed to be ``static_ratio`` of the
  level (the shape of the Stribeck curve, ``exp(-(w / w_s)^2)``; 0.5: static friction 1.5 x
  Coulomb, common for greased gears), its size is learnt with the level.

What it is not for: the ball's rolling resistance (acts on the ball; the position integrator
takes it) or the estimator (``control_loop.kalman``). The estimator is to be told the force
*without* the compensation, so that ``d_hat`` is the residual (told the whole force, ``d_hat``
would learn the friction itself and cancelling both would cancel it twice).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["FrictionCompensation", "CoulombCompensator"]


@dataclass(frozen=True)
class FrictionCompensation:
    """Parameters of :class:`CoulombCompensator` (force at the belt, N; beam rate, rad/s).

    Attributes
    ----------
    level_prior_N : float
        Level before any learning (0: none assumed).
    rate_radps : float
        ``w_c`` of ``tanh(w / w_c)``: 10 mrad/s, half the estimator's rate noise on a stuck
        beam (~0.02 rad/s). Smaller values let that noise flip the compensation from sample
        to sample (belt-force chatter 0.23 N RMS at 5 mrad/s against 0.10 N, camera in the
        loop, 8 seeds); larger ones leave a stuck beam under-compensated (limit cycle 8 mm at
        20 mrad/s against 6 mm, ideal sensor, 2 seeds).
    adapt : float
        Learning gain ``gamma`` per sample (0: fixed level): 0.1 learns 0.2 N in ~1 s of
        turning.
    adapt_above_radps : float
        Learn only while the beam turns faster than this (0.1 rad/s: well above the Stribeck
        velocity, where the friction is its Coulomb level).
    max_N : float
        Upper bound of the learnt level.
    static_ratio : float
        Breakaway excess at rest as a fraction of the level.
    stribeck_radps : float
        Rate over which the excess fades.
    horizon_s : float or None
        ``T`` of the intended rate (None: the controller's sample time).
    """

    level_prior_N: float = 0.0
    rate_radps: float = 0.01
    adapt: float = 0.1
    adapt_above_radps: float = 0.1
    max_N: float = 0.5
    static_ratio: float = 0.5
    stribeck_radps: float = 0.05
    horizon_s: float | None = None

    def __post_init__(self) -> None:
        for name in ("level_prior_N", "adapt", "adapt_above_radps", "max_N", "static_ratio"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"FrictionCompensation.{name} must be >= 0, got {getattr(self, name)!r}")
        for name in ("rate_radps", "stribeck_radps"):
            if not getattr(self, name) > 0:
                raise ValueError(f"FrictionCompensation.{name} must be > 0, got {getattr(self, name)!r}")


class CoulombCompensator:
    """The compensation force of one loop, with its learnt level.

    Parameters
    ----------
    params : FrictionCompensation
    accel_row : (5,) array
        The beam's angular acceleration in the continuous model, ``alphaddot = row @ [x',
        x'dot, alpha, alphadot, F]`` (row 3 of the model with the motor's force as state 4).
    Ts_s : float
        Sample time (the default horizon).
    """

    def __init__(self, params: FrictionCompensation, accel_row: np.ndarray, Ts_s: float) -> None:
        self.params = params
        self.accel_row = np.asarray(accel_row, float).reshape(5).copy()
        self.horizon_s = float(Ts_s if params.horizon_s is None else params.horizon_s)
        self.level_N = float(params.level_prior_N)
        self.packed = self._pack()

    def _pack(self) -> np.ndarray:
        """The parameters the compiled law reads (``controller_kernels.FRICTION_FIELDS``'
        order: adapt, adapt_above_radps, max_N, static_ratio, stribeck_radps, rate_radps,
        horizon_s, and 2: the Stribeck term's exponent, :meth:`force`'s ``** 2``)."""
        p = self.params
        return np.array([p.adapt, p.adapt_above_radps, p.max_N, p.static_ratio,
                         p.stribeck_radps, p.rate_radps, self.horizon_s, 2.0], float)

    def reset(self) -> None:
        self.level_N = float(self.params.level_prior_N)

    def retune(self, params: FrictionCompensation, Ts_s: float) -> None:
        """New parameters, the learnt level kept: the friction is the rig's, whichever design
        compensates it (``control_loop.camera_lqg`` switches designs when it identifies more
        camera latency)."""
        self.params = params
        self.horizon_s = float(Ts_s if params.horizon_s is None else params.horizon_s)
        self.packed = self._pack()

    def learn(self, rate_hat_radps: float, d_hat_N: float) -> None:
        """One learning step from the estimated beam rate and input disturbance."""
        p = self.params
        if p.adapt and abs(rate_hat_radps) > p.adapt_above_radps:
            step = -p.adapt * d_hat_N * math.copysign(1.0, rate_hat_radps)
            self.level_N = min(max(self.level_N + step, 0.0), p.max_N)

    def intended_rate(self, x_hat: np.ndarray, command_N: float) -> float:
        """``alphadot_hat + T alphaddot(command)``, rad/s (``x_hat``: at least 4 states)."""
        acc = float(self.accel_row[:4] @ np.asarray(x_hat, float)[:4]) + self.accel_row[4] * command_N
        return float(x_hat[3]) + self.horizon_s * acc

    def force(self, x_hat: np.ndarray, command_N: float) -> float:
        """The compensation force (N) for the estimate and the loop's command."""
        if self.level_N == 0.0:
            return 0.0
        p = self.params
        w = self.intended_rate(x_hat, command_N)
        level = self.level_N * (1.0 + p.static_ratio * math.exp(-(w / p.stribeck_radps) ** 2))
        return level * math.tanh(w / p.rate_radps)
