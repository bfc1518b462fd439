"""The first run's parallel compile (calibration.compiled.compile_in_parallel): helper processes
share a cold cache's kernels, and what they compile is what a later run loads from the cache."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

_KERNELS = '''
from numba import njit, types as nt
{defs}
SIGNATURES = [{sigs}]
'''

_RUN = textwrap.dedent('''
    import json, sys
    from calibration.compiled import KernelSet
    ks = KernelSet("kmod", "test kernels")
    mod = ks.load()
    print(json.dumps({"compile_s": ks.compile_time_s,
                      "values": [getattr(mod, f"k{i}")(2.0) for i in range(6)]}))
''')


def _write_module(tmp: Path) -> None:
    defs = "\n".join(f"@njit(cache=True)\ndef k{i}(x):\n    s = 0.0\n    for j in range({i + 1}):\n"
                     f"        s += x ** j\n    return s\n" for i in range(6))
    sigs = ", ".join(f"(k{i}, [nt.float64(nt.float64)])" for i in range(6))
    (tmp / "kmod.py").write_text(_KERNELS.format(defs=defs, sigs=sigs))


def _run(tmp: Path, **env) -> tuple[dict, str]:
    e = dict(os.environ, NUMBA_CACHE_DIR=str(tmp / "cache"),
             PYTHONPATH=os.pathsep.join([str(tmp), str(ROOT)]), **env)
    p = subprocess.run([sys.executable, "-c", _RUN], env=e, capture_output=True, text=True, timeout=300,
                       cwd=tmp)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout.strip().splitlines()[-1]), p.stderr


def test_helpers_fill_the_cache_a_later_run_loads(tmp_path):
    """A cold load with helpers compiles all six kernels (right values, the one-line message);
    the next run compiles nothing: every kernel, the helpers' too, is in numba's cache."""
    _write_module(tmp_path)
    first, err = _run(tmp_path)
    assert first["values"] == [sum(2.0 ** j for j in range(i + 1)) for i in range(6)]
    assert first["compile_s"] > 0 and "compiling test kernels (first run only)" in err
    again, err2 = _run(tmp_path)
    assert again["compile_s"] == 0.0 and "compiling" not in err2
    assert again["values"] == first["values"]


def test_helpers_that_fail_cost_only_time(tmp_path, monkeypatch):
    """Helpers that cannot import the module (here: told another name) compile nothing; this
    process compiles every job itself and the kernels work."""
    import importlib

    from calibration.compiled import _jobs, compile_in_parallel

    _write_module(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "cache"))
    mod = importlib.import_module("kmod")
    jobs = _jobs(mod)
    jobs[0][0].compile(jobs[0][1])
    assert compile_in_parallel("no_such_kernel_module", jobs, helpers=1) == 1
    assert all(d.signatures for d, _ in jobs)
    assert [getattr(mod, f"k{i}")(2.0) for i in range(6)] == [sum(2.0 ** j for j in range(i + 1)) for i in range(6)]


def test_helpers_import_the_main_process_s_module_not_a_checkout_in_the_cwd(tmp_path):
    """Run from a directory holding another copy of the kernel module (a checkout beside an
    installed package): the helpers must compile the module this process imported (numba's
    cache is kept per source file), never the copy in the current directory."""
    inst, cwd = tmp_path / "installed", tmp_path / "checkout"
    inst.mkdir()
    cwd.mkdir()
    _write_module(inst)
    (inst / "run.py").write_text(_RUN)
    marker = cwd / "imported"
    (cwd / "kmod.py").write_text(f"open({str(marker)!r}, 'w').close()\nraise SystemExit(3)\n")
    e = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"), PYTHONPATH=str(ROOT))
    p = subprocess.run([sys.executable, str(inst / "run.py")], env=e, capture_output=True, text=True,
                       timeout=300, cwd=cwd)
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout.strip().splitlines()[-1])["values"][5] == sum(2.0 ** j for j in range(6))
    assert not marker.exists()


def test_the_vision_kernels_compile_cold_with_only_their_listed_variants(tmp_path):
    """From an empty cache, one after the other: every kernel compiles, and each listed kernel
    ends with exactly its listed signatures (a caller that passes other types, e.g. a float64
    array where float32 is listed, compiles a second variant: a slower first run; and before the
    loaders refused new signatures only once all were in, a crash on a cold cache, as
    ``ballbeam demo`` did in a fresh install run from a checkout)."""
    code = textwrap.dedent('''
        import json
        from numba.core import types as nt
        from vision.kernels import TRACK_KERNELS
        mod = TRACK_KERNELS.load()
        # (numba also records a literal-argument alias of a signature: not a compiled variant)
        plain = lambda d: [s for s in d.signatures if not any(isinstance(a, nt.Literal) for a in s)]
        print(json.dumps([[d.__name__, len(plain(d)), len(s)] for d, s in mod.SIGNATURES]))
    ''')
    e = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"), BALLBEAM_SERIAL_COMPILE="1",
             PYTHONPATH=str(ROOT))
    p = subprocess.run([sys.executable, "-c", code], env=e, capture_output=True, text=True, timeout=600,
                       cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    counts = json.loads(p.stdout.strip().splitlines()[-1])
    assert [c for c in counts if c[1] != c[2]] == []


def test_a_first_run_is_told_before_anything_compiles(tmp_path, monkeypatch):
    """cache_missing: True for kernels numba's cache has never seen, False once compiled (so a
    first run starts its helpers at once instead of after the first kernel)."""
    import importlib

    from calibration.compiled import _jobs, cache_missing

    _write_module(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "kmod", raising=False)      # (another test's copy)
    mod = importlib.import_module("kmod")
    jobs = _jobs(mod)
    assert cache_missing(jobs)
    for d, sig in jobs:
        d.compile(sig)
    assert not cache_missing(jobs)


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="one core: no pool, each set compiles when it loads")
def test_expected_kernel_sets_compile_in_the_first_loads_pool(tmp_path):
    """``expect(a, b)`` then a cold ``a.load()``: b's kernels compile in the same pool (the
    message names both), so b's own load later compiles nothing and its kernels work; a run
    that expects nothing else compiles only its own."""
    (tmp_path / "mods").mkdir()
    _write_module(tmp_path / "mods")
    src = (tmp_path / "mods" / "kmod.py").read_text()
    (tmp_path / "mods" / "kmod2.py").write_text(src.replace("s += x ** j", "s += 2 * x ** j"))
    code = textwrap.dedent('''
        import json
        from calibration.compiled import KernelSet, expect
        a, b = KernelSet("kmod", "set a"), KernelSet("kmod2", "set b")
        expect(a, b)
        a.load()
        mb = b.load()
        print(json.dumps({"a_s": a.compile_time_s, "b_s": b.compile_time_s, "b": mb.k2(2.0)}))
    ''')
    e = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"),
             PYTHONPATH=os.pathsep.join([str(tmp_path / "mods"), str(ROOT)]))
    p = subprocess.run([sys.executable, "-c", code], env=e, capture_output=True, text=True, timeout=300,
                       cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout.strip().splitlines()[-1])
    assert out["a_s"] > 0 and out["b_s"] == 0.0
    assert out["b"] == 2 * (1 + 2.0 + 4.0)
    assert "compiling set a, set b (first run only)" in p.stderr


def test_a_second_process_waits_for_the_one_loading_the_kernels(tmp_path, monkeypatch):
    """Two processes loading kernels into one cache at once (numba's cache is not safe for that:
    its issues #4807, #10128) take turns: with this process holding the install's compile lock,
    a cold load in another process says it waits and does not finish; released, it compiles and
    loads. The lock is reentrant here."""
    import time

    import calibration.compiled as compiled
    _write_module(tmp_path)
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "cache"))      # (the lock's key has it)
    install = str(Path(compiled.__file__).resolve().parents[1])         # (the same install's lock)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tmp_path), install]))
    with compiled.compile_lock(), compiled.compile_lock():
        p = subprocess.Popen([sys.executable, "-c", _RUN], env=env, cwd=tmp_path, text=True,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        time.sleep(3.0)                 # (numba's import in the child: ~0.5-1 s here)
        assert p.poll() is None
    out, err = p.communicate(timeout=300)
    assert p.returncode == 0, err
    assert "waiting for another process loading ballbeam's compiled kernels" in err
    assert "compiling test kernels (first run only)" in err
    assert json.loads(out.strip().splitlines()[-1])["values"][1] == 3.0
