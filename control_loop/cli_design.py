"""The ``ballbeam design`` subcommand: argument parsing only, one library call."""
from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``design`` to the ``ballbeam`` parser."""
