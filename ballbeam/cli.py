"""ballbeam: a camera as the ball sensor of a ball-and-beam rig, and the loop around it.

Subcommands:
  demo        closed-loop simulation with the camera in the loop (the main job)
  design      the paper's linear model and pole placement, reproduced side by side
  track       measure the ball in recorded, live or synthetic frames -> CSV
  render      write synthetic frames with exact ground truth
  calibrate   calibrate a camera (lens) or a rig (beam geometry, metres, volts)

Run ``ballbeam SUBCOMMAND --help`` for the options and an example.
Exit codes: 0 done, 1 the work failed, 2 bad input (an option, a value, a file), 130 interrupted.
"""
from __future__ import annotations

import argparse
import shlex
import sys


def _version() -> str:
    try:
        from importlib.metadata import version

        return version("ballbeam-sensor")
    except Exception:  # not installed (running from a checkout)
        return "unknown"


def _one_blas_thread() -> None:
    """OpenBLAS (numpy's and scipy's) on one thread, unless the environment says otherwise.

    The command's matrices are small (the plant's 4 states, 3x3 rotations, per-ray fits); the
    few large products (a ray per pixel, once) gain nothing from threads, and after each
    threaded call OpenBLAS's workers spin for ~0.1 s: in ``demo`` they took the core the
    renderer's second thread needs, ~4 ms lost on one frame in eight for the loop's first
    ~50 frames (this project's 2-core machine, a scratch run timing each render of the demo's
    loop; the whole: ``OPENBLAS_NUM_THREADS=2 python benchmarks/bench_loop.py`` 75x real time,
    96x with the bench's own default of one). Must run before numpy is imported (``ballbeam``
    itself imports none)."""
    import os

    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


def _quiet_libraries() -> None:
    """No log lines from OpenCV and FFmpeg on stderr (a broken PNG, a cut video, a missing
    camera): each is reported once, by ballbeam, as a status row or a message; ``--debug``
    keeps them."""
    import os

    os.environ.setdefault("OPENCV_LOG_LEVEL", "SILENT")
    os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")   # AV_LOG_QUIET
    if "cv2" in sys.modules:
        cv2 = sys.modules["cv2"]
        try:
            cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_SILENT)
        except AttributeError:   # a build without the logging module
            pass


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every subcommand registered (no heavy imports: ``--help`` is
    instant)."""
    from ballbeam.commands import calibrate, demo, design, render, track

    parser = argparse.ArgumentParser(prog="ballbeam", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"ballbeam {_version()}")
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                        help="on an error, also print the traceback")
    parser.add_argument("--debug", action="store_true", default=False, help="on an error, also print the traceback")
    sub = parser.add_subparsers(dest="command", metavar="SUBCOMMAND")
    for module in (demo, design, track, render, calibrate):
        module.register(sub, common)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``ballbeam`` console script. Returns the exit code.

    The one error policy (:mod:`ballbeam.errors`): bad input exits 2, failed work 1, with a
    message naming what and where; no traceback unless ``--debug``. The command line recorded
    in the files written (``args.command_line``) is the words this call was given.
    """
    words = list(sys.argv[1:] if argv is None else argv)
    _one_blas_thread()
    parser = build_parser()
    try:
        args = parser.parse_args(words)
    except SystemExit as exc:   # argparse's usage error (exit 2, message printed) or --help (0)
        return int(exc.code or 0) if not isinstance(exc.code, str) else 2
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    args.command_line = shlex.join(["ballbeam", *words])
    from ballbeam.errors import EXIT_INTERRUPTED, classify

    if not args.debug:
        _quiet_libraries()

    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print(f"ballbeam {args.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as exc:  # the one place errors become messages and exit codes
        code, message, bug = classify(exc)
        if args.debug:
            import traceback

            traceback.print_exc()
        print(f"ballbeam {args.command}: error: {message}", file=sys.stderr)
        return code


if __name__ == "__main__":
    sys.exit(main())
