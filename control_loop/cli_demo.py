"""The ``ballbeam demo`` subcommand: argument parsing only, one library call."""
from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``demo`` to the ``ballbeam`` parser."""
