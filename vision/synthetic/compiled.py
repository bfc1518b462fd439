"""Moved to :mod:`calibration.compiled` (shared by the renderer, the vision's kernels and the
tests); kept as an alias so that older imports keep working."""
from calibration.compiled import KernelSet

__all__ = ["KernelSet"]
