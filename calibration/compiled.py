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

import hashlib
import importlib
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from contextlib import contextmanager
from pathlib import Path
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
        with self._lock, compile_lock():
            if self._mod is None:
                t0 = time.perf_counter()
                mod = importlib.import_module(self.module)
                jobs = _jobs(mod)
                cold = cache_missing(jobs)
                extra = missing_expected(self.module) if cold and _spare_cores() > 0 else []
                announce = _announcer(", ".join([self.label] + [_EXPECTED[m] for m, _ in extra]))
                from numba.core import event

                with event.install_listener("numba:compile", announce):
                    if cold:
                        # a first run: every kernel shared with helper processes at once, with
                        # those of the other kernel sets this run will need (expect())
                        compile_in_parallel(self.module, jobs, done=0, extra=extra)
                    elif jobs:
                        jobs[0][0].compile(jobs[0][1])
                        if announce.t0 is not None:
                            # the cache is stale (the first kernel was compiled): the rest shared
                            compile_in_parallel(self.module, jobs)
                    for dispatcher, signatures in mod.SIGNATURES:
                        for sig in signatures:
                            dispatcher.compile(sig)      # the helpers' kernels: cache loads
                    # (refused only once all are in: a kernel whose cache entry is missing
                    # compiles here and may need a new variant of a listed helper)
                    for dispatcher, _ in mod.SIGNATURES:
                        dispatcher.disable_compile()
                announce.finish()
                self.compile_time_s = announce.seconds
                self.load_time_s = time.perf_counter() - t0
                self._mod = mod
        return self._mod

    def entry(self, name: str):
        """The compiled machine-code entry of kernel ``name`` (one listed signature), called
        without numba's dispatcher.

        The dispatcher types every argument on every call to pick the signature (~0.1-0.2 us an
        argument: ~5 us for the renderer's 38-argument frame kernel, a tenth of the Python
        around it). The entry unboxes the arguments as the signature says and checks little
        (an array's item size, not its dtype or layout): for callers that pass arrays they made
        themselves with the signature's types (the tests compare those callers' results with
        the numpy reference's). Kernels with several signatures: use the dispatcher."""
        dispatcher = getattr(self.load(), name)
        if len(dispatcher.overloads) != 1:
            raise ValueError(f"{self.module}.{name}: {len(dispatcher.overloads)} compiled signatures, "
                             "call the dispatcher")
        return next(iter(dispatcher.overloads.values())).entry_point


_PROCESS_LOCK = threading.RLock()
_lock_depth = 0


@contextmanager
def compile_lock():
    """One process at a time loads this install's kernels (compiling them into numba's cache on
    a first run): held around every :meth:`KernelSet.load` (and the loop's kernels', which the
    application hands it).

    Two processes compiling the same kernels at once, each writing numba's cache (two tests'
    processes, two commands started together on a fresh install), can leave cache files that do
    not belong together, and a later run that loads them crashes (numba issues #4807, #10128:
    a segmentation fault in a test's child process, measured here, until the cache was
    deleted). With the lock the second process waits, then loads what the first wrote; a
    process that has to wait says so on stderr. The lock is an advisory ``flock`` on a file in
    the temporary directory, one per install and ``NUMBA_CACHE_DIR``; released when the load
    ends (or its process does). Reentrant within a process; where ``fcntl`` is missing
    (Windows) or the file cannot be opened, no lock (as before)."""
    global _lock_depth
    with _PROCESS_LOCK:
        fd = -1
        if _lock_depth == 0:
            fd = _take_file_lock()
        _lock_depth += 1
        try:
            yield
        finally:
            _lock_depth -= 1
            if fd >= 0:
                os.close(fd)          # (closing the file releases its flock)


def _take_file_lock() -> int:
    """The locked file's descriptor for :func:`compile_lock`, or -1 (no lock to be had)."""
    try:
        import fcntl
    except ImportError:
        return -1
    key = f"{Path(__file__).resolve().parents[1]}|{os.environ.get('NUMBA_CACHE_DIR', '')}"
    path = os.path.join(tempfile.gettempdir(),
                        f"ballbeam-numba-{hashlib.sha1(key.encode()).hexdigest()[:16]}.lock")
    try:
        fd = os.open(path, os.O_CREAT | os.O_RDWR, 0o666)
    except OSError:
        return -1
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            print("waiting for another process loading ballbeam's compiled kernels ...", file=sys.stderr,
                  flush=True)
            fcntl.flock(fd, fcntl.LOCK_EX)
    except OSError:
        os.close(fd)
        return -1
    return fd


#: kernel modules this run will also need (module -> label), told by the application before
#: the first kernel set loads (:func:`expect`)
_EXPECTED: dict[str, str] = {}


def expect(*kernel_sets) -> None:
    """Tell the loaders that this run will need these kernel sets (:class:`KernelSet` or any
    object with its ``module`` and ``label``, e.g. ``control_loop.compiled.LoopKernels``): when a
    first load finds numba's cache empty, the kernels of every expected set whose cache is empty
    too join its pool, so that the cores share all of them at once (the renderer's one long
    kernel beside the vision's and the loop's) instead of each set compiling on its own when
    first used, the spare core idle during the renderer's. Nothing is imported or compiled
    here."""
    for ks in kernel_sets:
        _EXPECTED.setdefault(ks.module, ks.label)


def missing_expected(module: str) -> list:
    """(module, jobs) of the expected modules other than ``module`` whose cache is missing, in
    the order they were expected (a module that fails to import is left to its own loader)."""
    out = []
    for m in _EXPECTED:
        if m == module:
            continue
        try:
            mj = _jobs(importlib.import_module(m))
        except Exception:
            continue
        if mj and cache_missing(mj):
            out.append((m, mj))
    return out


def _spare_cores() -> int:
    """Helper processes a parallel compile starts: the spare cores, at most 3 (0 with
    ``BALLBEAM_SERIAL_COMPILE`` set)."""
    if os.environ.get("BALLBEAM_SERIAL_COMPILE"):
        return 0
    return max(0, min(3, (os.cpu_count() or 1) - 1))


def _jobs(mod: ModuleType) -> list:
    """(dispatcher, signature) of every listed kernel, in the module's order."""
    return [(d, sig) for d, sigs in mod.SIGNATURES for sig in sigs]


def _claim(claim_dir: str, k: int) -> bool:
    """Take job ``k`` (True) unless another process has (an exclusive file create: atomic)."""
    try:
        os.close(os.open(os.path.join(claim_dir, str(k)), os.O_CREAT | os.O_EXCL | os.O_WRONLY))
        return True
    except FileExistsError:
        return False


def cache_missing(jobs: list) -> bool:
    """True when numba's cache holds no index file for some listed kernel (a first run, told
    before anything compiles). A look at numba's cache files through its internals: on any
    doubt False, and the first compilation tells instead."""
    try:
        return any(not os.path.exists(d._cache._cache_file._index_path) for d, _ in jobs)
    except Exception:            # (another numba, or no cache for this dispatcher)
        return False


def compile_in_parallel(module: str, jobs: list, helpers: int | None = None, done: int = 1,
                        extra: list | None = None) -> int:
    """Compile a kernel module's jobs here and in helper processes at once, into numba's cache.

    The first run of an install compiles every kernel (LLVM's optimiser, one core, 10-20 s per
    kernel set here); the kernels are independent, so helpers (``python -m
    calibration.compiled DIR MODULE FILE COUNT ...``, one per spare core, at most 3) and this
    process take the small shared helpers first and then the longest kernel not yet taken
    (:func:`_schedule`, from the modules' ``COMPILE_SECONDS`` hints), each job claimed once
    (a file created exclusively in a scratch directory). A helper writes its kernels to numba's
    cache, where this process's :meth:`KernelSet.load` then loads them; a helper that fails only
    costs the time: whatever it did not compile is compiled here afterwards. The kernels and
    their results are those of a serial compile (the same cache entries).

    Parameters
    ----------
    module : str
        The kernel module (``SIGNATURES``), importable by a fresh interpreter.
    jobs : list of (dispatcher, signature)
        Its jobs (:func:`_jobs`).
    helpers : int, optional
        Number of helper processes (default: the spare cores, at most 3; 0: none).
    done : int
        How many of the first jobs this process has compiled already.
    extra : list of (module, jobs), optional
        Other kernel modules' jobs compiled in the same pool; default: :func:`missing_expected`
        on a cold cache (``done`` 0), none otherwise.

    Returns
    -------
    int
        The helpers started.
    """
    if extra is None:
        extra = missing_expected(module) if done == 0 else []
    groups = [(module, list(jobs))] + [(m, list(mj)) for m, mj in extra]
    every = [j for _, g in groups for j in g]
    n = _spare_cores() if helpers is None else int(helpers)
    if n <= 0 or len(every) - done < 2:
        return 0      # (the other modules compile when they load, as without extra)
    claim_dir = tempfile.mkdtemp(prefix="ballbeam-compile-")
    try:
        for k in range(done):
            _claim(claim_dir, k)
        # the helpers import what this process imports: its sys.path ('' is the current
        # directory), started in the scratch directory (a checkout in the current directory
        # must not shadow an installed package), and told each module's file and job count: a
        # helper that finds another file, or cannot import the module, skips its jobs (numba's
        # cache is kept per source file)
        paths = [p if p else os.getcwd() for p in sys.path]
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(paths))
        argv = [claim_dir]
        for m, g in groups:
            argv += [m, os.path.abspath(g[0][0].py_func.__code__.co_filename) if g else "", str(len(g))]
        procs = []
        for _ in range(n):
            try:
                procs.append(subprocess.Popen([sys.executable, "-m", "calibration.compiled"] + argv,
                                              stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                              stderr=subprocess.DEVNULL, env=env, cwd=claim_dir))
            except OSError:
                break
        for unit in _schedule([(sys.modules.get(m), g) for m, g in groups]):
            if unit[0] < done or _claim(claim_dir, unit[0]):     # (claimed above: this one's)
                for k in unit:
                    if k >= done:
                        every[k][0].compile(every[k][1])
        for p in procs:
            p.wait()
        return len(procs)
    finally:
        shutil.rmtree(claim_dir, ignore_errors=True)


def _helper(claim_dir: str, groups: list[tuple[str, str, int]]) -> None:
    """A helper of :func:`compile_in_parallel`: of the jobs of every (module, source file, job
    count), the unclaimed units in :func:`_schedule`'s order; a module that
    does not import, or whose first kernel is not from that file, has its jobs skipped (its
    indices kept)."""
    every: list = []
    mods: list = []
    for module, source, count in groups:
        try:
            mod = importlib.import_module(module)
            jobs = _jobs(mod)
        except Exception:
            mod, jobs = None, []
        if len(jobs) != count or (jobs and source and os.path.abspath(jobs[0][0].py_func.__code__.co_filename)
                                  != source):
            mod, jobs = None, [None] * count
        mods.append((mod, jobs))
        every += jobs
    for unit in _schedule(mods):
        if every[unit[0]] is not None and _claim(claim_dir, unit[0]):
            for k in unit:
                every[k][0].compile(every[k][1])


#: a listed kernel whose compile-time hint is below this (s) is taken first, in the list's order:
#: the small helpers the long kernels call (a long kernel compiled before them compiles its own
#: variants of them, a third longer), each well under a second. (Compiled once each: a helper
#: compiled by two processes at once has its cache index written twice, one entry lost, and the
#: loader compiles it again.)
_CHEAP_S = 0.3
#: the hint of a kernel its module does not give one for, s
_DEFAULT_COST_S = 1.0


def _schedule(groups: list) -> list[list[int]]:
    """The pool's jobs (indices over the groups' jobs in turn) in the order every process of the
    pool takes them (the next unclaimed one): the cheap ones first, in the list's order, then the
    others longest first (the longest-first rule: within a long kernel of the best split). Jobs
    whose kernels share numba's cache index (closures made by one factory, e.g. the two ray
    samplers) are one unit, compiled by one process: two processes writing the same index at once
    lose one entry, and the loader then compiles it again.

    ``groups``: (module or None, jobs) each; a module's ``COMPILE_SECONDS`` (kernel name ->
    seconds, measured once: only their order matters) gives the hints. Every process computes the
    same units from the same modules."""
    cost, key = [], []
    for mod, jobs in groups:
        hints = getattr(mod, "COMPILE_SECONDS", {}) if mod is not None else {}
        for j in jobs:
            if j is None:
                cost.append(0.0)
                key.append(None)
                continue
            code = j[0].py_func.__code__
            cost.append(float(hints.get(j[0].__name__, _DEFAULT_COST_S)))
            key.append((code.co_filename, code.co_firstlineno, j[0].py_func.__qualname__))
    units: dict = {}
    for k, kk in enumerate(key):
        units.setdefault(kk if kk is not None else ("none", k), []).append(k)
    unit_list = list(units.values())
    c = [sum(cost[k] for k in u) for u in unit_list]
    cheap = [u for u, cu in zip(unit_list, c) if cu < _CHEAP_S]
    rest = sorted((q for q in range(len(unit_list)) if c[q] >= _CHEAP_S), key=lambda q: (-c[q], unit_list[q][0]))
    return cheap + [unit_list[q] for q in rest]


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


if __name__ == "__main__":      # a helper of compile_in_parallel: DIR (MODULE FILE COUNT)...
    _a = sys.argv[2:]
    _helper(sys.argv[1], [(_a[i], _a[i + 1], int(_a[i + 2])) for i in range(0, len(_a) - 2, 3)])
