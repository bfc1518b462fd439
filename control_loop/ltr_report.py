"""The LTR report of ``ballbeam design --ltr``: sweep q^2, show what recovery buys and costs.

Library function ``ltr_report()`` returns a ``LtrReport`` with ``to_text()`` / ``to_dict()``.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["LtrReport", "ltr_report", "DEFAULT_Q2"]

DEFAULT_Q2 = tuple(10.0 ** k for k in range(-6, 9))


@dataclass(frozen=True)
class LtrReport:
    """Sweep results plus the numbers that explain them."""

    K: np.ndarray
    target: object
    rows: tuple
    chosen_q2: float
    sigma_m: float
    rhp_zero_radps: float
    unstable_pole_radps: float
    ms_bound: float
    discrete_zeros: np.ndarray
    explanation: str = ""
    notes: tuple = field(default_factory=tuple)
    angle_K: np.ndarray | None = None
    angle_target: object = None
    angle_rows: tuple = ()
    angle_chosen_q2: float = float("nan")
    angle_explanation: str = ""

    def to_dict(self) -> dict:
        t = self.target
        return {
            "K": self.K.ravel().tolist(),
            "target": {"gm_low": t.gain_margin_low, "gm_high": t.gain_margin_high,
                       "pm_deg": t.phase_margin_deg, "disk_margin": t.disk_margin, "Ms": t.Ms},
            "sweep": [r for r in self.rows],
            "chosen_q2": self.chosen_q2,
            "sigma_m": self.sigma_m,
            "rhp_zero_radps": self.rhp_zero_radps,
            "unstable_pole_radps": self.unstable_pole_radps,
            "ms_lower_bound": self.ms_bound,
            "discrete_zeros": [str(complex(z)) for z in self.discrete_zeros],
            "explanation": self.explanation,
            "with_encoder": None if self.angle_K is None else {
                "K": self.angle_K.ravel().tolist(),
                "target": {"gm_low": self.angle_target.gain_margin_low,
                           "gm_high": self.angle_target.gain_margin_high,
                           "pm_deg": self.angle_target.phase_margin_deg,
                           "disk_margin": self.angle_target.disk_margin,
                           "Ms": self.angle_target.Ms},
                "sweep": list(self.angle_rows),
                "chosen_q2": self.angle_chosen_q2,
                "explanation": self.angle_explanation,
            },
        }

    @staticmethod
    def _table(rows, chosen) -> list[str]:
        hdr = (f"{'q^2':>8} {'err all':>8} {'err<10':>7} {'GM low':>13} {'GM high':>13} "
               f"{'PM deg':>11} {'disk':>6} {'Ms':>6} {'u N/mm':>8}")
        out = [hdr, "-" * len(hdr)]
        for r in rows:
            mark = " <- used" if np.isclose(r["q2"], chosen) else ""
            out.append(
                f"{r['q2']:>8.0e} {r['recovery_error']:>8.3f} {r['recovery_error_band']:>7.3f} "
                f"{r['gm_low']:>6.3f}|{r['gm_low_eig']:<6.3f} {r['gm_high']:>6.3f}|{r['gm_high_eig']:<6.3f} "
                f"{r['pm_deg']:>5.1f}|{r['pm_eig_deg']:<5.1f} {r['disk_margin']:>6.3f} {r['Ms']:>6.2f} "
                f"{r['u_rms_N_per_mm']:>8.3f}{mark}")
        return out

    @staticmethod
    def _target_line(K, t) -> list[str]:
        return [f"LQR gain K = {np.array2string(np.ravel(K), precision=3)}",
                f"target loop K (zI-A)^-1 B: GM {t.gain_margin_low:.3f} .. {t.gain_margin_high:.3f}, "
                f"PM {t.phase_margin_deg:.1f} deg, disk margin {t.disk_margin:.3f}, Ms {t.Ms:.3f}"]

    def to_text(self) -> str:
        out = ["LQG/LTR at the plant input (discrete, current-estimator form, Ts = 0.05 s)",
               "",
               "1. The paper's loop: ball position only, design model eq. 35",
               *self._target_line(self.K, self.target),
               f"Kalman filter: Q = q^2 Bd Bd^T, R = ({self.sigma_m * 1e3:.2f} mm)^2",
               "columns: recovery error max|L-LT|/|1+LT| over 0..Nyquist and over w <= 10 rad/s;",
               "GM = stable gain range, grid | closed-loop eigenvalue scan; PM grid | complex-gain",
               "eigenvalue scan; disk = balanced disk margin; u N/mm = RMS force per mm RMS of",
               "white position noise", ""]
        out += self._table(self.rows, self.chosen_q2)
        out += ["", self.explanation]
        if self.angle_K is not None:
            out += ["", "2. Not in the paper: the filter also reads the beam-angle encoder "
                        "(lqg-ltr-angle), linearised Lagrange model",
                    *self._target_line(self.angle_K, self.angle_target),
                    "Kalman filter: Q = Q0 + q^2 Bd Bd^T, Q0 on the ball velocity; R = diag(position, "
                    "angle) variances", ""]
            out += self._table(self.angle_rows, self.angle_chosen_q2)
            out += ["", self.angle_explanation]
        return "\n".join(out)


def ltr_report(q2_values=DEFAULT_Q2, design=None) -> LtrReport:
    """Sweep q^2 for the LQG/LTR design of ``control_loop.controllers.LqgLtrDesign``."""
    import control

    from control_loop.controllers import LqgLtrDesign, design_model, lqr_gain
    from control_loop.ltr import (default_grid, ltr_sweep, rhp_zero_sensitivity_bound,
                                  target_margins)
    from control_loop.paper import A_PAPER, B_PAPER, C_PAPER

    d = LqgLtrDesign() if design is None else design
    m = design_model()
    K = lqr_gain(m.A, m.B, np.diag(d.Q_diag), d.R_lqr)
    omega = default_grid(m.Ts_s, 3000)
    q2s = sorted(set(list(q2_values) + [d.q2]))
    points = ltr_sweep(m.A, m.B, m.C, K, q2s, d.sigma_m ** 2, m.Ts_s, omega_rad_s=omega)
    target = target_margins(m.A, m.B, K, m.Ts_s, omega)
    zc = np.asarray(control.ss(A_PAPER, B_PAPER, C_PAPER, 0).zeros())
    z_rhp = float(np.max(zc.real))
    pc = np.linalg.eigvals(A_PAPER)
    p_rhp = float(np.max(pc.real))
    zd = np.asarray(control.ss(m.A, m.B, m.C, 0, m.Ts_s).zeros())
    bound = rhp_zero_sensitivity_bound(z_rhp, p_rhp)
    rows = tuple(p.as_row() for p in points)
    best_ms = min(r["Ms"] for r in rows)
    explanation = (
        f"Why full recovery is impossible here: the plant has a right-half-plane zero at "
        f"+{z_rhp:.2f} rad/s (discrete {np.max(zd.real):.4f}, outside the unit circle) - the "
        f"beam's angular acceleration first pushes the ball the wrong way (B[1] = -0.0633). "
        f"Recovery works by the filter inverting the plant's zeros; an outside zero cannot be "
        f"inverted without an unstable cancellation, so as q^2 grows the loop tends to the "
        f"target times an all-pass factor, not to the target: the recovery error below "
        f"10 rad/s stalls at {min(r['recovery_error_band'] for r in rows):.2f} (0 would be "
        f"full recovery; it is 0 to rounding on a "
        f"minimum-phase variant, see tests/test_ltr.py). With the unstable pole at "
        f"+{p_rhp:.2f} rad/s, ANY controller has Ms >= |z+p|/|z-p| = {bound:.2f}; the LQR "
        f"target (state feedback) is not bound by it, Ms {target.Ms:.2f}, but the output-"
        f"feedback loop reaches only Ms {best_ms:.2f} at best in this sweep. The large-q^2 "
        f"filter also cancels the sampling zero at {np.min(zd.real):.3f}, so the control rings "
        f"near the Nyquist rate and the force per mm of sensor noise keeps growing. The design "
        f"uses a partial recovery, q^2 = {d.q2:g}: margins close to the sweep's plateau at a "
        f"fraction of its noise gain.")
    # 2. with the encoder
    from control_loop.controllers import LqgLtrAngleDesign, physical_design_model

    da = LqgLtrAngleDesign()
    pm = physical_design_model(m.Ts_s)
    Ka = lqr_gain(pm.A, pm.B, np.diag(da.Q_diag), da.R_lqr)
    Ra = np.diag([da.sigma_m ** 2, da.encoder_sigma_rad ** 2])
    Q0 = np.diag([0.0, da.ball_velocity_sigma_mps ** 2, 0.0, 0.0])
    q2a = sorted(set(list(q2_values) + [da.q2]))
    pa = ltr_sweep(pm.A, pm.B, pm.C, Ka, q2a, Ra, m.Ts_s, Q0=Q0, omega_rad_s=omega)
    ta = target_margins(pm.A, pm.B, Ka, m.Ts_s, omega)
    arows = tuple(p.as_row() for p in pa)
    amin = min(r["recovery_error"] for r in arows)
    aexpl = (
        f"With the angle measured the plant seen by the filter, u -> [x', alpha], has no "
        f"transmission zero: a zero must block both outputs, and u -> alpha has its zeros at "
        f"-0.97 and a pair at 1.00, not at 2.60. With C Bd != 0 recovery converges: error "
        f"{amin:.1e} at the top of the sweep, margins equal to the target's. q^2 = {da.q2:g} "
        f"is used; Q0 "
        f"(ball velocity, {da.ball_velocity_sigma_mps:g} m/s per sample) sets the position-noise "
        f"floor of the force, and lets the filter accept a push on the ball.")
    return LtrReport(K=K, target=target, rows=rows, chosen_q2=d.q2, sigma_m=d.sigma_m,
                     rhp_zero_radps=z_rhp, unstable_pole_radps=p_rhp, ms_bound=bound,
                     discrete_zeros=zd, explanation=explanation, angle_K=Ka, angle_target=ta,
                     angle_rows=arows, angle_chosen_q2=da.q2, angle_explanation=aexpl)
