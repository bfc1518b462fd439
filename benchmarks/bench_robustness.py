"""The sensor under conditions its calibration did not see: the POV-Ray rigs' track frames with
their light, tone curve, noise, focus or compression changed after the calibration, beside
HoughCircles on the same frames.

Each rig is calibrated from its own unchanged images (as ``bench_pov.py``'s first table: only
the beam's length typed); then every track frame is changed and measured cold by a fresh
:class:`vision.sensor.BallSensor`. Changes (8-bit, clipped): ``dark0.5`` / ``bright1.5`` (all
channels scaled: a dimmer or brighter lamp, another exposure; 1.5 clips the bright walls),
``gamma0.6`` / ``gamma1.8`` (another tone curve), ``noise4``, ``noise8`` (Gaussian noise, sigma
4 and 8 grey levels), ``blur1.5`` (Gaussian blur, sigma 1.5 px: defocus), ``motion4`` and
``motion10`` (the ball swept 4 or 10 px along the rows during the exposure: at 1 px per mm, a
ball at 0.4 or 1 m/s in a 10 ms exposure), ``jpeg40`` (JPEG quality 40), ``vignette``
(light falling to half at the corners), ``gradient`` (light from 0.6 to 1.2 across the image).
Per change and rig: found (``ok``) of 16 and the position's RMS error over them; a wrong ``ok``
(more than 10 mm off) is counted apart (``wrong``), and so is an ``ok`` on the rig's frames
without a ball, changed the same way (``false``): the failures that matter most.
Baseline: HoughCircles (told the radius, as in ``bench_pov.py``) on the changed grey frames,
found = its first circle within 3 px of the true silhouette centre.

Usage: ``python benchmarks/bench_robustness.py [--rig NAME ...] [--change NAME ...]``
(about 2 minutes for all; the calibrations are most of it). ``--noisy-calibration SIGMA``: each
rig calibrated from its images with that much noise added to every one, then its noisy frames
tracked (:func:`noisy_calibration`).
"""
from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_pov  # noqa: E402  (the POV set's loading and calibration)

from vision.appearance import to_grey  # noqa: E402
from vision.sensor import BallSensor  # noqa: E402
from vision.types import Frame, Status  # noqa: E402

CHANGES = ("none", "dark0.5", "bright1.5", "gamma0.6", "gamma1.8", "noise4", "noise8", "blur1.5", "motion4", "motion10",
           "jpeg40", "vignette", "gradient")
#: an ``ok`` this far from the truth is a wrong ball, not an inaccurate one
WRONG_M = 0.010


def change(kind: str, img: np.ndarray, rng: np.random.Generator, ball=None) -> np.ndarray:
    """The frame with one condition changed (module docstring); ``ball``: (x, y, radius) px of
    the ball's true silhouette, for ``motion4`` and ``motion10`` (None: a frame without a ball, unchanged)."""
    if kind == "jpeg40":
        ok, buf = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, 40])
        return cv2.imdecode(buf, cv2.IMREAD_UNCHANGED)
    f = img.astype(np.float32)
    H, W = f.shape[:2]
    if kind == "dark0.5":
        f = f * 0.5
    elif kind == "bright1.5":
        f = f * 1.5
    elif kind == "gamma0.6":
        f = 255.0 * (f / 255.0) ** 0.6
    elif kind == "gamma1.8":
        f = 255.0 * (f / 255.0) ** 1.8
    elif kind in ("noise4", "noise8"):
        f = f + rng.normal(0.0, float(kind[5:]), f.shape)
    elif kind == "blur1.5":
        f = cv2.GaussianBlur(f, (0, 0), 1.5)
    elif kind in ("motion4", "motion10"):
        # the ball swept 4 or 10 px along the image's rows during the exposure, centred on its
        # mid-exposure position (it moves along a nearly level beam; the scene stands still):
        # the frame averaged over the sweep inside the streak's outline (the ball's disc swept,
        # 2 px wider), the rest as it was
        if ball is not None:
            x, y, r = ball
            n = int(kind[6:])
            swept = cv2.filter2D(f, -1, np.full((1, n + 1), 1.0 / (n + 1)), borderType=cv2.BORDER_REFLECT)
            yy, xx = np.mgrid[0:H, 0:W]
            d = np.hypot(np.maximum(np.abs(xx - x) - 0.5 * n, 0.0), yy - y)
            w = np.clip(r + 3.0 - d, 0.0, 1.0)
            f = f + (swept - f) * (w[..., None] if f.ndim == 3 else w)
    elif kind in ("vignette", "gradient"):
        if kind == "vignette":
            yy, xx = np.mgrid[0:H, 0:W]
            g = 1.0 - 0.5 * ((xx - W / 2) ** 2 + (yy - H / 2) ** 2) / (W * W / 4 + H * H / 4)
        else:
            g = np.broadcast_to(np.linspace(0.6, 1.2, W)[None, :], (H, W))
        f = f * (g[..., None] if f.ndim == 3 else g)
    elif kind != "none":
        raise ValueError(f"unknown change {kind!r}")
    return np.clip(np.rint(f), 0, 255).astype(np.uint8)


def noisy_calibration(data: Path, names: list[str], sigma: float) -> int:
    """Each rig calibrated from its images with Gaussian noise of ``sigma`` grey levels added to
    every one (board, teach-in, sweep: a camera at high gain), then its noisy frames tracked cold:
    found / wrong of 16, ok on the frames without a ball, RMS; or why the calibration refused."""
    print(f"every image with noise sigma {sigma:g} added, calibrated from them, noisy frames tracked")
    print(f"{'rig':<22}{'found':>7}{'rms mm':>8}{'wrong':>6}{'false':>7}  calibration")
    print("-" * 77)
    t0 = time.perf_counter()
    for name in names:
        src = data / name
        with tempfile.TemporaryDirectory() as tmp:
            d = Path(tmp) / name
            rng = np.random.default_rng(0)
            for f in sorted(src.rglob("*")):
                if f.is_dir():
                    continue
                dst = d / f.relative_to(src)
                dst.parent.mkdir(parents=True, exist_ok=True)
                if f.suffix.lower() in (".png", ".jpg", ".jpeg"):
                    img = cv2.imread(str(f), cv2.IMREAD_UNCHANGED).astype(np.float64)
                    noisy = np.clip(np.rint(img + rng.normal(0.0, sigma, img.shape)), 0, 255).astype(np.uint8)
                    params = [cv2.IMWRITE_JPEG_QUALITY, 95] if f.suffix.lower() != ".png" else []
                    cv2.imwrite(str(dst), noisy, params)
                else:
                    dst.write_bytes(f.read_bytes())
            rows, truth = bench_pov.load(d)
            try:
                rig, _, notes = bench_pov.calibrate(d, rows, truth, Path(tmp))
            except Exception as e:      # (a rig that does not calibrate: said, the others go on)
                print(f"{name:<22}{'':>29}  refused: {str(e)[:60]}")
                continue
            errs, wrong, false = [], 0, 0
            for r in rows:
                if r["kind"] not in ("track", "noball"):
                    continue
                _, m = BallSensor(rig).measure(Frame(cv2.imread(str(d / r["file"]), cv2.IMREAD_UNCHANGED), 0.0, 0))
                if m.status is not Status.OK:
                    continue
                if r["kind"] == "noball" or r["ball_visible"] != "1":
                    false += 1
                elif abs(m.position_m - float(r["position_m"])) > WRONG_M:
                    wrong += 1
                else:
                    errs.append(m.position_m - float(r["position_m"]))
        rms = 1e3 * float(np.sqrt(np.mean(np.square(errs)))) if errs else math.nan
        said = next((n for n in notes if "noisy" in n), "not smoothed")
        print(f"{name:<22}{len(errs):>4}/16{rms:>8.2f}{wrong:>6}{false:>7}  {said[:60]}")
    print(f"({time.perf_counter() - t0:.0f} s)")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", default=str(Path(__file__).resolve().parents[1] / "tests" / "data" / "pov"))
    ap.add_argument("--rig", nargs="*", help="only these rigs")
    ap.add_argument("--change", nargs="*", choices=CHANGES, help="only these changes")
    ap.add_argument("--noisy-calibration", type=float, metavar="SIGMA",
                    help="instead: calibrate from every image with this much noise added (noisy_calibration)")
    a = ap.parse_args(argv)
    cv2.setNumThreads(1)
    data = Path(a.data)
    names = a.rig or sorted(p.name for p in data.iterdir() if (p / "truth.csv").exists())
    if a.noisy_calibration:
        return noisy_calibration(data, names, a.noisy_calibration)
    kinds = a.change or list(CHANGES)
    t0 = time.perf_counter()
    print(f"{'rig':<22}{'change':<11}{'found':>7}{'rms mm':>8}{'wrong':>6}{'false':>7} | {'Hough found':>11}")
    print("-" * 77)
    totals = {k: [0, 0, 0, 0, 0, 0, 0] for k in kinds}  # found, n, wrong, hough found, rigs, false, empty
    for name in names:
        d = data / name
        rows, truth = bench_pov.load(d)
        with tempfile.TemporaryDirectory() as tmp:
            try:
                rig, _, _ = bench_pov.calibrate(d, rows, truth, Path(tmp))
            except Exception as e:      # (a rig that does not calibrate: said, the others go on)
                print(f"{name:<22}calibration failed: {type(e).__name__}: {str(e)[:60]}")
                continue
        track = [r for r in rows if r["kind"] == "track" and r["ball_visible"] == "1"]
        imgs = [cv2.imread(str(d / r["file"]), cv2.IMREAD_UNCHANGED) for r in track]
        empty = [cv2.imread(str(d / r["file"]), cv2.IMREAD_UNCHANGED) for r in rows
                 if r["kind"] == "noball" or (r["kind"] == "track" and r["ball_visible"] != "1")]
        r_typ = float(np.median([float(r["radius_px"]) for r in track]))
        for kind in kinds:
            rng = np.random.default_rng(0)
            errs, wrong, hough = [], 0, 0
            for r, img in zip(track, imgs):
                im = change(kind, img, rng, (float(r["ellipse_x_px"]), float(r["ellipse_y_px"]), float(r["radius_px"])))
                _, m = BallSensor(rig).measure(Frame(im, 0.0, 0))
                if m.status is Status.OK:
                    e = m.position_m - float(r["position_m"])
                    if abs(e) > WRONG_M:
                        wrong += 1
                    else:
                        errs.append(e)
                c = bench_pov._baseline_centre("Hough", to_grey(im), r_typ, rig.detection.polarity)
                hough += c is not None and math.hypot(c[0] - float(r["ellipse_x_px"]),
                                                      c[1] - float(r["ellipse_y_px"])) <= 3.0
            false = 0
            for img in empty:
                _, m = BallSensor(rig).measure(Frame(change(kind, img, rng), 0.0, 0))
                false += m.status is Status.OK
            e = np.asarray(errs)
            rms = 1e3 * float(np.sqrt(np.mean(e ** 2))) if len(e) else math.nan
            print(f"{name:<22}{kind:<11}{len(e):>4}/{len(track):<2}{rms:>8.2f}{wrong:>6}{false:>4}/{len(empty):<2}"
                  f" | {hough:>8}/{len(track)}")
            t = totals[kind]
            t[5] += false
            t[6] += len(empty)
            t[0] += len(e)
            t[1] += len(track)
            t[2] += wrong
            t[3] += hough
            t[4] += 1
    print("-" * 77)
    for kind in kinds:
        f, n, w, h, nr, fa, ne = totals[kind]
        print(f"{'all ' + str(nr) + ' rigs':<22}{kind:<11}{f:>4}/{n:<4}{'':>4}{w:>6}{fa:>4}/{ne:<2} | {h:>8}/{n}")
    if len(kinds) > 1:
        # every row above summed (``none`` counted as one of the changes): one figure by which to
        # compare two versions
        f, n, w, h, _, fa, ne = (sum(totals[k][i] for k in kinds) for i in range(7))
        print(f"{'all rigs':<22}{str(len(kinds)) + ' changes':<11}{f:>4}/{n:<4}{'':>4}{w:>6}{fa:>4}/{ne:<2} | "
              f"{h:>8}/{n}")
    print(f"found: ok within {1e3 * WRONG_M:.0f} mm of the truth; wrong: ok further off (a wrong ball); "
          f"false: ok on the rig's frames without a ball; "
          f"Hough: its first circle within 3 px of the true centre ({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
