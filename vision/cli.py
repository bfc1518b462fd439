"""Subcommands of ``ballbeam`` that belong to ``vision``: argument parsing only, one library call each."""
from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    """Add this package's subcommands to the ``ballbeam`` parser."""
