"""The ``ballbeam render`` subcommand: argument parsing only."""
from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``render`` to the ``ballbeam`` parser."""
