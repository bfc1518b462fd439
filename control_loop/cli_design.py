"""The ``ballbeam design`` subcommand: argument parsing only, one library call."""
from __future__ import annotations

import argparse

DESCRIPTION = """\
Reproduce the paper's linear model and pole-placement design, side by side with the printed
numbers: A and B (the nonlinear model linearised vs eq. 35, every entry with its residual),
Ad and Bd (zero-order hold vs eq. 37, the Bd[2] sign typo called out), discrete eigenvalues,
controllability and observability, zeros, and the pole-placement gains (ours and the paper's,
with the closed-loop poles each set gives)."""

EPILOG = """\
examples:
  ballbeam design
  ballbeam design --json > design.json
"""


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``design`` to the ``ballbeam`` parser."""
    parser = sub.add_parser(
        "design",
        help="the paper's linear model and pole placement, reproduced side by side",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--json", action="store_true",
                        help="print the report as JSON instead of the table")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Compute the design report and print it (table or JSON). Returns the exit code."""
    import json

    from control_loop.design import design_report

    report = design_report()
    if args.json:
        print(json.dumps(report.to_dict(), indent=2))
    else:
        print(report.to_text())
    return 0
