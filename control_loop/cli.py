"""ballbeam: a camera as the ball sensor of a ball-and-beam rig, and the loop around it.

Subcommands:
  demo        closed-loop simulation with the camera in the loop (the main job)
  design      the paper's linear model and pole placement, reproduced side by side
  track       measure the ball in recorded, live or synthetic frames -> CSV
  render      write synthetic frames with exact ground truth
  calibrate   calibrate a camera (lens) or a rig (beam geometry, metres, volts)

Run ``ballbeam SUBCOMMAND --help`` for the options and an example.
"""
from __future__ import annotations

import argparse
import sys


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every subcommand registered (no heavy imports)."""
    from calibration import cli as calibration_cli
    from control_loop import commands as control_cli
    from vision import cli as vision_cli

    parser = argparse.ArgumentParser(
        prog="ballbeam", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = parser.add_subparsers(dest="command", metavar="SUBCOMMAND")
    control_cli.register(sub)
    vision_cli.register(sub)
    calibration_cli.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``ballbeam`` console script. Returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    from calibration.validate import RigFileError

    try:
        return int(args.func(args) or 0)
    except (OSError, RigFileError) as exc:
        # bad input: a missing or unreadable file, a rig or camera file that does not validate
        print(f"ballbeam {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"ballbeam {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
