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
        }

    def to_text(self) -> str:
        t = self.target
        out = ["LQG/LTR at the plant input (discrete, current-estimator form), design model eq. 35, Ts = 0.05 s",
               f"LQR gain K = {np.array2string(self.K.ravel(), precision=3)}",
               f"target loop K (zI-A)^-1 B: GM {t.gain_margin_low:.3f} .. {t.gain_margin_high:.3f}, "
               f"PM {t.phase_margin_deg:.1f} deg, disk margin {t.disk_margin:.3f}, Ms {t.Ms:.3f}",
               f"Kalman filter: Q = q^2 Bd Bd^T, R = ({self.sigma_m * 1e3:.2f} mm)^2",
               "", "GM: stable gain range (grid | eigenvalue scan); PM: grid | complex-gain eigenvalue scan",
               ""]
        hdr = (f"{'q^2':>8} {'recov.err':>9} {'GM low':>13} {'GM high':>13} {'PM deg':>13} "
               f"{'disk':>6} {'Ms':>6} {'u N/mm':>8}")
        out.append(hdr)
        out.append("-" * len(hdr))
        for r in self.rows:
            mark = " <- used" if np.isclose(r["q2"], self.chosen_q2) else ""
            out.append(
                f"{r['q2']:>8.0e} {r['recovery_error']:>9.3f} "
                f"{r['gm_low']:>6.3f}|{r['gm_low_eig']:<6.3f} {r['gm_high']:>6.3f}|{r['gm_high_eig']:<6.3f} "
                f"{r['pm_deg']:>6.1f}|{r['pm_eig_deg']:<6.1f} {r['disk_margin']:>6.3f} {r['Ms']:>6.2f} "
                f"{r['u_rms_N_per_mm']:>8.3f}{mark}")
        out.append("")
        out.append(self.explanation)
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
    err = [r["recovery_error"] for r in rows]
    explanation = (
        f"Why full recovery is impossible here: the plant has a right-half-plane zero at "
        f"+{z_rhp:.2f} rad/s (discrete {np.max(zd.real):.4f}, outside the unit circle) - the "
        f"beam's angular acceleration first pushes the ball the wrong way (B[1] = -0.0633). "
        f"Recovery works by the filter inverting the plant's zeros; an outside zero cannot be "
        f"inverted without an unstable cancellation, so as q^2 grows the loop tends to the "
        f"target times an all-pass factor, not to the target: the recovery error stays at "
        f"{min(err):.2f} or more (0 would be full recovery; it is 0 to rounding on a "
        f"minimum-phase variant, see tests/test_ltr.py). With the unstable pole at "
        f"+{p_rhp:.2f} rad/s, ANY controller has Ms >= |z+p|/|z-p| = {bound:.2f}; the LQR "
        f"target (state feedback) is not bound by it, Ms {target.Ms:.2f}, but the output-"
        f"feedback loop reaches only Ms {best_ms:.2f} at best in this sweep. The large-q^2 "
        f"filter also cancels the sampling zero at {np.min(zd.real):.3f}, so the control rings "
        f"near the Nyquist rate and the force per mm of sensor noise keeps growing. The design "
        f"uses a partial recovery, q^2 = {d.q2:g}: margins close to the sweep's plateau at a "
        f"fraction of its noise gain.")
    return LtrReport(K=K, target=target, rows=rows, chosen_q2=d.q2, sigma_m=d.sigma_m,
                     rhp_zero_radps=z_rhp, unstable_pole_radps=p_rhp, ms_bound=bound,
                     discrete_zeros=zd, explanation=explanation)
