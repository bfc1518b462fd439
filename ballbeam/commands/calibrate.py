"""The ``ballbeam calibrate`` subcommands: argument parsing only, one library call each.

``ballbeam calibrate camera``: lens intrinsics from pattern images -> camera.yaml (ROS camera_info).
``ballbeam calibrate beam``: the beam in the image (teach-in, end points, plane pose) -> rig.yaml.
"""
from __future__ import annotations

import argparse

_CAMERA_EPILOG = """\
examples:
  ballbeam calibrate camera shots/*.png --pattern chessboard --size 9x6 --spacing 0.025 -o camera.yaml
  ballbeam calibrate camera left*.jpg --pattern acircles --size 4x11 --spacing 0.01 -o camera.yaml
  ballbeam calibrate camera board*.png --pattern charuco --size 7x5 --spacing 0.04 --marker 0.03

--size is OpenCV's pattern size: inner corners for a chessboard, squares for ChArUco, circles
(per row x rows) for circle grids as cv2.findCirclesGrid counts them. For acircles, --spacing
is the distance between rows (half the distance between circles within a row).
The report (views used/rejected and why, RMS, per-view errors, hold-out, coverage) is printed
and stored in the camera file's calibration_report block.
"""

_BEAM_EPILOG = """\
examples:
  # teach-in: ball resting at known distances from the left end, beam level
  ballbeam calibrate beam --length 0.98 --camera camera.yaml \\
      --ball-at 0.10 b010.png --ball-at 0.49 b049.png --ball-at 0.88 b088.png -o rig.yaml
  # the beam's end points (at the pivot axis' height) on a reference image, no lens calibration
  ballbeam calibrate beam --length 0.98 --left 41,262 --right 603,248 --reference ref.png -o rig.yaml
  # best: pattern held flat on the beam's front face gives the plane; teach-in fixes the line
  ballbeam calibrate beam --length 0.98 --camera camera.yaml --plane face.png --plane-offset 0.012 \\
      --pattern chessboard --size 9x6 --spacing 0.02 --ball-at 0.10 b010.png --ball-at 0.88 b088.png

Models: with --plane, the beam line is fitted in metres in the ball-centre plane (2 points are
enough, more are checked). Without it: 2 points give a similarity along the beam (isotropic
scale assumed), 3 or more a 1-D projective map along the beam. Each point's residual is
reported in millimetres; the report is stored in the rig file's provenance.
"""


#: pixel coordinates taken for --left/--right: within 100 000 px of the image's origin
_MAX_PX = 1e5
#: the beam's two ends closer than this in the image cannot give its scale
MIN_END_DISTANCE_PX = 10.0


def _xy(text: str) -> tuple[float, float]:
    import math

    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected X,Y in pixels, e.g. 41.5,262") from None
    if not all(math.isfinite(v) and abs(v) <= _MAX_PX for v in (x, y)):
        raise argparse.ArgumentTypeError(f"{text!r}: expected X,Y in pixels, finite and within {_MAX_PX:g} px")
    return x, y


def _size(text: str) -> tuple[int, int]:
    """``--size CxR``: 2 .. 100 per side (a pattern of more than 100 x 100 points is no pattern
    any camera resolves, and its detection would take minutes)."""
    parts = text.lower().replace(",", "x").split("x")
    try:
        c, r = (int(v, 10) for v in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected COLSxROWS, e.g. 9x6") from None
    if not (2 <= c <= 100 and 2 <= r <= 100):
        raise argparse.ArgumentTypeError(f"{text!r}: columns and rows must be 2 .. 100")
    return c, r


def _holdout(text: str) -> int:
    """``--holdout-every K``: 0 (none) or 2 .. 1000; 1 would hold out every view."""
    from ballbeam.options import parse_number

    try:
        k = parse_number(text, lo=0, hi=1000, integer=True, what="0 (no hold-out) or a view count")
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    if k == 1:
        raise argparse.ArgumentTypeError("1 would hold out every view, leaving none to calibrate on: give 0 "
                                         "(no hold-out) or 2 or more")
    return int(k)


def _add_pattern_args(p: argparse.ArgumentParser, required: bool) -> None:
    from ballbeam.options import ball_colour, number

    p.add_argument("--pattern", choices=("chessboard", "charuco", "circles", "acircles"), required=required,
                   help="calibration pattern kind")
    p.add_argument("--size", type=_size, required=required, metavar="CxR", help="OpenCV pattern size, e.g. 9x6")
    # metres: a printed pattern's square is millimetres to centimetres; 1 m is a generous cap
    p.add_argument("--spacing", type=number(lo=0, hi=1.0, lo_open=True, unit="m", what="a spacing in metres"),
                   required=required, metavar="METRES", help="square side / circle spacing, metres (0 .. 1)")
    p.add_argument("--marker", type=number(lo=0, hi=1.0, unit="m", what="a marker side in metres"), default=0.0,
                   metavar="METRES", help="ChArUco marker side, metres (default 0.75 x --spacing)")
    p.add_argument("--dictionary", default="DICT_4X4_50", help="ChArUco ArUco dictionary (default %(default)s)")


def _pattern(args: argparse.Namespace):
    from ballbeam.errors import UsageError
    from calibration.patterns import PatternSpec

    if args.pattern is None:
        return None
    if args.size is None or args.spacing is None:
        raise UsageError("--pattern needs --size and --spacing")
    c, r = args.size
    if args.pattern == "charuco":
        import cv2

        if not (args.dictionary.startswith("DICT_") and hasattr(cv2.aruco, args.dictionary)):
            known = sorted(n for n in dir(cv2.aruco) if n.startswith("DICT_"))
            raise UsageError(f"--dictionary {args.dictionary!r}: not an ArUco dictionary (known: {', '.join(known)})")
        if args.marker and args.marker >= args.spacing:
            raise UsageError(f"--marker {args.marker:g}: must be smaller than --spacing {args.spacing:g} (the "
                             "marker sits inside a square)")
        # a dictionary holds a fixed number of markers; a board needs one per white square
        n_markers = (c * r) // 2
        tail = args.dictionary.rsplit("_", 1)[-1]
        cap = int(tail) if tail.isdigit() else None
        if cap is not None and n_markers > cap:
            raise UsageError(f"--size {c}x{r}: a ChArUco board of {c}x{r} squares needs {n_markers} markers, "
                             f"--dictionary {args.dictionary} has {cap}")
    elif args.marker:
        raise UsageError(f"--marker is for --pattern charuco (not {args.pattern})")
    try:
        return PatternSpec(args.pattern, c, r, args.spacing, args.marker, args.dictionary)
    except ValueError as exc:
        raise UsageError(f"--pattern {args.pattern} --size {c}x{r}: {exc}") from None


def register(sub, common: argparse.ArgumentParser) -> None:
    """Add ``calibrate camera`` and ``calibrate beam`` to the ``ballbeam`` parser."""
    from ballbeam.options import ball_colour, number

    cal = sub.add_parser("calibrate", parents=[common], help="calibrate a camera (lens) or a rig (beam geometry, metres, volts)",
                         description="Calibrate a camera (lens intrinsics -> camera.yaml) or a rig "
                                     "(the beam in the image, pixels -> metres -> volts -> rig.yaml).",
                         epilog="examples:\n  ballbeam calibrate camera --help\n  ballbeam calibrate beam --help",
                         formatter_class=argparse.RawDescriptionHelpFormatter)
    cs = cal.add_subparsers(dest="target", metavar="{camera,beam}")
    cal.set_defaults(func=lambda a: (cal.print_help(), 2)[1])

    cam = cs.add_parser("camera", help="lens intrinsics from images of a pattern", parents=[common],
                        description="Calibrate the lens from images of a calibration pattern.",
                        epilog=_CAMERA_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    cam.add_argument("images", nargs="+", help="pattern images (same size)")
    _add_pattern_args(cam, required=True)
    cam.add_argument("--distortion-model", choices=("plumb_bob", "k1k2", "rational"), default="plumb_bob",
                     help="k1 k2 p1 p2 k3 (default), k3 fixed at 0, or the 8-coefficient rational model")
    cam.add_argument("--max-view-rms", type=number(lo=0, hi=100.0, lo_open=True, unit="px",
                                                   what="a reprojection RMS in pixels"),
                     default=None, metavar="PX",
                     help="reject views above this reprojection RMS, > 0 (default max(3 x median, 0.5 px))")
    cam.add_argument("--holdout-every", type=_holdout, default=4, metavar="K",
                     help="hold out every K-th view for the hold-out check (0: none, or 2 or more; "
                          "default %(default)s)")
    cam.add_argument("--name", default="camera", help="camera name in the file (ROS camera_name)")
    cam.add_argument("-o", "--output", default="camera.yaml", help="camera file to write (default %(default)s)")
    cam.add_argument("--force", action="store_true", help="let -o replace an input file (refused otherwise)")
    cam.set_defaults(func=run_camera)

    bm = cs.add_parser("beam", help="the beam in the image: teach-in, end points or plane pose -> rig file",
                       parents=[common],
                       description="Calibrate the rig: where the beam is in the image and how pixels "
                                   "become metres and volts.",
                       epilog=_BEAM_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    # a laboratory beam: 1 cm .. 20 m (the rig file's own limits); a ball 0.1 mm .. 0.5 m in radius
    bm.add_argument("--length", type=number(lo=0.01, hi=20.0, unit="m", what="a beam length in metres"),
                    required=True, metavar="METRES", help="beam length, metres (0.01 .. 20)")
    bm.add_argument("--pivot", type=number(lo=0, hi=20.0, unit="m", what="a distance in metres"), default=None,
                    metavar="METRES", help="pivot's distance from the left end (default: measured from tilted "
                                           "teach-in images, else half the length)")
    bm.add_argument("--ball-height", type=number(lo=0, hi=1.0, unit="m", what="a height in metres"),
                    default=None, metavar="METRES",
                    help="ball centre above the pivot axis, metres (default: measured from tilted teach-in "
                         "images, else the BW500's 18 mm)")
    bm.add_argument("--ball-radius", type=number(lo=1e-4, hi=0.5, unit="m", what="a radius in metres"),
                    default=None, metavar="METRES",
                    help="ball radius, metres (default: measured from the teach-in images)")
    bm.add_argument("--polarity", choices=("auto", "bright", "dark"), default="auto",
                    help="in grey, the ball brighter or darker than its surroundings (default auto: learned "
                         "from the teach-in images)")
    bm.add_argument("--ball-colour", type=ball_colour, default="auto", metavar="auto|B,G,R",
                    help="the ball's colour as the camera shows it (default auto: learned from colour teach-in "
                         "images when it separates the ball better than grey)")
    bm.add_argument("--camera", default=None, metavar="FILE", help="camera file from `calibrate camera`")
    bm.add_argument("--embed-camera", action="store_true",
                    help="copy the camera into the rig file instead of referencing --camera")
    bm.add_argument("--ball-at", nargs=2, action="append", default=[], metavar=("METRES", "IMAGE"),
                    help="teach-in: an image of the ball resting METRES from the left end, the beam level "
                         "or tilted (the angle is measured; tilted images, with --camera, measure the pivot "
                         "and the ball centre's height) (repeat)")
    bm.add_argument("--sweep", nargs="+", default=[], metavar="IMAGE",
                    help="images of the beam tilted to various angles with the ball resting anywhere on it "
                         "(e.g. frames of a recording of the beam moving): more evidence for the pivot and "
                         "the ball centre's height (with --camera)")
    bm.add_argument("--left", type=_xy, default=None, metavar="X,Y",
                    help="the beam's left end at the pivot axis' height, pixels")
    bm.add_argument("--right", type=_xy, default=None, metavar="X,Y", help="the beam's right end, pixels")
    bm.add_argument("--reference", default=None, metavar="IMAGE",
                    help="image on which --left/--right were read (gives the size without --camera)")
    bm.add_argument("--plane", default=None, metavar="IMAGE",
                    help="image of the pattern flat on the beam's front face (needs --camera and the pattern)")
    bm.add_argument("--plane-offset", type=number(lo=0, hi=1.0, unit="m", what="a distance in metres"),
                    default=0.0, metavar="METRES",
                    help="from the pattern's surface back to the plane of the ball's centre, metres")
    _add_pattern_args(bm, required=False)
    bm.add_argument("--model", choices=("auto", "similarity", "projective"), default="auto",
                    help="map along the beam without --plane (default: projective with >= 3 points)")
    volts = number(lo=-1000.0, hi=1000.0, unit="V", what="a voltage")
    bm.add_argument("--volts-left", type=volts, default=0.0, metavar="VOLTS", help="sensor voltage at the left end (V)")
    bm.add_argument("--volts-right", type=volts, default=10.0, metavar="VOLTS", help="sensor voltage at the right end (V)")
    bm.add_argument("-o", "--output", default="rig.yaml", help="rig file to write (default %(default)s)")
    bm.add_argument("--force", action="store_true",
                    help="write the rig even when its check questions it (end points outside the image, a "
                         "teach-in point far off the fit); let -o replace an input file")
    bm.set_defaults(func=run_beam)


def _check_output(path: str) -> None:
    """Raise an ``OSError`` saying why ``path`` cannot be written (checked before a calibration,
    so that its minutes are not lost on a typo in ``-o``)."""
    import os
    from pathlib import Path

    p = Path(path)
    parent = p.parent if str(p.parent) else Path(".")
    if p.is_dir():
        raise IsADirectoryError(f"output {path} is a directory")
    if not parent.is_dir():
        raise FileNotFoundError(f"output {path}: {parent} is not an existing folder")
    if not os.access(parent, os.W_OK):
        raise PermissionError(f"output {path}: folder {parent} is not writable")


def run_camera(args: argparse.Namespace) -> int:
    """``ballbeam calibrate camera``."""
    from pathlib import Path

    from ballbeam.paths import Place, check_outputs
    from calibration.intrinsics import calibrate_files
    from calibration.provenance import make_provenance
    from calibration.report import format_intrinsics_report, intrinsics_report_dict
    from calibration.rig_file import save_camera

    _check_output(args.output)
    check_outputs([Place("-o", Path(args.output))], [Place("IMAGES", Path(p)) for p in args.images],
                  force=args.force)
    res = calibrate_files(args.images, _pattern(args), name=args.name, distortion_model=args.distortion_model,
                          max_view_rms_px=args.max_view_rms, holdout_every=args.holdout_every)
    print(format_intrinsics_report(res))
    save_camera(res.camera, args.output, extra={"provenance": make_provenance(args.command_line),
                                                "calibration_report": intrinsics_report_dict(res)})
    print(f"wrote {args.output}")
    return 0


def _ball_at(args: argparse.Namespace) -> list[tuple[float, str]]:
    """``--ball-at METRES IMAGE`` pairs, each position on the beam, no image twice."""
    from ballbeam.errors import UsageError
    from ballbeam.options import parse_number

    out, seen = [], {}
    for metres, image in args.ball_at:
        try:
            pos = parse_number(metres, lo=0.0, hi=args.length, unit="m",
                               what="the ball's distance from the beam's left end")
        except ValueError as exc:
            raise UsageError(f"--ball-at {metres} {image}: {exc}") from None
        if image in seen:
            raise UsageError(f"--ball-at {metres} {image}: the image is given twice (also at {seen[image]} m); "
                             "each teach-in image shows the ball at one place")
        seen[image] = metres
        out.append((float(pos), image))
    return out


def run_beam(args: argparse.Namespace) -> int:
    """``ballbeam calibrate beam``."""
    import math
    from pathlib import Path

    from ballbeam.calibrate_rig import calibrate_beam
    from ballbeam.errors import UsageError, WorkFailed
    from ballbeam.paths import Place, check_outputs
    from ballbeam.rig_questions import question_rig
    from calibration.report import format_teach_in_report
    from calibration.rig import BeamGeometry, VoltageMap
    from calibration.rig_file import rig_from_dict, rig_to_dict, save_rig
    from calibration.validate import RigFileError

    _check_output(args.output)
    inputs = [Place(label, Path(v)) for label, v in (("--camera", args.camera), ("--reference", args.reference),
                                                      ("--plane", args.plane)) if v]
    inputs += [Place("--ball-at", Path(img)) for _m, img in args.ball_at]
    inputs += [Place("--sweep", Path(img)) for img in args.sweep]
    check_outputs([Place("-o", Path(args.output))], inputs, force=args.force)
    if (args.left is None) != (args.right is None):
        raise UsageError("--left and --right go together")
    if not args.ball_at and args.left is None:
        raise UsageError("give teach-in images (--ball-at) and/or the end points (--left/--right)")
    if args.left is not None:
        apart = math.dist(args.left, args.right)
        if apart < MIN_END_DISTANCE_PX:
            raise UsageError(f"--left {args.left[0]:g},{args.left[1]:g} and --right {args.right[0]:g},{args.right[1]:g} "
                             f"are {apart:.1f} px apart: the beam's ends must be at least {MIN_END_DISTANCE_PX:g} px "
                             "apart in the image")
    if args.embed_camera and args.camera is None:
        raise UsageError("--embed-camera needs --camera (the camera file to copy into the rig)")
    ball_at = _ball_at(args)
    typed = frozenset(k for k, v in (("pivot_from_left_m", args.pivot), ("ball_centre_height_m", args.ball_height),
                                     ("ball_radius_m", args.ball_radius)) if v is not None)
    default = BeamGeometry()    # (the BW500's: what is neither typed nor measured)
    if args.ball_height is None:
        args.ball_height = default.ball_centre_height_m
    if args.ball_radius is None:
        args.ball_radius = default.ball_radius_m
    pivot = args.length / 2 if args.pivot is None else args.pivot
    for ok, what in ((pivot <= args.length,
                      f"--pivot {pivot:g}: must lie on the beam (0 .. --length {args.length:g})"),
                     (args.ball_height < args.length,
                      f"--ball-height {args.ball_height:g}: must be less than --length {args.length:g} (metres?)"),
                     (args.ball_radius <= args.length / 2,
                      f"--ball-radius {args.ball_radius:g}: a ball wider than the --length {args.length:g} m beam"),
                     (args.volts_left != args.volts_right, "--volts-left and --volts-right must differ"),
                     (args.plane is None or args.model == "auto",
                      f"--model {args.model} is the map without --plane; with --plane the beam line is "
                      "fitted in the plane")):
        if not ok:
            raise UsageError(what)
    beam = BeamGeometry(length_m=args.length, pivot_from_left_m=pivot,
                        ball_centre_height_m=args.ball_height, ball_radius_m=args.ball_radius)
    ends = None if args.left is None else (args.left, args.right)
    projective = {"auto": None, "similarity": False, "projective": True}[args.model]
    pattern = _pattern(args)
    rig, res, notes = calibrate_beam(
        beam=beam, ball_at=ball_at, ends_px=ends, reference_image=args.reference,
        camera_file=args.camera, plane_image=args.plane, plane_offset_m=args.plane_offset,
        pattern=pattern, voltage=VoltageMap(args.volts_left, args.volts_right),
        projective=projective, embed_camera=args.embed_camera,
        rig_dir=Path(args.output).resolve().parent, command=args.command_line,
        polarity=args.polarity, colour=args.ball_colour, typed=typed, sweep=args.sweep)
    print(format_teach_in_report(res))
    for n in notes:     # (a note that is a warning says so itself)
        print(f"  {n}" if n.startswith("warning: ") else f"  note: {n}")
    questions = question_rig(res, rig.camera)
    if questions and not args.force:
        raise WorkFailed("the rig is questionable, not written: " + "; ".join(questions)
                         + " (--force writes it anyway)")
    for q in questions:
        print(f"  warning: {q}")
    try:
        # what is written must load: the file's checks (e.g. a beam over 20 m) are the last word
        rig_from_dict(rig_to_dict(rig), base_dir=Path(args.output).resolve().parent)
    except RigFileError as exc:
        raise RigFileError(f"the rig would not load, not written: {exc}") from None
    save_rig(rig, args.output)
    print(f"wrote {args.output}")
    return 0
