"""Subcommands of ``ballbeam`` that belong to ``vision``: argument parsing only, one library call each."""
from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    """Add this package's subcommands (``track``; ``render`` from vision.synthetic)."""
    from vision.synthetic import cli as synthetic_cli

    synthetic_cli.register(sub)
