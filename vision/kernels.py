"""Which implementation the vision's per-frame arithmetic runs: the compiled kernels or the
numpy reference.

What this module is for: the choice, made by whoever builds a sensor (``SensorParams.kernels``,
``PixelTrackerParams.kernels``) and in force while it measures a frame, and otherwise by
:func:`use_kernels` (tests, benchmarks). The functions that have a compiled twin
(``subpixel.refine_disc`` and ``profile_radius``, ``beam_angle``'s edge fit, ``measure``'s map,
``detector``'s candidate search) ask :func:`active_kernels` and take the compiled path when it
returns a module. The default is the reference: a function called on its own (the rig
calibration, a script) never imports numba. Not for the kernels themselves
(:mod:`vision.track_kernels`, :mod:`vision.search_kernels`).

The two agree to rounding (centres within 1e-9 px on rendered frames; see
``tests/vision/test_track_kernels.py`` for what differs and why).
"""
from __future__ import annotations

from contextlib import contextmanager
from contextvars import ContextVar
from types import ModuleType

from calibration.compiled import KernelSet

#: the kernels of the tracking path and of the full-frame search (one module lists both)
TRACK_KERNELS = KernelSet("vision.track_kernels", "the vision's kernels")
KERNEL_CHOICES = ("compiled", "numpy")

_ACTIVE: ContextVar = ContextVar("vision_kernels", default=None)


def kernels_for(choice: str) -> ModuleType | None:
    """The kernel module for ``choice`` ("compiled": loaded, compiled on the first run of an
    install; "numpy": None)."""
    if choice not in KERNEL_CHOICES:
        raise ValueError(f"kernels: expected one of {KERNEL_CHOICES}, got {choice!r}")
    return TRACK_KERNELS.load() if choice == "compiled" else None


def active_kernels() -> ModuleType | None:
    """The compiled kernel module when the compiled path is in force here, else None."""
    return _ACTIVE.get()


def activate(module: ModuleType | None):
    """Put ``module`` (from :func:`kernels_for`) in force; returns the token for :func:`restore`
    (the sensors' per-frame form of :func:`use_kernels`, without a generator's overhead)."""
    return _ACTIVE.set(module)


def restore(token) -> None:
    _ACTIVE.reset(token)


@contextmanager
def use_kernels(choice: str):
    """``with use_kernels("compiled"): ...``: the compiled (or "numpy") path inside the block."""
    token = _ACTIVE.set(kernels_for(choice))
    try:
        yield
    finally:
        _ACTIVE.reset(token)
