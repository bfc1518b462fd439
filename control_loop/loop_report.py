"""The margins of every controller as the demo runs it: ``ballbeam design --loop``.

What this module is for: one table that says how robust each loop is where it matters - at the
plant input, on the plant the simulation runs (linearised Lagrange model, the motor's lag, the
camera's 27 ms latency, which every estimator models), at the sensor sigmas of the camera
(0.11 mm, 0.13 mrad), nominal and with one extra sample of camera delay the estimators do not
know - beside the same loops under the paper's assumptions (no latency, ideal force, design
sigma). Figures from our frequency grid, cross-checked by ``control.disk_margins`` on the same
loop and by closed-loop eigenvalues (stable or not, the delay margin by bisection). Plus the
default design's numbers (gains, closed-loop poles, what the physics allows). What it is not
for: the LTR sweep of the paper's design model (``control_loop.ltr_report``).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import control
import numpy as np

from control_loop.camera_lqg import CameraLqgDesign, camera_lqg_gains, camera_model, incremental_model
from control_loop.controllers import build_controller
from control_loop.loop_margins import delay_margin_samples, loop_margins
from control_loop.ltr import rhp_zero_sensitivity_bound
from control_loop.motor import BW500_MOTOR
from control_loop.paper import A_PAPER, B_PAPER, C_PAPER
from control_loop.params import PAPER
from control_loop.sensors import NOISE
from control_loop.timing import CAMERA_TIMING

__all__ = ["LoopRow", "LoopReport", "loop_report", "margin_row", "REPORT_CONTROLLERS"]

REPORT_CONTROLLERS = ("camera-lqg", "pole-placement", "lqg-ltr")


def _sigmas(ctrl, position_sigma_m: float):
    out = []
    for o in ctrl.outputs:
        out.append({"position": position_sigma_m, "camera_angle": NOISE.camera_angle_sigma_rad,
                    "encoder": NOISE.encoder_sigma_rad}[o])
    return np.array(out)


@dataclass(frozen=True)
class LoopRow:
    """One controller on one plant: margins nominal and with one extra sample.

    Attributes
    ----------
    controller, condition : str
    stable, stable_extra : bool
    disk, disk_extra : float
        Balanced disk margin at the plant input (0 when the closed loop is unstable).
    disk_control, disk_extra_control : float
        ``control.disk_margins`` on the same loop (the cross-check).
    Ms, Ms_extra : float
    pm_deg : float
    gm : tuple
        Stable gain range (low, high) from the grid.
    delay_margin_samples : float
        Unmodelled extra camera delay that destabilises the loop (bisection on eigenvalues).
    """

    controller: str
    condition: str
    stable: bool
    stable_extra: bool
    disk: float
    disk_extra: float
    disk_control: float
    disk_extra_control: float
    Ms: float
    Ms_extra: float
    pm_deg: float
    gm: tuple
    delay_margin_samples: float

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def _plain(obj):
    """A dataclass as JSON-ready values (nested dataclasses as dicts, tuples as lists)."""
    if dataclasses.is_dataclass(obj):
        return {f.name: _plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, (tuple, list)):
        return [_plain(v) for v in obj]
    return obj


def margin_row(kind: str, latency_samples: float, motor, position_sigma_m: float,
               condition: str, design=None) -> LoopRow:
    """Margins of controller ``kind`` built for ``latency_samples`` of camera latency, on the
    plant with that latency and ``motor``."""
    ctrl = build_controller(kind, latency_samples=latency_samples, design=design)
    sig = _sigmas(ctrl, position_sigma_m)
    a = loop_margins(ctrl, sig, latency_samples, 0.0, motor=motor)
    b = loop_margins(ctrl, sig, latency_samples, 1.0, motor=motor)
    dm = delay_margin_samples(ctrl, sig, latency_samples, motor=motor)
    return LoopRow(controller=kind, condition=condition, stable=a.stable, stable_extra=b.stable,
                   disk=a.margins.disk_margin if a.stable else 0.0,
                   disk_extra=b.margins.disk_margin if b.stable else 0.0,
                   disk_control=a.disk_margin_control, disk_extra_control=b.disk_margin_control,
                   Ms=a.margins.Ms, Ms_extra=b.margins.Ms, pm_deg=a.margins.phase_margin_deg,
                   gm=(a.margins.gain_margin_low, a.margins.gain_margin_high),
                   delay_margin_samples=dm)


@dataclass(frozen=True)
class LoopReport:
    """The rows, the default design's numbers and what the physics allows."""

    rows: tuple
    latency_samples: float
    design: CameraLqgDesign
    Kx: np.ndarray
    Kv: float
    Ki: float
    poles_radps: np.ndarray
    bounds: dict = field(default_factory=dict)
    notes: tuple = ()

    def to_dict(self) -> dict:
        return {
            "latency_samples": self.latency_samples,
            "rows": [r.to_dict() for r in self.rows],
            "camera_lqg": {"Kx": self.Kx.ravel().tolist(), "Kv": self.Kv, "Ki": self.Ki,
                           "closed_loop_poles_radps": [str(complex(p)) for p in self.poles_radps],
                           "design": _plain(self.design)},
            "bounds": self.bounds,
            "notes": list(self.notes),
        }

    def to_text(self) -> str:
        d = self.design
        out = ["Margins at the plant input (loop broken at the force command), the loop the demo runs",
               f"plant: linearised Lagrange model, motor lag {BW500_MOTOR.time_constant_s * 1e3:.0f} ms, "
               f"camera latency {CAMERA_TIMING.latency_s * 1e3:.0f} ms = {self.latency_samples:.2f} "
               "samples (modelled by every estimator);",
               f"sensor sigmas the demo runs at: {NOISE.camera_position_sigma_m * 1e3:.2f} mm, "
               f"{NOISE.camera_angle_sigma_rad * 1e3:.2f} mrad. '+1': one extra sample of camera "
               "delay the estimator does not know.",
               "disk = balanced disk margin from our grid | control.disk_margins (0 = closed loop "
               "unstable); delay margin = unmodelled extra camera delay that destabilises "
               "(closed-loop eigenvalues)", ""]
        hdr = (f"{'controller':<16} {'condition':<40} {'disk':>13} {'disk +1':>13} {'Ms':>6} "
               f"{'Ms +1':>7} {'PM deg':>7} {'GM low..high':>14} {'delay margin':>13}")
        out += [hdr, "-" * len(hdr)]
        spurious = False
        for r in self.rows:
            gm = f"{r.gm[0]:.2f}..{r.gm[1]:.2f}" if np.isfinite(r.gm[1]) else f"{r.gm[0]:.2f}..inf"

            def cell(stable, ours, theirs):
                nonlocal spurious
                if stable:
                    return f"{ours:>6.3f}|{theirs:<6.3f}"
                spurious = True
                return f"{'unstbl':>6}|{theirs:<5.3f}*"
            out.append(f"{r.controller:<16} {r.condition:<40} "
                       f"{cell(r.stable, r.disk, r.disk_control)} "
                       f"{cell(r.stable_extra, r.disk_extra, r.disk_extra_control)} "
                       f"{r.Ms:>6.2f} {r.Ms_extra:>7.2f} {r.pm_deg:>7.1f} {gm:>14} "
                       f"{r.delay_margin_samples:>9.2f} smp")
        if spurious:
            out.append("* the closed loop is unstable (eigenvalues): the disk margin "
                       "control.disk_margins reports on its frequency response is spurious")
        poles = ", ".join(f"{p.real:.2f}{p.imag:+.2f}j" if abs(p.imag) > 1e-9 else f"{p.real:.2f}"
                          for p in sorted(self.poles_radps, key=abs))
        out += ["",
                "camera-lqg (control_loop.camera_lqg.CameraLqgDesign): LQR on the command's "
                "increment, model [x', x'dot, alpha, alphadot, F] + previous command + position "
                "integrator;",
                f"  Q = diag{tuple(round(v, 4) for v in d.Q_diag)}, command weight "
                f"{d.command_weight:g}, increment weight R = {d.R_lqr:g}, integral weight "
                f"{d.integral_weight:g}",
                f"  Kx = {np.array2string(self.Kx.ravel(), precision=3)}, Kv = {self.Kv:.3f}, "
                f"Ki = {self.Ki:.2f}",
                f"  closed-loop poles of the design model (rad/s): {poles}",
                f"  filter: position + camera angle, R = diag(sigma^2) per frame; process noise: "
                f"force {d.force_noise_N:g} N, input disturbance walk {d.disturbance_sigma_N:g} N "
                f"per sample (cancelled), ball velocity {d.ball_velocity_sigma_mps:g} m/s",
                ""]
        b = self.bounds
        out += [f"What the physics allows: the unstable pole p = +{b['p_radps']:.2f} rad/s and the "
                f"ball-position zero z = +{b['z_radps']:.2f} rad/s give Ms >= |z+p|/|z-p| = "
                f"{b['ms_bound_position_only']:.2f} for a loop that sees the position only; with "
                f"the camera's angle as a second output the zero does not block the loop at the "
                f"input. The delay does: with theta the total delay of the camera's path "
                f"(latency + half the hold + the motor's lag: {b['theta_s'] * 1e3:.0f} ms; "
                f"{b['theta_extra_s'] * 1e3:.0f} ms with the extra sample) the complementary "
                f"sensitivity at the input has |T| >= e^(p theta) = {b['mt_bound']:.2f} "
                f"({b['mt_bound_extra']:.2f}), i.e. a disk margin of at most "
                f"{b['disk_bound']:.2f} ({b['disk_bound_extra']:.2f}): not binding at the goals "
                f"(0.45, 0.2)."]
        out += [""] + list(self.notes)
        return "\n".join(out)


def loop_report(design: CameraLqgDesign | None = None) -> LoopReport:
    """Margins of ``REPORT_CONTROLLERS`` as the demo runs them, and under the paper's
    assumptions (no latency, ideal force, the design sigma 0.5 mm)."""
    d = CameraLqgDesign() if design is None else design
    L = CAMERA_TIMING.latency_s / PAPER.Ts_s
    rows = []
    for kind in REPORT_CONTROLLERS:
        des = d if kind == "camera-lqg" else None
        rows.append(margin_row(kind, L, BW500_MOTOR, NOISE.camera_position_sigma_m,
                               "demo: latency, motor, camera sigma", des))
        if kind == "camera-lqg" and d.identification is not None and d.late is not None:
            # the loop once the latency bank has identified the extra sample: the late
            # design's filter and gains, that latency known ('+1' is then a second sample)
            rows.append(margin_row(kind, L + 1.0, BW500_MOTOR, NOISE.camera_position_sigma_m,
                                   "+1 identified: late design, known", d.late))
        rows.append(margin_row(kind, 0.0, None, NOISE.position_sigma_m,
                               "paper: no latency, ideal force, 0.5 mm", des))
    model = camera_model(d.motor)
    Kx, Kv, Ki = camera_lqg_gains(model, d)
    Aa, Ba = incremental_model(model)
    Ka = np.hstack([Kx, [[Kv, Ki]]])
    poles = np.log(np.linalg.eigvals(Aa - Ba @ Ka).astype(complex)) / PAPER.Ts_s
    z = float(np.max(np.real(control.ss(A_PAPER, B_PAPER, C_PAPER, 0).zeros())))
    p = float(np.max(np.real(np.linalg.eigvals(A_PAPER))))
    theta = CAMERA_TIMING.latency_s + 0.5 * PAPER.Ts_s + BW500_MOTOR.time_constant_s
    theta_x = theta + PAPER.Ts_s
    mt, mt_x = float(np.exp(p * theta)), float(np.exp(p * theta_x))
    bounds = {"p_radps": p, "z_radps": z, "ms_bound_position_only": rhp_zero_sensitivity_bound(z, p),
              "theta_s": theta, "theta_extra_s": theta_x, "mt_bound": mt, "mt_bound_extra": mt_x,
              "disk_bound": 1.0 / (mt - 0.5), "disk_bound_extra": 1.0 / (mt_x - 0.5)}
    notes = (
        "Goals: disk margin >= 0.45 nominal (camera-lqg: met) and >= 0.2 with the extra sample: "
        "not met by any fixed loop here, met by the default once it has identified the sample "
        "(the row '+1 identified'). No linear bound forbids 0.2 (above); what does, for a fixed "
        "loop, is the dry friction. The margins come from the loop's crossover at the plant input "
        "(~10 rad/s here), where one unmodelled sample costs 0.05 s x 10 rad/s = 29 deg. The "
        "fixed designs that keep 0.2 with it (increment weight R >= 3000, delay margin >= 1.6 "
        "samples) are slow enough at the input that the bearing's stick-slip grows to 8 mm and "
        "more (camera, dry friction), and they still lose the ball in the fault runs; the chosen "
        "R = 70 keeps the limit cycle under 5 mm with disk margin 0.50 and is only just stable "
        "with the extra sample. So the default does not stay blind to it: a bank of filters at "
        "the camera's latency +0, +1, +2 samples scores the frames' innovations "
        "(control_loop.latency_id) and, once one leads by 10 nats, the loop takes that filter "
        "and the late design's gains (LATE_LATENCY_DESIGN, disk margin at the identified "
        "latency in the row above). The switch is not a linear loop: the margins hold before "
        "it (the first row's 'disk +1') and after it, not while the bank decides "
        "(first switch after 1-3.5 s in the fault runs: benchmarks/bench_controllers.py).",
    )
    return LoopReport(rows=tuple(rows), latency_samples=L, design=d, Kx=Kx, Kv=Kv, Ki=Ki,
                      poles_radps=poles, bounds=bounds, notes=notes)
