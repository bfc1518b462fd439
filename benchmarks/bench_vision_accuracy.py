"""Accuracy of the ball sensor on rendered frames, beside the Cramer-Rao bound and OpenCV baselines.

For each case (noise sigma, optical blur, sensor gain, lamp level, beam angle, ball speed) the
renderer (``vision.synthetic.render``) draws ``--frames`` frames at random positions along the
beam *without* noise; then:

* the CRB of the position along the beam: ``sigma / sqrt(sum((dI/dp)^2))`` with ``dI/dp`` from
  the noise-free frames at ``p +/- 0.25 mm`` (central difference of the rendered, blurred images;
  the uint8 rounding of the noise-free render costs < 1 % of the bound), in mm and in pixels
  (times the local image scale along the beam);
* Gaussian noise of ``sigma`` grey levels is added (fresh each frame, from a seeded Generator),
  and the same frame goes to:
  - ours: ``BallSensor.measure`` from a cold start (full search of the beam band, beam angle
    measured in the image), error of ``position_m`` against the true position;
  - OpenCV's ``SimpleBlobDetector``, ``HoughCircles`` (HOUGH_GRADIENT) and threshold + moments
    (fixed threshold 200 on the full frame, as scripts do), each given the expected radius; of
    their detections the one *nearest the truth* is kept (an oracle choice that favours them);
    their pixel centre goes through the same rig mapping with the *true* beam angle.
  A miss is no result within two radii of the truth (or, for ours, a status other than ok;
  ``(ang)`` says how many of those were ``no_angle``: ball found, beam edge too weak).
* Two safety cases: frames without the ball (``false ok`` must be 0) and frames with a bright
  round reflection on the beam (ours must still measure the ball).

Pixel errors are along the beam's image direction, against the centre of the sphere's silhouette.
``sig mm`` is the RMS of the sensor's own ``sigma_m`` (what a Kalman filter would be told), to
compare with ``ours mm``.
Run: ``python benchmarks/bench_vision_accuracy.py [--frames 20] [--seed 1] [--kernels numpy]`` (the
sensor's compiled kernels by default; ``--kernels numpy`` runs the reference: the same table).
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass, replace

import cv2
import numpy as np

from calibration.beam_map import plane_to_image, position_to_plane
from vision.sensor import BallSensor, SensorParams
from vision.measure import measurement_from_detection
from vision.synthetic.render import ImageFaults, Photometry, Renderer, SceneState, default_rig
from vision.types import Detection, Frame, Status


@dataclass(frozen=True)
class Case:
    name: str
    noise: float = 3.0
    blur: float = 0.0
    gain: float = 0.95
    lamp: float = 1.0
    angle: float = 0.0
    speed_mps: float = 0.0
    stress: bool = False


def cases() -> list[Case]:
    out = []
    for noise in (1.0, 3.0, 6.0):
        for blur in (0.0, 1.0):
            for angle in (-0.2, 0.0, 0.2):
                out.append(Case(f"n{noise:g} b{blur:g} a{angle:+.1f}", noise, blur, angle=angle,
                                stress=noise > 3))
    out += [
        Case("n3 gain 0.5", 3.0, gain=0.5),
        Case("n3 gain 0.25", 3.0, gain=0.25, stress=True),
        Case("n3 lamps half", 3.0, lamp=0.5, stress=True),
        Case("n3 blur 2", 3.0, blur=2.0, stress=True),
        Case("n3 moving 1 m/s", 3.0, speed_mps=1.0, stress=True),
        Case("n6 b2 g0.5 a+0.2", 6.0, blur=2.0, gain=0.5, angle=0.2, stress=True),
    ]
    return out


def _blur(img: np.ndarray, s: float) -> np.ndarray:
    f = img.astype(np.float32)
    return cv2.GaussianBlur(f, (0, 0), s) if s > 0 else f


def _noisy(f: np.ndarray, sigma: float, rng: np.random.Generator) -> np.ndarray:
    return np.clip(np.round(f + rng.normal(0.0, sigma, f.shape)), 0, 255).astype(np.uint8)


class Baselines:
    """OpenCV baselines given the expected radius (pixel centres of all their detections)."""

    def __init__(self, r: float):
        p = cv2.SimpleBlobDetector_Params()
        p.blobColor = 255
        p.filterByColor = True
        p.minThreshold, p.maxThreshold, p.thresholdStep = 10, 250, 10
        p.filterByArea = True
        p.minArea, p.maxArea = 0.3 * math.pi * r * r, 3.0 * math.pi * r * r
        p.filterByCircularity, p.minCircularity = True, 0.6
        p.filterByConvexity = p.filterByInertia = False
        self.sbd = cv2.SimpleBlobDetector_create(p)
        self.r = r

    def blob(self, img):
        return [(k.pt[0], k.pt[1]) for k in self.sbd.detect(img)]

    def hough(self, img):
        c = cv2.HoughCircles(cv2.GaussianBlur(img, (5, 5), 1.0), cv2.HOUGH_GRADIENT, dp=1,
                             minDist=2 * self.r, param1=100, param2=15,
                             minRadius=int(0.7 * self.r), maxRadius=int(1.3 * self.r) + 1)
        return [] if c is None else [(float(x), float(y)) for x, y, _ in c[0]]

    def moments(self, img, thr=200):
        _, m = cv2.threshold(img, thr, 255, cv2.THRESH_BINARY)
        cs, _ = cv2.findContours(m, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        out = []
        for c in cs:
            a = cv2.contourArea(c)
            if a < 0.3 * math.pi * self.r ** 2 or a > 3 * math.pi * self.r ** 2:
                continue
            per = cv2.arcLength(c, True)
            if 4 * math.pi * a / max(per * per, 1e-9) < 0.5:
                continue
            mm = cv2.moments(c)
            out.append((mm["m10"] / mm["m00"], mm["m01"] / mm["m00"]))
        return out


def run_case(rig, case: Case, n: int, rng: np.random.Generator, renderers: dict, kernels: str = "compiled") -> dict:
    key = (case.gain, case.speed_mps > 0)
    if key not in renderers:
        ph = Photometry(noise=False, gain=case.gain, motion_blur=case.speed_mps > 0)
        renderers[key] = Renderer(rig, ph, rng=np.random.default_rng(7), silhouette_truth=True)
    ren = renderers[key]
    sensor = BallSensor(rig, SensorParams(kernels=kernels))
    base = Baselines(sensor.radius_px)
    fl = ImageFaults(lamp_level=case.lamp)
    d_m = 0.25e-3
    res = {k: [] for k in ("ours", "ours_px", "blob", "hough", "moments", "sigma")}
    miss = {k: 0 for k in ("ours", "blob", "hough", "moments", "no_angle")}
    crb_m, crb_px = [], []
    for i in range(n):
        p = float(rng.uniform(0.08, 0.90))
        st = SceneState(0.05 * i, p, case.angle, velocity_mps=case.speed_mps)
        img0, gt = ren.render(st, fl)
        ip, gp = ren.render(replace(st, position_m=p + d_m), fl)
        im, gm = ren.render(replace(st, position_m=p - d_m), fl)
        f0, fp, fm = (_blur(x, case.blur) for x in (img0, ip, im))
        dIdp = (fp - fm) / (2 * d_m)
        c_m = case.noise / math.sqrt(float((dIdp.astype(np.float64) ** 2).sum()))
        du = np.array([gp.ellipse_x_px - gm.ellipse_x_px, gp.ellipse_y_px - gm.ellipse_y_px]) / (2 * d_m)
        scale = float(np.hypot(*du))                 # px per metre along the beam
        u = du / scale
        crb_m.append(c_m)
        crb_px.append(c_m * scale)
        img = _noisy(f0, case.noise, rng)
        sensor.reset()
        det, meas = sensor.measure(Frame(img, st.t_s, i))
        if meas.status is Status.OK:
            res["ours"].append(meas.position_m - p)
            res["sigma"].append(meas.sigma_m)
            res["ours_px"].append(float(u @ np.array([det.x_px - gt.ellipse_x_px, det.y_px - gt.ellipse_y_px])))
        else:
            miss["ours"] += 1
            miss["no_angle"] += meas.status is Status.NO_ANGLE
        for name, fn in (("blob", base.blob), ("hough", base.hough), ("moments", base.moments)):
            pts = fn(img)
            best = min(pts, key=lambda q: math.hypot(q[0] - gt.ellipse_x_px, q[1] - gt.ellipse_y_px), default=None)
            if best is None or math.hypot(best[0] - gt.ellipse_x_px, best[1] - gt.ellipse_y_px) > 2 * sensor.radius_px:
                miss[name] += 1
                continue
            d = Detection(Status.OK, best[0], best[1], sensor.radius_px, cov_px2=(0.0, 0.0, 0.0))
            _, m2 = measurement_from_detection(rig, d, case.angle, 0.0)
            res[name].append(m2.position_m - p)
    rms = {k: (math.sqrt(np.mean(np.square(v))) if v else math.nan) for k, v in res.items()}
    rms["sigma"] = math.sqrt(np.mean(np.square(res["sigma"]))) if res["sigma"] else math.nan
    crb = math.sqrt(np.mean(np.square(crb_m)))
    return {"case": case, "n": n, "crb_mm": 1e3 * crb, "crb_px": math.sqrt(np.mean(np.square(crb_px))),
            "rms_mm": {k: 1e3 * v for k, v in rms.items() if k != "ours_px"}, "rms_px": rms["ours_px"],
            "sigma_mm": 1e3 * rms["sigma"],
            "bias_mm": 1e3 * float(np.mean(res["ours"])) if res["ours"] else math.nan, "miss": miss,
            "max_mm": 1e3 * float(np.max(np.abs(res["ours"]))) if res["ours"] else math.nan}


def safety(rig, n: int, rng: np.random.Generator, kernels: str = "compiled") -> dict:
    """Counts on noisy frames (sigma 3): false ok without the ball; with a bright round glint on
    the beam 60-150 mm from the ball, from a cold start (ok on the ball / ambiguous / captured:
    ok on the glint / other) and while tracking (the ball tracked for 3 frames, then the glint
    appears: captured or lost)."""
    ren = Renderer(rig, Photometry(noise=False), rng=np.random.default_rng(3))
    sensor = BallSensor(rig, SensorParams(kernels=kernels))
    out = {"frames": n, "false_ok": 0, "cold_ok": 0, "cold_ambiguous": 0, "cold_captured": 0,
           "cold_other": 0, "track_captured": 0, "track_lost": 0}
    for i in range(n):
        p = float(rng.uniform(0.08, 0.90))
        a = float(rng.uniform(-0.2, 0.2))
        img, _ = ren.render(SceneState(0.0, p, a), ImageFaults(no_ball=True))
        sensor.reset()
        _, m = sensor.measure(Frame(_noisy(img.astype(np.float32), 3.0, rng), 0.0, i))
        out["false_ok"] += m.status is Status.OK
        q = p + float(rng.choice([-1, 1])) * float(rng.uniform(0.06, 0.15))
        q = min(max(q, 0.02), 0.96)
        xy = plane_to_image(rig, position_to_plane(rig, np.array([q]), a))[0]
        fl = ImageFaults(distractor=(float(xy[0]), float(xy[1]), 0.8 * sensor.radius_px, 3.0))
        img, _ = ren.render(SceneState(0.0, p, a), fl)
        sensor.reset()
        _, m = sensor.measure(Frame(_noisy(img.astype(np.float32), 3.0, rng), 0.0, i))
        if m.status is Status.OK:
            out["cold_ok" if abs(m.position_m - p) < 0.005 else "cold_captured"] += 1
        else:
            out["cold_ambiguous" if m.status is Status.AMBIGUOUS else "cold_other"] += 1
        sensor.reset()
        for k in range(3):
            im0, _ = ren.render(SceneState(0.05 * k, p - 0.002 * (3 - k), a))
            sensor.measure(Frame(_noisy(im0.astype(np.float32), 3.0, rng), 0.05 * k, k))
        _, m = sensor.measure(Frame(_noisy(img.astype(np.float32), 3.0, rng), 0.15, 3))
        if m.status is Status.OK and abs(m.position_m - p) >= 0.005:
            out["track_captured"] += 1
        elif m.status is not Status.OK:
            out["track_lost"] += 1
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--frames", type=int, default=20, help="frames per case")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--quick", action="store_true", help="a few cases only")
    ap.add_argument("--kernels", choices=("compiled", "numpy"), default="compiled",
                    help="the sensor's arithmetic (SensorParams.kernels): the two print the same table")
    a = ap.parse_args(argv)
    rng = np.random.default_rng(a.seed)
    rig = default_rig()
    renderers: dict = {}
    cs = cases()
    if a.quick:
        cs = [c for c in cs if c.name in ("n3 b0 a+0.0", "n3 b1 a+0.2", "n3 lamps half", "n6 b2 g0.5 a+0.2")]
    t0 = time.perf_counter()
    hdr = (f"{'case':<20} {'n':>3} {'CRB mm':>8} {'ours mm':>8} {'x CRB':>6} {'bias mm':>8} {'ours px':>8} {'CRB px':>7} "
           f"{'miss':>4} {'(ang)':>5} {'max mm':>7} {'sig mm':>7} | {'SBD mm':>8} {'miss':>4} {'Hough mm':>8} {'miss':>4} {'thr+mom':>8} {'miss':>4}")
    print(hdr)
    print("-" * len(hdr))
    worst = {"nominal": 0.0, "stress": 0.0}
    misses = 0
    for c in cs:
        r = run_case(rig, c, a.frames, rng, renderers, a.kernels)
        ratio = r["rms_mm"]["ours"] / r["crb_mm"]
        if c.noise == 3.0 and not c.stress:
            worst["nominal"] = max(worst["nominal"], ratio)
        else:
            worst["stress"] = max(worst["stress"], ratio)
        misses += r["miss"]["ours"]
        m = r["miss"]
        print(f"{c.name:<20} {r['n']:>3} {r['crb_mm']:8.4f} {r['rms_mm']['ours']:8.4f} {ratio:6.2f} "
              f"{r['bias_mm']:8.4f} {r['rms_px']:8.4f} {r['crb_px']:7.4f} {m['ours']:>4} {m['no_angle']:>5} {r['max_mm']:7.3f} {r['sigma_mm']:7.4f} | "
              f"{r['rms_mm']['blob']:8.4f} {m['blob']:>4} {r['rms_mm']['hough']:8.4f} {m['hough']:>4} "
              f"{r['rms_mm']['moments']:8.4f} {m['moments']:>4}")
        sys.stdout.flush()
    sf = safety(rig, a.frames, rng, a.kernels)
    print()
    print(f"no ball: {sf['false_ok']} false ok in {sf['frames']} frames")
    print(f"bright round glint on the beam, cold start: ok on the ball {sf['cold_ok']}, ambiguous "
          f"{sf['cold_ambiguous']}, captured (ok on the glint) {sf['cold_captured']}, other {sf['cold_other']}; "
          f"while tracking: captured {sf['track_captured']}, lost {sf['track_lost']} (of {sf['frames']})")
    print(f"worst RMS / CRB: noise 3 nominal cases {worst['nominal']:.2f} (goal 1.5), "
          f"other and stress cases {worst['stress']:.2f} (goal 3); misses where visible: {misses}")
    print(f"({time.perf_counter() - t0:.0f} s, the sensor's {a.kernels} kernels)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
