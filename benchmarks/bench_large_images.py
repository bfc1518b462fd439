"""Calibrating from photos at a phone's resolution: how long `calibrate camera` and `calibrate
beam` take with the package's reduced searches and without them, in the same run, and that both
give the same calibration.

A POV-Ray rig of ``tests/data/pov`` (default red_large, 1280 x 960 as rendered) with every image
resized (cubic, as ``bench_pov.py --size``), then calibrated as ``bench_pov.py`` does from its
own images (only the beam's length typed), timing its two steps:

* ``reduced`` (the package as it is): a chessboard in a view over
  ``calibration.patterns.COARSE_SEARCH_MAX_SIDE_PX`` searched at a reduced size and refined at
  full size; teach-in images over ``ballbeam.teach_in_balls.MOVING_MAX_SIDE_PX`` compared at a
  reduced size for the moving regions; a colour rig's likelihood computed only where a search
  can look (``vision.appearance.detection_image_near``);
* ``full size`` (the baseline: every step on the full images, as OpenCV's
  ``findChessboardCornersSB`` and a whole-frame likelihood do): the two sizes set beyond the
  images' and the likelihood over the whole frame.

Columns: the two steps' wall times and their ratio; what came out (the camera's fx and RMS, the
ball-centre height and the pivot; the rendered values above the table) and how each board view
was found: the two rows should agree where the same views were found.

Usage: ``python benchmarks/bench_large_images.py [--rig red_large] [--size 4000x3000 ...]``
(about 4 min at 4000 x 3000 on two cores, most of it the baseline's)
"""
from __future__ import annotations

import argparse
import sys
import tempfile
from contextlib import contextmanager
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_pov  # noqa: E402

import ballbeam.teach_in_balls as teach_in_balls  # noqa: E402
import calibration.patterns as patterns  # noqa: E402
import vision.detector as detector  # noqa: E402
from vision.appearance import detection_image  # noqa: E402


@contextmanager
def full_size():
    """The package's reduced searches off (the baseline), restored afterwards."""
    saved = (patterns.COARSE_SEARCH_MAX_SIDE_PX, teach_in_balls.MOVING_MAX_SIDE_PX, detector.detection_image_near)
    patterns.COARSE_SEARCH_MAX_SIDE_PX = teach_in_balls.MOVING_MAX_SIDE_PX = 10 ** 9
    detector.detection_image_near = lambda image, settings, box, margin_px: detection_image(image, settings)
    try:
        yield
    finally:
        patterns.COARSE_SEARCH_MAX_SIDE_PX, teach_in_balls.MOVING_MAX_SIDE_PX, detector.detection_image_near = saved


def run(d: Path, workdir: Path) -> tuple[dict, object]:
    """The rig folder ``d`` calibrated: (``bench_pov.calibrate``'s info: step times, views; rig)."""
    rows, truth = bench_pov.load(d)
    info: dict = {}
    rig, _, _ = bench_pov.calibrate(d, rows, truth, workdir, info=info)
    return info, rig


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", default=str(Path(__file__).resolve().parents[1] / "tests" / "data" / "pov"))
    ap.add_argument("--rig", default="red_large")
    ap.add_argument("--size", nargs="*", default=["4000x3000"], metavar="WxH")
    a = ap.parse_args(argv)
    data = Path(a.data)
    truth = bench_pov.load(data / a.rig)[1]
    print(f"{a.rig}: calibrated from its images resized; rendered ball-centre height "
          f"{1e3 * truth['beam']['ball_centre_height_m']:.1f} mm, pivot {1e3 * truth['beam']['pivot_from_left_m']:.1f} mm")
    print(f"{'size':>10s} {'searches':>10s} {'camera s':>9s} {'beam s':>7s} {'total s':>8s} {'x faster':>9s} | "
          f"{'fx px':>9s} {'RMS px':>7s} {'h mm':>6s} {'pivot mm':>9s}")
    print("-" * 120)
    for size in a.size:
        w, h = (int(v) for v in size.lower().split("x"))
        with tempfile.TemporaryDirectory() as tmp:
            d = bench_pov._resized(data, [a.rig], w, h, Path(tmp) / "images") / a.rig
            out = {}
            for name in ("reduced", "full size"):
                work = Path(tmp) / name.replace(" ", "_")
                work.mkdir()
                if name == "reduced":
                    out[name] = run(d, work)
                else:
                    with full_size():
                        out[name] = run(d, work)
            base = out["full size"][0]["camera"] + out["full size"][0]["beam"]
            for name, (t, rig) in out.items():
                total = t["camera"] + t["beam"]
                print(f"{size:>10s} {name:>10s} {t['camera']:9.1f} {t['beam']:7.1f} {total:8.1f} {base / total:9.1f} | "
                      f"{rig.camera.fx_px:9.2f} {t['camera_rms_px']:7.4f} {1e3 * rig.beam.ball_centre_height_m:6.1f} "
                      f"{1e3 * rig.beam.pivot_from_left_m:9.1f}  {' '.join(t['views'])}")
    print("x faster: the full-size row's total over this row's; fx, RMS: the camera's; h, pivot: the rig's "
          "ball-centre height and pivot; sb/K: found at 1/K of the size, refined at full size")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
