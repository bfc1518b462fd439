"""The full-frame search's compiled kernels (placeholder while they are written)."""
from __future__ import annotations

from numba import njit


@njit(cache=True)
def candidates():
    return 0


SIGNATURES: list = []
