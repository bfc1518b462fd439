"""The sensor on frames of another renderer (POV-Ray): each rig calibrated from its own images
only, then its frames tracked cold, beside OpenCV's HoughCircles and SimpleBlobDetector.

Data: ``tests/data/pov/<rig>/`` (made by ``tests/data/pov/make_pov_set.py``; see its README:
bright, dark, coloured and chrome balls, a beam, two rods, a U-channel, shadows, clutter, cameras
above, below and rotated, lens distortion applied after tracing). For each rig:

1. ``ballbeam calibrate camera`` on its board views (the pattern size and square from its
   ``rig_truth.yaml``, as a user reads them off the board);
2. ``ballbeam calibrate beam`` with the beam's length and the teach-in images at their known
   positions, level and tilted; nothing else typed: polarity, colour, ball radius, pivot and
   ball-centre height are measured (the report's geometry block is compared with the truth);
3. every ``track`` frame measured on its own (a fresh sensor: no tracking between frames, whose
   states are random), and the ``noball`` frames (no ball: nothing may be reported).

Columns: found (ok) of the frames with a visible ball; position error RMS / max (mm) against the
truth, all angles up to +/-0.15 rad; the beam angle's RMS error (mrad); false: ``ok`` on a frame
without a ball; true rig: the same frames through the rig as rendered (``rig_truth.yaml``'s
camera, pose and beam, the calibrated appearance), found and RMS: the detector's share of the
error, the rest is the calibration's; tilt: the fitted pose's rotation from the rendered one
about the beam's axis, degrees (what the images see only through perspective; the board on the
beam measures it); the measured geometry beside the truth. Baselines (same frames): their circle or
blob centre within 3 px of the true silhouette centre counts as found; their positions are their
centres mapped through our calibrated rig at the true angle (the best a centre finder alone can
do with this map), so the columns compare finding and centring.

A second table (``--mode all``, the default, or ``endstop``) calibrates each rig from its
images again with two more teach-in images (``endstop/``: the beam tilted each way, the ball
resting at its lower end as against an end stop, its position known; added to the set in the
tenth session): a ball far from the pivot on a tilted beam is what measures the camera's tilt
about the beam's axis, which the set's own tilted teach-in images (the ball 0.15-0.25 of the
length from the pivot) hardly do.

A third table (``--mode all`` or ``plane``) calibrates each rig again with its
``noball/board_on_beam`` view as ``--plane`` (the chessboard flat on the beam's front face, the
offset from its surface to the ball-centre plane typed, as a user measures it with a ruler):
the plane's tilt about the beam's axis, which ball centres cannot see, then comes from the
board.

Usage: ``python benchmarks/bench_pov.py [--data tests/data/pov] [--rig NAME ...] [--mode all]``
"""
from __future__ import annotations

import argparse
import csv
import math
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import yaml

from ballbeam.calibrate_rig import calibrate_beam
import calibration.rig_pose as rig_pose
from calibration.beam_map import image_to_plane, plane_to_position
from calibration.camera_model import CameraModel
from calibration.intrinsics import calibrate_files
from calibration.patterns import PatternSpec
from calibration.rig import BeamGeometry, DetectionSettings, PlaneMap, Rig
from calibration.rig_file import save_camera
from vision.appearance import to_grey
from vision.sensor import BallSensor
from vision.types import Frame, Status

ROOT = Path(__file__).resolve().parents[1]


def load(d: Path) -> tuple[list[dict], dict]:
    rows = list(csv.DictReader(open(d / "truth.csv")))
    return rows, yaml.safe_load(open(d / "rig_truth.yaml"))


def calibrate(d: Path, rows: list[dict], truth: dict, workdir: Path, plane: bool = False, endstop: bool = False,
              info: dict | None = None):
    """The rig from the set's own images (module docstring); returns (rig, report geometry, notes).
    ``info``: filled with the two steps' wall times, s (``camera``, ``beam``), the camera's RMS
    (``camera_rms_px``) and how each board view was found or why not (``views``).

    ``plane``: also the view of the board flat on the beam's front face (``--plane``), with the
    offset from its surface back to the ball-centre plane typed (``--plane-offset``: a ruler's
    measurement; 1-2% of the camera's distance off is corrected from the teach-in distances).
    ``endstop``: the two ``endstop`` images (the beam tilted each way, the ball at its lower
    end, its position known) as teach-in images too.
    """
    b = truth["board"]
    cols, nrows = (int(v) for v in b["inner_corners_cols_x_rows"].split("x"))
    spec = PatternSpec("chessboard", cols, nrows, float(b["square_m"]))
    boards = sorted(str(d / r["file"]) for r in rows if r["kind"] == "board")
    t0 = time.perf_counter()
    res = calibrate_files(boards, spec)
    t1 = time.perf_counter()
    cam_file = save_camera(res.camera, workdir / "camera.yaml")
    kinds = ("teach", "endstop") if endstop else ("teach",)
    teach = [(float(r["position_m"]), d / r["file"]) for r in rows if r["kind"] in kinds]
    sweep = [d / r["file"] for r in rows if r["kind"] == "sweep"]
    L = float(truth["beam"]["length_m"])
    extra = {}
    if plane:
        extra = dict(plane_image=sorted((d / "noball").glob("board_on_beam.*"))[0], pattern=spec,
                     plane_offset_m=float(b["board_on_beam_plane_offset_m"]))
    rig, _res, notes = calibrate_beam(beam=BeamGeometry(length_m=L, pivot_from_left_m=L / 2), ball_at=teach,
                                      camera_file=cam_file, rig_dir=workdir, command="bench_pov", typed=frozenset(),
                                      sweep=sweep, **extra)
    if info is not None:
        info.update(camera=t1 - t0, beam=time.perf_counter() - t1, camera_rms_px=res.rms_px,
                    views=[v.method if v.used else "-" for v in res.views])
    return rig, rig.provenance.get("report", {}).get("geometry", {}), notes


def _baseline_centre(method: str, grey: np.ndarray, r_px: float, polarity: str):
    if method == "Hough":
        g = cv2.medianBlur(grey, 5)
        c = cv2.HoughCircles(g, cv2.HOUGH_GRADIENT, dp=1, minDist=r_px, param1=100, param2=20,
                             minRadius=int(0.85 * r_px), maxRadius=int(math.ceil(1.15 * r_px)))
        return None if c is None else (float(c[0, 0, 0]), float(c[0, 0, 1]))
    p = cv2.SimpleBlobDetector_Params()
    p.filterByArea, p.minArea, p.maxArea = True, 0.5 * math.pi * r_px ** 2, 1.5 * math.pi * r_px ** 2
    p.filterByColor, p.blobColor = True, 255 if polarity == "bright" else 0
    p.filterByCircularity, p.minCircularity = True, 0.6
    p.filterByInertia = p.filterByConvexity = False
    kps = cv2.SimpleBlobDetector_create(p).detect(grey)
    return None if not kps else (float(kps[0].pt[0]), float(kps[0].pt[1]))


def true_rig(truth: dict, rig: Rig) -> Rig:
    """The rig as rendered (``rig_truth.yaml``: intrinsics, lens, pose, beam), with ``rig``'s
    detection settings (the appearance calibrated from the images, the outline's scale among
    them when the calibrated radius is more than 5% off the ball's, as the calibration sets it
    for a typed radius): tracking with it separates the detector's error from the
    calibration's."""
    c, b = truth["camera"], truth["beam"]
    K = c["camera_matrix"]
    cam = replace(rig.camera, fx_px=K[0][0], fy_px=K[1][1], cx_px=K[0][2], cy_px=K[1][2],
                  distortion=tuple(float(v) for v in c["dist_coeffs"]))
    plane = PlaneMap.from_pose(cam, np.asarray(c["rvec_cam_rig"], float), np.asarray(c["t_cam_rig_m"], float))
    beam = BeamGeometry(length_m=b["length_m"], pivot_from_left_m=b["pivot_from_left_m"],
                        ball_centre_height_m=b["ball_centre_height_m"], ball_radius_m=b["ball_radius_m"])
    # the appearance includes the outline the images show: a calibrated radius smaller than the
    # ball's (a mirror-like ball's rim) is that outline's scale (detection.silhouette_scale)
    k = rig.detection.silhouette_scale * rig.beam.ball_radius_m / b["ball_radius_m"]
    det = replace(rig.detection, silhouette_scale=k if abs(k - 1.0) > 0.05 else rig.detection.silhouette_scale)
    return replace(rig, camera=cam, plane=plane, beam=beam, detection=det)


def evaluate(d: Path, plane: bool = False, endstop: bool = False) -> dict:
    rows, truth = load(d)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        try:
            rig, geometry, notes = calibrate(d, rows, truth, Path(tmp), plane, endstop)
        except Exception as exc:   # a calibration that fails is a row of the table, with why
            return {"rig": d.name, "error": f"{type(exc).__name__}: {exc}"}
        t_cal = time.perf_counter() - t0
    out = {"rig": d.name, "calibration_s": t_cal, "geometry": geometry, "truth_beam": truth["beam"],
           "polarity": rig.detection.polarity, "colour": rig.detection.ball_colour_bgr}
    rig_true = true_rig(truth, rig)
    # the fitted pose against the rendered one: the rotation between them in the rig frame, its
    # part about the beam's axis (the tilt the images see only through perspective), degrees
    # (NaN when the calibration fitted no pose: a line map of the level images only)
    out["tilt_err_deg"] = math.nan
    if rig.plane.has_pose:
        dR = (cv2.Rodrigues(np.asarray(rig_true.plane.rvec_cam_rig, float))[0].T
              @ cv2.Rodrigues(np.asarray(rig.plane.rvec_cam_rig, float))[0])
        out["tilt_err_deg"] = math.degrees(float(cv2.Rodrigues(dR)[0].ravel()[0]))
    with_true = []          # ours again, through the true rig: the detector's share of the error
    methods = {"ours": [], "Hough": [], "SBD": []}
    found = {k: 0 for k in methods}
    false = {k: 0 for k in methods}
    angle_err, visible, noball = [], 0, 0
    r_typ = float(np.median([float(r["radius_px"]) for r in rows if r["kind"] == "teach"]))
    for r in rows:
        if r["kind"] not in ("track", "noball"):
            continue
        img = cv2.imread(str(d / r["file"]), cv2.IMREAD_ANYCOLOR | cv2.IMREAD_ANYDEPTH)
        grey = to_grey(img)
        has_ball = r["kind"] == "track" and r["ball_visible"] == "1"
        det, m = BallSensor(rig).measure(Frame(img, 0.0, 0))
        visible += has_ball
        noball += not has_ball
        if has_ball:
            a_true, p_true = float(r["beam_angle_rad"]), float(r["position_m"])
            _, mt = BallSensor(rig_true).measure(Frame(img, 0.0, 0))
            if mt.status is Status.OK:
                with_true.append(mt.position_m - p_true)
            if m.status is Status.OK:
                found["ours"] += 1
                methods["ours"].append(m.position_m - p_true)
                angle_err.append(m.beam_angle_rad - a_true)
            ex, ey = float(r["ellipse_x_px"]), float(r["ellipse_y_px"])
            for k in ("Hough", "SBD"):
                c = _baseline_centre(k, grey, r_typ, rig.detection.polarity)
                if c is not None and math.hypot(c[0] - ex, c[1] - ey) <= 3.0:
                    found[k] += 1
                    pos = plane_to_position(rig, image_to_plane(rig, np.array([c])), a_true)[0]
                    methods[k].append(pos - p_true)
        else:
            false["ours"] += m.status is Status.OK
            for k in ("Hough", "SBD"):
                false[k] += _baseline_centre(k, grey, r_typ, rig.detection.polarity) is not None
    out.update(visible=visible, noball=noball, found=found, false=false,
               rms_mm={k: 1e3 * float(np.sqrt(np.mean(np.square(v)))) if v else math.nan for k, v in methods.items()},
               max_mm={k: 1e3 * float(np.max(np.abs(v))) if v else math.nan for k, v in methods.items()},
               true_rig_rms_mm=1e3 * float(np.sqrt(np.mean(np.square(with_true)))) if with_true else math.nan,
               true_rig_found=len(with_true),
               angle_rms_mrad=1e3 * float(np.sqrt(np.mean(np.square(angle_err)))) if angle_err else math.nan)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", default=str(ROOT / "tests" / "data" / "pov"))
    ap.add_argument("--rig", nargs="*", default=None, help="only these rigs")
    ap.add_argument("--mode", choices=("images", "endstop", "plane", "both", "all"), default="all",
                    help="images: calibrated from the teach-in, sweep and board views, only the length "
                         "typed; endstop: the same with the two end-stop images as teach-in images too; "
                         "plane: the images with the board flat on the beam (--plane) and its offset typed; "
                         "both: images and plane; all (default): the three tables")
    ap.add_argument("--size", default=None, metavar="WxH",
                    help="every image of the rigs resized to WxH first (cubic; JPEG quality 92), e.g. "
                         "4000x3000 for photos at phone resolution; the 'true rig' column then does not "
                         "apply (its camera is the rendered size's)")
    ap.add_argument("--scales", action="store_true",
                    help="only print each rig's plane scale across the beam along it, as rendered (what "
                         "vision.beam_angle.SCALED_PROFILES_MIN_CHANGE is compared with)")
    ap.add_argument("--tilt-prior", type=float, default=None, metavar="RAD",
                    help="the pose fit's prior sigma on the plane's tilt about the beam's axis for this run "
                         "(calibration.rig_pose.PITCH_PRIOR_SIGMA_RAD, default its value): how that value "
                         "was chosen")
    args = ap.parse_args()
    if args.tilt_prior is not None:
        rig_pose.PITCH_PRIOR_SIGMA_RAD = float(args.tilt_prior)
    cv2.setNumThreads(1)
    data = Path(args.data)
    names = args.rig or sorted(p.name for p in data.iterdir() if (p / "truth.csv").exists())
    if args.scales:
        scales_table(data, names)
        return
    if args.size:
        w, h = (int(v) for v in args.size.lower().split("x"))
        tmp = tempfile.TemporaryDirectory()
        data = _resized(data, names, w, h, Path(tmp.name))
    modes = {"both": ("images", "plane"), "all": ("images", "endstop", "plane")}.get(args.mode, (args.mode,))
    for k, mode in enumerate(modes):
        if k:
            print()
        print({"images": "calibrated from the images, only the beam's length typed",
               "endstop": "calibrated from the images with the two end-stop images as teach-in images too (the "
                          "beam tilted each way, the ball at its lower end), only the beam's length typed",
               "plane": "calibrated with the board flat on the beam's front face too (--plane; the offset from "
                        "its surface to the ball-centre plane typed)"}[mode])
        table(data, names, mode == "plane", mode == "endstop")


def scales_table(data: Path, names: list) -> None:
    """Each rig's scale across the beam (image pixels per metre along the plane's normal) over
    the beam at 0 and +/-0.15 rad, as a share of the pivot's when level, as rendered; and whether
    the beam angle's profiles follow it on that rig (``vision.beam_angle.plane_scale_px``)."""
    from vision import beam_angle

    print(f"plane scale across the beam along it, as rendered (profiles scaled from a change of "
          f"{beam_angle.SCALED_PROFILES_MIN_CHANGE:.0%})")
    print(f"{'rig':22s} {'min':>6s} {'max':>6s}  profiles")
    for name in names:
        _, truth = load(data / name)
        c, b = truth["camera"], truth["beam"]
        K = c["camera_matrix"]
        cam = CameraModel(int(c["image_width"]), int(c["image_height"]), K[0][0], K[1][1], K[0][2], K[1][2],
                          tuple(float(v) for v in c["dist_coeffs"]))
        rig = Rig(camera=cam, plane=PlaneMap.from_pose(cam, np.asarray(c["rvec_cam_rig"], float),
                                                       np.asarray(c["t_cam_rig_m"], float)),
                  beam=BeamGeometry(length_m=b["length_m"], pivot_from_left_m=b["pivot_from_left_m"],
                                    ball_centre_height_m=b["ball_centre_height_m"], ball_radius_m=b["ball_radius_m"]),
                  detection=DetectionSettings())
        _, lo, hi = beam_angle.plane_scale_change(rig)
        scaled = math.isfinite(beam_angle.plane_scale_px(rig))
        print(f"{name:22s} {lo:6.3f} {hi:6.3f}  {'in the plane' if scaled else 'image pixels'}")


def _resized(data: Path, names: list, w: int, h: int, out: Path) -> Path:
    """A copy of the rigs ``names`` with every image resized to ``w`` x ``h`` (the truth files
    as they are: positions and angles do not change with the image's size)."""
    for n in names:
        for p in (data / n).rglob("*"):
            q = out / n / p.relative_to(data / n)
            if p.is_dir():
                continue
            q.parent.mkdir(parents=True, exist_ok=True)
            if p.suffix.lower() in (".png", ".jpg", ".jpeg"):
                im = cv2.imread(str(p), cv2.IMREAD_UNCHANGED)
                cv2.imwrite(str(q), cv2.resize(im, (w, h), interpolation=cv2.INTER_CUBIC),
                            [cv2.IMWRITE_JPEG_QUALITY, 92] if q.suffix.lower() in (".jpg", ".jpeg") else [])
            elif p.name in ("truth.csv", "rig_truth.yaml"):
                q.write_bytes(p.read_bytes())
    return out


def table(data: Path, names: list, plane: bool, endstop: bool = False) -> None:
    t0 = time.perf_counter()
    res = [evaluate(data / n, plane, endstop) for n in names]
    head = (f"{'rig':20s} {'found':>7s} {'rms mm':>7s} {'max mm':>7s} {'ang mrad':>8s} {'false':>6s} "
            f"{'true rig':>14s} {'tilt':>6s} | "
            f"{'h mm (true)':>23s} {'pivot mm (true)':>23s} {'R mm (true)':>21s} | "
            f"{'Hough found rms/max':>20s} {'false':>5s} | {'SBD found rms/max':>18s} {'false':>5s}")
    print(head)
    print("-" * len(head))
    for r in res:
        if "error" in r:
            print(f"{r['rig']:20s} calibration failed: {r['error'][:150]}")
            continue
        g, tb = r["geometry"], r["truth_beam"]

        def geo(key, tkey):
            v = g.get(key, {}).get("value_m", math.nan)
            sg = g.get(key, {}).get("sigma_m", math.nan)
            how = g.get(key, {}).get("how", "")
            sg = "assumed" if how == "assumed" else ("" if sg is None or not math.isfinite(sg) else f"+/-{1e3 * sg:.1f}")
            return f"{1e3 * v:6.1f} {sg:>8s} ({1e3 * float(tb[tkey]):5.1f})"

        def base(k):
            return f"{r['found'][k]:>3d}/{r['visible']:<3d} {r['rms_mm'][k]:5.2f}/{r['max_mm'][k]:5.2f}"

        print(f"{r['rig']:20s} {r['found']['ours']:>3d}/{r['visible']:<3d} {r['rms_mm']['ours']:7.3f} "
              f"{r['max_mm']['ours']:7.3f} {r['angle_rms_mrad']:8.2f} {r['false']['ours']:>2d}/{r['noball']:<3d}  "
              f"{r['true_rig_found']:>3d} {r['true_rig_rms_mm']:7.3f} mm {r['tilt_err_deg']:+6.1f} | "
              f"{geo('ball_centre_height_m', 'ball_centre_height_m'):>23s} {geo('pivot_from_left_m', 'pivot_from_left_m'):>23s} "
              f"{geo('ball_radius_m', 'ball_radius_m'):>21s} | {base('Hough'):>20s} {r['false']['Hough']:>5d} | "
              f"{base('SBD'):>18s} {r['false']['SBD']:>5d}")
    print(f"\nfound: status ok (ours) / centre within 3 px of the true silhouette's (baselines); errors over the "
          f"found frames, beam at up to +/-0.15 rad; false: an answer on a frame without a ball; true rig: "
          f"our detections mapped through the rig as rendered (found, rms): the detector's share of the error; "
          f"tilt: the fitted pose's rotation from the rendered one about the beam's axis, deg "
          f"({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    sys.exit(main())
