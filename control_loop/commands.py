"""Subcommands of ``ballbeam`` that belong to ``control_loop``: argument parsing only."""
from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    """Add this package's subcommands to the ``ballbeam`` parser."""
