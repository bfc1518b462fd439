"""Start-up of ``ballbeam track`` (numba's cache warm) and the first run's compile time of the
vision's and the loop's kernels (cache empty).

Run: ``python benchmarks/bench_startup.py [--runs 5] [--cold]``

* start-up: ``python -m ballbeam track FOLDER --rig rig.yaml -o out.csv`` on a folder with one
  frame of ``sample_frames/``, in a fresh process each run; the time from just before the
  process is started to the moment the sensor returns the first frame's measurement (the child
  reports the wall clock then: a line from a hook on ``BallSensor.measure``), so it includes
  the interpreter, the imports, opening the source, building the sensor (numba imported, the
  kernels loaded from its cache) and the frame itself; a first run warms the cache and is not
  counted. Baseline in the same run: the same with ``SensorParams(kernels="numpy")``
  (no numba at all, the reference's path) by the same hook.
* ``--cold``: the kernels compiled from an empty cache (``NUMBA_CACHE_DIR`` set to a fresh
  directory) in a fresh process, twice: the vision's set (tracking and full-frame search) with
  the loop's (plant, filter, controller law), and the demo's three (those and the renderer's),
  each told to the loaders first (``calibration.compiled.expect``, as the camera in the loop
  does) so that the first load compiles them all in one pool; wall and CPU time (this
  process's: the kernels are shared with helper processes on the spare cores,
  ``calibration.compiled.compile_in_parallel``, whose CPU is not counted;
  ``BALLBEAM_SERIAL_COMPILE=1`` compiles one after the other, each set at its own load).
* ``--per-kernel``: every listed kernel compiled alone, one after the other, from an empty cache
  (the kernel modules' ``COMPILE_SECONDS`` hints, which order the first run's pool).
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

_CHILD = r"""
import sys, time
import vision.sensor as vs
kind = sys.argv[1]
orig_init, orig_measure = vs.BallSensor.__init__, vs.BallSensor.measure
def init(self, rig, params=vs.SensorParams()):
    from dataclasses import replace
    orig_init(self, rig, replace(params, kernels=kind))
def measure(self, *a, **k):
    r = orig_measure(self, *a, **k)
    if not getattr(vs, "_reported", False):
        vs._reported = True
        print("FIRST_FRAME", repr(time.time()), file=sys.stderr, flush=True)
    return r
vs.BallSensor.__init__, vs.BallSensor.measure = init, measure
from ballbeam.cli import main
sys.exit(main(sys.argv[2:]))
"""

_COLD = r"""
import sys, time
c0, t0 = time.process_time(), time.perf_counter()
import ballbeam     # (as the CLI: the loop's kernels compiled with helpers too)
from calibration.compiled import expect
from control_loop.compiled import PLANT_KERNELS
from vision.kernels import TRACK_KERNELS
sets = [TRACK_KERNELS, PLANT_KERNELS]
if sys.argv[1] == "demo":       # the camera in the loop (ballbeam.camera_loop) needs the renderer's too
    from vision.synthetic.render import KERNELS
    sets.append(KERNELS)
expect(*sets)                   # as the run that needs them tells the loaders
out = []
for ks in sets:
    ks.load()
    c1, t1 = time.process_time(), time.perf_counter()
    out += [t1 - t0, c1 - c0]
    c0, t0 = c1, t1
print("COLD", *out)
"""


_PER_KERNEL = r"""
import importlib, json, time
import ballbeam
from calibration.compiled import _jobs
out = []
for m in ("vision.track_kernels", "control_loop.plant_kernels", "vision.synthetic.render_kernels"):
    for d, sig in _jobs(importlib.import_module(m)):
        t0 = time.perf_counter()
        d.compile(sig)
        out.append((m, d.__name__, time.perf_counter() - t0))
print("PER", json.dumps(out))
"""


def _first_frame_s(kind: str, folder: Path, out: Path, env: dict) -> float:
    args = ["track", str(folder), "--rig", str(ROOT / "sample_frames" / "rig.yaml"), "-o", str(out), "--force"]
    t0 = time.time()
    res = subprocess.run([sys.executable, "-c", _CHILD, kind] + args, cwd=ROOT, env=env, capture_output=True,
                         text=True, timeout=300)
    line = [ln for ln in res.stderr.splitlines() if ln.startswith("FIRST_FRAME")]
    if res.returncode != 0 or not line:
        raise RuntimeError(f"ballbeam track failed: {res.stderr[-2000:]}")
    return float(line[0].split()[1]) - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--cold", action="store_true", help="also compile every kernel from an empty cache")
    ap.add_argument("--per-kernel", action="store_true",
                    help="also each listed kernel's compile time, one after the other from an empty cache (what "
                         "the kernel modules' COMPILE_SECONDS hints were measured with)")
    a = ap.parse_args(argv)
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    load0 = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "frames"
        folder.mkdir()
        shutil.copy(ROOT / "sample_frames" / "frame_000000.png", folder)
        out = Path(tmp) / "track.csv"
        rows = []
        for kind in ("compiled", "numpy"):
            _first_frame_s(kind, folder, out, env)           # (warms numba's cache and the OS's)
            ts = [_first_frame_s(kind, folder, out, env) for _ in range(a.runs)]
            rows.append((kind, ts))
        print(f"ballbeam track, one recorded frame, {a.runs} runs (cache warm), load average {load0:.1f} -> "
              f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
        print(f"{'kernels':<10} {'median s':>9} {'min s':>7} {'max s':>7}   (process start -> first frame measured)")
        for kind, ts in rows:
            print(f"{kind:<10} {statistics.median(ts):9.2f} {min(ts):7.2f} {max(ts):7.2f}")
        med = statistics.median(rows[0][1])
        print(f"goal: <= 1 s to the first frame with the compiled kernels: {'met' if med <= 1.0 else 'NOT met'}")
        if a.cold:
            for mode in ("track+loop", "demo"):
                cenv = dict(env, NUMBA_CACHE_DIR=str(Path(tmp) / f"numba-cache-{mode}"))
                res = subprocess.run([sys.executable, "-c", _COLD, mode], cwd=ROOT, env=cenv, capture_output=True,
                                     text=True, timeout=900)
                line = [ln for ln in res.stdout.splitlines() if ln.startswith("COLD")]
                if res.returncode != 0 or not line:
                    raise RuntimeError(res.stderr[-2000:])
                v = [float(x) for x in line[0].split()[1:]]
                wall, cpu = sum(v[0::2]), sum(v[1::2])
                names = ["the vision's", "the loop's", "the renderer's"]
                parts = ", ".join(f"{n} load {w:.1f} s" for n, w in zip(names, v[0::2]))
                what = "the vision's and the loop's kernels" if mode == "track+loop" else \
                    "the demo's (the vision's, the loop's and the renderer's)"
                goal = f"; goal <= 15 s: {'met' if wall <= 15 else 'NOT met'}" if mode == "track+loop" else ""
                print(f"first run (empty cache), load average {os.getloadavg()[0]:.1f}, {what} in one pool: "
                      f"{wall:.1f} s ({cpu:.1f} s CPU here; {parts}){goal}")
                print("  stderr of that run: " + " | ".join(ln for ln in res.stderr.splitlines() if ln.strip()))
        if a.per_kernel:
            cenv = dict(env, NUMBA_CACHE_DIR=str(Path(tmp) / "numba-cache-serial"), BALLBEAM_SERIAL_COMPILE="1")
            res = subprocess.run([sys.executable, "-c", _PER_KERNEL], cwd=ROOT, env=cenv, capture_output=True,
                                 text=True, timeout=900)
            line = [ln for ln in res.stdout.splitlines() if ln.startswith("PER ")]
            if res.returncode != 0 or not line:
                raise RuntimeError(res.stderr[-2000:])
            per = json.loads(line[0][4:])
            print("each kernel compiled alone, one after the other, from an empty cache (s):")
            for m in dict.fromkeys(m for m, _, _ in per):
                ks = [(k, t) for mm, k, t in per if mm == m]
                print(f"  {m} ({sum(t for _, t in ks):.1f} s): " + ", ".join(f"{k} {t:.2f}" for k, t in ks))
    return 0


if __name__ == "__main__":
    sys.exit(main())
