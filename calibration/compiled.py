"""Compiled kernels on demand: numba imported on first use, each kernel compiled once per install
(``cache=True``), one line on stderr while that happens.

What this module is for: loading a module of numba kernels when something that needs it is
built (a renderer, a sensor), never at import time, so ``--help``-level code paths and
``import vision.synthetic.render`` stay free of numba (~0.3 s to import) and of compilation. Not
for the kernels themselves (``vision.synthetic.render_kernels``, ``vision.track_kernels``).

How: a kernel module defines its kernels with ``numba.njit(cache=True)`` and no signature (so
importing it compiles nothing) and lists ``SIGNATURES = [(dispatcher, [signature, ...]), ...]``.
:meth:`KernelSet.load` imports it and compiles every listed signature explicitly; numba's cache
(``__pycache__`` beside the module, or ``NUMBA_CACHE_DIR``) turns that into a load from disk
after the first run. A numba event listener sees real compilations only (a cache hit is not
one), so the message is printed exactly when compiling happens, once, with the time it took.
After loading, the listed dispatchers refuse to compile new signatures: a call with other
argument types raises TypeError instead of compiling silently in the middle of a run.

Sharing: this module imports only the standard library (and numba inside :meth:`load`), and it
lives on the lowest floor so that the renderer (``vision.synthetic.render.KERNELS``) and the
vision (``vision.kernels.TRACK_KERNELS``) share it; ``control_loop``, which may import nothing of
ours, has its own small copy of the idea (``control_loop.compiled``).
"""
from __future__ import annotations

import importlib
import sys
import threading
import time
from types import ModuleType


class KernelSet:
    """A module of numba kernels, loaded and compiled on first use.

    Parameters
    ----------
    module : str
        Dotted name of the kernel module (defines ``SIGNATURES``).
    label : str
        What to call the kernels in the one-line message, e.g. "the renderer's kernels".

    Attributes
    ----------
    load_time_s : float or None
        Wall time of the first :meth:`load` (import, cache loads and compilations).
    compile_time_s : float
        Part of it spent compiling (0 when everything came from the cache).
    """

    def __init__(self, module: str, label: str):
        self.module = module
        self.label = label
        self.load_time_s: float | None = None
        self.compile_time_s = 0.0
        self._mod: ModuleType | None = None
        self._lock = threading.Lock()

    @property
    def loaded(self) -> bool:
        return self._mod is not None

    def load(self) -> ModuleType:
        """The kernel module with every listed signature compiled (or loaded from the cache)."""
        if self._mod is not None:
            return self._mod
        with self._lock:
            if self._mod is None:
                t0 = time.perf_counter()
                mod = importlib.import_module(self.module)
                announce = _announcer(self.label)
                from numba.core import event

                with event.install_listener("numba:compile", announce):
                    for dispatcher, signatures in mod.SIGNATURES:
                        for sig in signatures:
                            dispatcher.compile(sig)
                        dispatcher.disable_compile()
                announce.finish()
                self.compile_time_s = announce.seconds
                self.load_time_s = time.perf_counter() - t0
                self._mod = mod
        return self._mod


def _announcer(label: str):
    """A numba event listener printing one line when the first real compilation starts."""
    from numba.core import event

    class Announce(event.Listener):
        def __init__(self):
            self.t0: float | None = None
            self.seconds = 0.0

        def on_start(self, ev):
            if self.t0 is None:
                self.t0 = time.perf_counter()
                print(f"compiling {label} (first run only) ...", end="", file=sys.stderr, flush=True)

        def on_end(self, ev):
            pass

        def finish(self):
            if self.t0 is not None:
                self.seconds = time.perf_counter() - self.t0
                print(f" {self.seconds:.1f} s", file=sys.stderr, flush=True)

    return Announce()
