"""Compiled kernels of the loop on demand: numba imported when a simulation first needs them,
each kernel compiled once per install (``cache=True``), one line on stderr while that happens.

What this module is for: control_loop's own copy of ``calibration.compiled.KernelSet`` (the
renderer's and the vision's loader), because this package imports nothing of ours (the house's
rule, ``tests/test_layers.py``); the same idea in fewer lines: import the kernel module, compile
its listed signatures (numba's cache makes that a load from disk after the first run; a numba
event listener tells a real compilation from a cache hit), then refuse new signatures. And the
choice between the kernels and the plain-Python reference (:func:`use_plant_kernels`). Not for
the kernels (``control_loop.plant_kernels``).
"""
from __future__ import annotations

import importlib
import sys
import threading
import time
from contextlib import contextmanager, nullcontext
from contextvars import ContextVar
from types import ModuleType

KERNEL_CHOICES = ("compiled", "numpy")


class LoopKernels:
    """A module of numba kernels (listing ``SIGNATURES``), loaded on first use.

    Attributes
    ----------
    compile_time_s : float
        Time the first :meth:`load` spent compiling (0 when everything came from the cache).
    """

    def __init__(self, module: str, label: str):
        self.module, self.label = module, label
        #: ``parallel(module, jobs)``: compiles a cold cache's jobs (job 0 done) with helper
        #: processes (the application sets ``calibration.compiled.compile_in_parallel``, which
        #: this package may not import); None: one after the other here
        self.parallel = None
        #: ``cache_missing(jobs)``: whether numba's cache lacks them (a first run), from the
        #: application beside ``parallel`` (``calibration.compiled.cache_missing``)
        self.cache_missing = None
        #: ``lock()``: a context manager held around the load, one process at a time (the
        #: application sets ``calibration.compiled.compile_lock``); None: no lock
        self.lock = None
        self.compile_time_s = 0.0
        self._mod: ModuleType | None = None
        self._lock = threading.Lock()

    def load(self) -> ModuleType:
        if self._mod is None:
            with self._lock, (self.lock() if self.lock is not None else nullcontext()):
                if self._mod is None:
                    mod = importlib.import_module(self.module)
                    from numba.core import event

                    seen = {"t0": None}

                    class _Announce(event.Listener):
                        def on_start(self_, ev):
                            if seen["t0"] is None:
                                seen["t0"] = time.perf_counter()
                                print(f"compiling {self.label} (first run only) ...", end="", file=sys.stderr,
                                      flush=True)

                        def on_end(self_, ev):
                            pass

                    with event.install_listener("numba:compile", _Announce()):
                        jobs = [(d, sig) for d, sigs in mod.SIGNATURES for sig in sigs]
                        if self.parallel is not None and self.cache_missing is not None \
                                and self.cache_missing(jobs):
                            self.parallel(self.module, jobs, done=0)   # a first run: all shared
                        elif jobs:
                            jobs[0][0].compile(jobs[0][1])
                            if seen["t0"] is not None and self.parallel is not None:
                                # a stale cache: the rest shared with helper processes
                                self.parallel(self.module, jobs)
                        for dispatcher, signatures in mod.SIGNATURES:
                            for sig in signatures:
                                dispatcher.compile(sig)
                        for dispatcher, _ in mod.SIGNATURES:     # (once all are in)
                            dispatcher.disable_compile()
                    if seen["t0"] is not None:
                        self.compile_time_s = time.perf_counter() - seen["t0"]
                        print(f" {self.compile_time_s:.1f} s", file=sys.stderr, flush=True)
                    self._mod = mod
        return self._mod


#: the plant's integrator and the filter's cores (control_loop.plant_kernels, .filter_kernels)
PLANT_KERNELS = LoopKernels("control_loop.plant_kernels", "the loop's kernels")

_CHOICE: ContextVar = ContextVar("plant_kernels", default="compiled")


def plant_kernels() -> ModuleType | None:
    """The compiled plant kernels when they are the choice here (the default), else None."""
    return PLANT_KERNELS.load() if _CHOICE.get() == "compiled" else None


@contextmanager
def use_plant_kernels(choice: str):
    """``with use_plant_kernels("numpy"): simulate(...)``: the plain-Python reference inside."""
    if choice not in KERNEL_CHOICES:
        raise ValueError(f"kernels: expected one of {KERNEL_CHOICES}, got {choice!r}")
    token = _CHOICE.set(choice)
    try:
        yield
    finally:
        _CHOICE.reset(token)

