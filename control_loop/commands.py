"""Subcommands of ``ballbeam`` that belong to ``control_loop``: argument parsing only."""
from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``demo`` and ``design`` to the ``ballbeam`` parser."""
    from control_loop import cli_demo, cli_design

    cli_demo.register(sub)
    cli_design.register(sub)
