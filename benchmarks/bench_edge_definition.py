"""Which edge gives the ball's centre: our detector's circle (the outline's steepest point) or a
circle through the half level between the ball and its background, on frames whose truth is
exact (POV-Ray) and on the real webcam frames (hand-checked labels, drawn at the half level).

Why: on the real frames our centres lie a median 1.09 px from the labels (issue 9 asks for 1 px),
and an audit circle through the 50 % crossing lies 0.36 px from them: the labels follow the half
level. Whether that is the better edge is a question only frames with a known silhouette answer.

For each case:

* ``ours``: ``PixelTracker`` (pixel mode, no rig) told the ball's radius and, on colour frames,
  its colour, as a user types them (``--radius``, ``--ball-colour``);
* ``half level``: along 64 rays from our centre, the outermost crossing of the level halfway
  between the ball (median at 0.5-0.7 r) and its background (1.3-1.6 r), in the colour channel
  where the two differ most; a circle fitted to the crossings (3 rounds, dropping points over
  1.5 px off). Seeded at our circle: it changes only the edge's definition.

Reference: POV-Ray ``tests/data/pov/<rig>/truth.csv``'s ``ellipse_x_px, ellipse_y_px`` (the
centre of the ball's silhouette as traced) for every ``track`` frame with the ball visible, the
frame cut to a window of 10 radii around it (this compares centring, not finding: pixel mode
without a rig takes other blobs in cluttered rigs); real: ``tests/data/real/labels.csv``, sharp
balls (blurred ones have no single edge). Cases where ours is more than 3 px from the reference
are not centring and are counted apart (``far``).

Usage: ``python benchmarks/bench_edge_definition.py [--pov tests/data/pov] [--real tests/data/real]``
"""
from __future__ import annotations

import argparse
import csv
import math
import sys
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

import bench_real_frames  # noqa: E402
from calibration.rig import DetectionSettings  # noqa: E402
from vision.pixel_tracker import PixelTracker  # noqa: E402
from vision.types import Frame, Status  # noqa: E402

RAYS = 64
FAR_PX = 3.0


def _sample(channel: np.ndarray, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    return cv2.remap(channel, xs.astype(np.float32), ys.astype(np.float32), cv2.INTER_LINEAR)


def half_level_circle(image: np.ndarray, x_px: float, y_px: float, radius_px: float
                      ) -> tuple[float, float, float]:
    """The circle through the half-level crossings around ``(x_px, y_px)``; NaNs if too few."""
    th = np.linspace(0.0, 2.0 * np.pi, RAYS, endpoint=False)
    c, s = np.cos(th), np.sin(th)
    r_in, r_out = np.linspace(0.5, 0.7, 5) * radius_px, np.linspace(1.3, 1.6, 5) * radius_px
    channels = [image[..., k] for k in range(3)] if image.ndim == 3 else [image]
    best = None
    for ch in channels:
        ch = np.ascontiguousarray(ch, np.float32)
        v_in = float(np.median(_sample(ch, x_px + np.outer(c, r_in), y_px + np.outer(s, r_in))))
        v_out = float(np.median(_sample(ch, x_px + np.outer(c, r_out), y_px + np.outer(s, r_out))))
        if best is None or abs(v_in - v_out) > best[0]:
            best = (abs(v_in - v_out), ch, v_in, v_out)
    _, ch, v_in, v_out = best
    if abs(v_in - v_out) < 1.0:
        return math.nan, math.nan, math.nan
    rr = np.arange(0.6 * radius_px, 1.4 * radius_px, 0.05)
    h, w = ch.shape
    pts = []
    for ct, st in zip(c, s):
        xs, ys = x_px + ct * rr, y_px + st * rr
        if xs.min() < 1 or ys.min() < 1 or xs.max() > w - 2 or ys.max() > h - 2:
            continue
        f = (_sample(ch, xs[None], ys[None]).ravel() - v_out) / (v_in - v_out)
        k = np.flatnonzero((f[:-1] >= 0.5) & (f[1:] < 0.5))
        if k.size == 0:
            continue
        k = k[-1]
        rc = rr[k] + (f[k] - 0.5) / (f[k] - f[k + 1]) * (rr[k + 1] - rr[k])
        pts.append((x_px + ct * rc, y_px + st * rc))
    if len(pts) < RAYS // 4:
        return math.nan, math.nan, math.nan
    p = np.asarray(pts)
    keep = np.ones(len(p), bool)
    for _ in range(3):
        a = np.c_[2.0 * p[keep], np.ones(keep.sum())]
        sol = np.linalg.lstsq(a, (p[keep] ** 2).sum(1), rcond=None)[0]
        cx, cy = sol[:2]
        rad = math.sqrt(sol[2] + cx * cx + cy * cy)
        keep = np.abs(np.hypot(p[:, 0] - cx, p[:, 1] - cy) - rad) < 1.5
        if keep.sum() < RAYS // 4:
            return math.nan, math.nan, math.nan
    return float(cx), float(cy), float(rad)


def _measure(image: np.ndarray, radius_px: float, colour) -> tuple[float, float, float] | None:
    s = DetectionSettings(polarity="auto", ball_radius_px=radius_px, ball_colour_bgr=colour)
    det = PixelTracker(s).measure(Frame(image, 0.0, 0))
    return (det.x_px, det.y_px, det.radius_px) if det.status is Status.OK else None


def _case(image, ref_xy, radius_px, colour, offset=(0, 0)) -> dict:
    got = _measure(image, radius_px, colour)
    if got is None:
        return dict(kind="missed")
    x, y, r = got
    ox, oy = offset
    rx, ry = ref_xy[0] - ox, ref_xy[1] - oy
    if math.hypot(x - rx, y - ry) > FAR_PX:
        return dict(kind="far")
    hx, hy, hr = half_level_circle(image.astype(np.float32), x, y, r)
    return dict(kind="ok", ours=(x - rx, y - ry, r), half=(hx - rx, hy - ry, hr))


def pov_cases(root: Path):
    for rig in sorted(p for p in root.iterdir() if (p / "truth.csv").exists()):
        rows = [r for r in csv.DictReader(open(rig / "truth.csv"))
                if r["kind"] == "track" and r["ball_visible"] == "1"]
        if not rows:
            continue
        radius = float(np.median([float(r["radius_px"]) for r in rows]))
        colour_rig = rig.name.endswith("_colour")
        colour = None
        for r in rows:
            flag = cv2.IMREAD_COLOR if colour_rig else cv2.IMREAD_GRAYSCALE
            img = cv2.imread(str(rig / r["file"]), flag)
            tx, ty = float(r["ellipse_x_px"]), float(r["ellipse_y_px"])
            if colour_rig and colour is None:      # typed once, as a user reads it off a frame
                yy, xx = np.mgrid[:img.shape[0], :img.shape[1]]
                inside = np.hypot(xx - tx, yy - ty) < 0.6 * radius
                colour = tuple(int(v) for v in np.median(img[inside], axis=0))
            half = int(5 * radius)
            x0, y0 = max(0, int(tx) - half), max(0, int(ty) - half)
            win = np.ascontiguousarray(img[y0:int(ty) + half, x0:int(tx) + half])
            yield rig.name, _case(win, (tx, ty), radius, colour, (x0, y0))


def real_cases(data: Path):
    rows, told_r = bench_real_frames.load_cases(data)
    for r in rows:
        if r["blurred"] == "1":
            continue
        k = bench_real_frames._kind(r)
        img = cv2.imread(str(data / r["file"]), cv2.IMREAD_COLOR)
        yield f"real {k[0]} ({k[1]})", _case(img, (r["x_px"], r["y_px"]), told_r[k],
                                             bench_real_frames.TOLD_COLOUR[k])


def _row(name: str, cases: list[dict]) -> str:
    ok = [c for c in cases if c["kind"] == "ok"]
    far = sum(c["kind"] == "far" for c in cases)
    missed = sum(c["kind"] == "missed" for c in cases)
    if not ok:
        return f"{name:26s} {0:4d} {far:4d} {missed:6d}"
    o = np.array([c["ours"] for c in ok])
    h = np.array([c["half"] for c in ok])
    do, dh = np.hypot(o[:, 0], o[:, 1]), np.hypot(h[:, 0], h[:, 1])
    both = np.isfinite(dh)
    better = np.mean(do[both] < dh[both])
    return (f"{name:26s} {len(ok):4d} {far:4d} {missed:6d}   {np.median(do):6.3f} {np.nanmedian(dh):8.3f}"
            f"   {np.mean(o[:, 1]):+6.2f} {np.nanmean(h[:, 1]):+7.2f}   {np.nanmean(o[:, 2] - h[:, 2]):+6.2f}"
            f"   {100 * better:5.0f} %")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--pov", default=str(ROOT / "tests" / "data" / "pov"))
    ap.add_argument("--real", default=str(ROOT / "tests" / "data" / "real"))
    args = ap.parse_args()
    groups: dict[str, list[dict]] = {}
    for name, case in pov_cases(Path(args.pov)):
        groups.setdefault(name, []).append(case)
    for name, case in real_cases(Path(args.real)):
        groups.setdefault(name, []).append(case)
    print("centre error, px (median |d|) of our circle and of the half-level circle against the reference;")
    print("dy: mean vertical offset (+ down); dr: our radius minus the half-level one; ours closer: share of cases")
    print("where both circles exist; far: ours over 3 px off (not centring); missed: ours found no ball\n")
    print(f"{'frames':26s} {'n':>4s} {'far':>4s} {'missed':>6s}   {'ours':>6s} {'half lvl':>8s}"
          f"   {'dy ours':>6s} {'dy half':>7s}   {'dr':>6s}   ours closer")
    pov = [c for n, cs in groups.items() if not n.startswith("real") for c in cs]
    for name, cases in groups.items():
        print(_row(name, cases))
    print(_row("POV-Ray, all rigs (truth)", pov))
    print(_row("real, all sharp (labels)", [c for n, cs in groups.items() if n.startswith("real") for c in cs]))


if __name__ == "__main__":
    main()
