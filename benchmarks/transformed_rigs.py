"""Copies of the POV-Ray rigs with every image changed the same way, as another camera, mount or
codec would change them, for ``bench_pov.py --data OUT`` (the calibration and the frames both
see the change, as on a real rig set up that way).

Changes: ``hflip`` (the rig seen from behind, or a webcam's mirror setting: the beam's left end on
the image's right), ``vflip`` (that and upside down), ``rot180`` (the camera upside down),
``rot90cw`` (turned a quarter), ``rotDEG`` (rolled by DEG degrees about the image's centre, the
corners filled with the image's mean), ``half`` (half the resolution, area-averaged), ``double`` (twice
the resolution, cubic: a sharper sensor behind a soft lens), ``jpegQ`` (decoded from JPEG at
quality Q: a webcam's MJPEG at a low bit rate), ``grey`` (a monochrome camera), ``darkK`` /
``brightK`` (K times less / more light, through a 2.2 gamma: another exposure or lamp),
``noiseS`` (Gaussian noise of S grey levels, seeded), ``blurS`` (a Gaussian defocus of S px). The truth rows' pixel
columns are moved with the images (``radius_px`` is not scaled by ``half`` or ``double``); positions and angles
stay the beam's own. ``rig_truth.yaml`` is copied as it is: its camera and pose are the
unchanged rig's, so ``bench_pov.py``'s true-rig and tilt columns mean nothing on a copy (every
other column does). The fifteenth and sixteenth sessions' figures on these copies are in
their closing notes.

Usage: ``python benchmarks/transformed_rigs.py OUT RIG:CHANGE [RIG:CHANGE ...]``, then
``python benchmarks/bench_pov.py --data OUT --mode images`` (e.g. ``ivory_groove:hflip``;
the copy is ``OUT/ivory_groove_hflip``).
"""
from __future__ import annotations

import argparse
import csv
import shutil
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data" / "pov"
_XY = (("x_px", "y_px"), ("ellipse_x_px", "ellipse_y_px"), ("visible_x_px", "visible_y_px"))


def changed(img: np.ndarray, change: str) -> np.ndarray:
    """One image with ``change`` (module docstring) applied."""
    H, W = img.shape[:2]
    if change == "hflip":
        return cv2.flip(img, 1)
    if change == "vflip":
        return cv2.flip(img, 0)
    if change == "rot180":
        return cv2.rotate(img, cv2.ROTATE_180)
    if change == "rot90cw":
        return cv2.rotate(img, cv2.ROTATE_90_CLOCKWISE)
    if change == "half":
        return cv2.resize(img, (W // 2, H // 2), interpolation=cv2.INTER_AREA)
    if change == "double":
        return cv2.resize(img, (2 * W, 2 * H), interpolation=cv2.INTER_CUBIC)
    if change == "grey":
        return cv2.cvtColor(img, cv2.COLOR_BGR2GRAY) if img.ndim == 3 else img
    if change.startswith("dark") or change.startswith("bright"):
        k = float(change[4:]) if change.startswith("dark") else 1.0 / float(change[6:])
        lin = (img.astype(np.float32) / 255.0) ** 2.2 / k
        return np.clip(255.0 * lin ** (1 / 2.2) + 0.5, 0, 255).astype(np.uint8)
    if change.startswith("noise"):
        rng = np.random.default_rng(0)
        return np.clip(img + rng.normal(0.0, float(change[5:]), img.shape) + 0.5, 0, 255).astype(np.uint8)
    if change.startswith("blur"):
        return cv2.GaussianBlur(img, (0, 0), float(change[4:]))
    if change.startswith("jpeg"):
        ok, buf = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, int(change[4:])])
        return cv2.imdecode(buf, cv2.IMREAD_UNCHANGED)
    if change.startswith("rot"):
        fill = tuple(float(v) for v in np.atleast_1d(img.reshape(-1, img.shape[2] if img.ndim == 3 else 1).mean(0)))
        return cv2.warpAffine(img, _roll(W, H, float(change[3:])), (W, H), flags=cv2.INTER_CUBIC,
                              borderMode=cv2.BORDER_CONSTANT, borderValue=fill)
    raise ValueError(f"unknown change {change!r}: hflip, vflip, rot180, rot90cw, rotDEG, half, double, "
                     "jpegQ, grey, darkK, brightK, noiseS, blurS")


def _roll(W: int, H: int, deg: float) -> np.ndarray:
    return cv2.getRotationMatrix2D(((W - 1) / 2, (H - 1) / 2), deg, 1.0)


def moved(x: float, y: float, W: int, H: int, change: str) -> tuple[float, float]:
    """Where pixel ``(x, y)`` of a ``W`` x ``H`` image goes under ``change``."""
    if change == "hflip":
        return W - 1 - x, y
    if change == "vflip":
        return x, H - 1 - y
    if change == "rot180":
        return W - 1 - x, H - 1 - y
    if change == "rot90cw":
        return H - 1 - y, x
    if change == "half":
        return (x + 0.5) / 2 - 0.5, (y + 0.5) / 2 - 0.5
    if change == "double":
        return (x + 0.5) * 2 - 0.5, (y + 0.5) * 2 - 0.5
    if change.startswith(("jpeg", "grey", "dark", "bright", "noise", "blur")):
        return x, y
    v = _roll(W, H, float(change[3:])) @ np.array([x, y, 1.0])
    return float(v[0]), float(v[1])


def write_copy(rig: str, change: str, out: Path, data: Path = DATA) -> Path:
    """``data/rig`` with ``change`` applied to every image, as ``out/<rig>_<change>``."""
    src, dst = data / rig, out / f"{rig}_{change}"
    if dst.exists():
        shutil.rmtree(dst)
    dst.mkdir(parents=True)
    shutil.copy(src / "rig_truth.yaml", dst / "rig_truth.yaml")
    rows = list(csv.DictReader(open(src / "truth.csv")))
    for r in rows:
        img = cv2.imread(str(src / r["file"]), cv2.IMREAD_UNCHANGED)
        H, W = img.shape[:2]
        p = dst / r["file"]
        p.parent.mkdir(parents=True, exist_ok=True)
        cv2.imwrite(str(p), changed(img, change),
                    [cv2.IMWRITE_JPEG_QUALITY, 95] if p.suffix.lower() in (".jpg", ".jpeg") else [])
        for a, b in _XY:
            if r[a]:
                x, y = moved(float(r[a]), float(r[b]), W, H, change)
                r[a], r[b] = f"{x:.6f}", f"{y:.6f}"
    with open(dst / "truth.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    return dst


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("copies", nargs="+", metavar="RIG:CHANGE")
    ap.add_argument("--data", type=Path, default=DATA)
    args = ap.parse_args()
    for item in args.copies:
        rig, change = item.split(":")
        print("wrote", write_copy(rig, change, args.out, args.data))


if __name__ == "__main__":
    main()
