"""The compiled renderer against its numpy reference, the fresh noise, the kernel loader."""
from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from vision.synthetic.noise import (
    NoiseBank,
    Z_SCALE,
    fresh_normals_q,
    normal_table,
    quantise,
    to_fixed,
)
from vision.synthetic.render import (
    ImageFaults,
    Photometry,
    Renderer,
    SceneParams,
    SceneState,
    default_rig,
)

ROOT = Path(__file__).resolve().parents[2]

CONFIGS = {
    "default": (Photometry(), SceneParams(), "fresh"),
    "bank": (Photometry(), SceneParams(), "bank"),
    "ideal": (Photometry.ideal(), SceneParams(), "fresh"),
    # ramp width 3, long exposure: up to 24 ball and 12 beam sub-instants
    "blur": (replace(Photometry(), psf_sigma_px=0.8, exposure_s=0.02), SceneParams(), "fresh"),
    "noisy": (replace(Photometry(), gain=2.5, electrons_at_unit=2000.0, read_noise_e=20.0), SceneParams(), "fresh"),
    "bare": (Photometry(), SceneParams(flat_background=0.1, draw_beam=False, draw_stand=False), "fresh"),
}
FAULTS = [None, ImageFaults(occlusion=0.4, occluder_from="right"),
          ImageFaults(distractor=(200.0, 150.0, 8.0, 1.0)), ImageFaults(no_ball=True),
          ImageFaults(lamp_level=0.3, flicker_depth=0.5), ImageFaults(frame="corrupt")]


@pytest.mark.parametrize("name", list(CONFIGS))
def test_compiled_frames_match_the_numpy_reference(name):
    """Same seed, same states: the compiled frames equal the reference's, and the truth too.

    Both paths compute the same float32/float64 operations in the same order and draw the same
    normals (a pixel's normal depends only on the frame's key and the pixel), so the frames
    come out identical (measured: 0 differing pixels in 72 frames over these configurations).
    Allowed: 1 DN in at most 1e-5 of the pixels, where a last-bit difference of a libm function
    (pow, cos: numba calls the C library, numpy its own SIMD versions, both within an ulp or
    two) moves a radiance across a tone-table or rounding boundary; a real bug moves far more.
    """
    ph, sc, ns = CONFIGS[name]
    rig = default_rig()
    a = Renderer(rig, ph, rng=np.random.default_rng(5), scene=sc, noise_source=ns, silhouette_truth=True)
    b = Renderer(rig, ph, rng=np.random.default_rng(5), scene=sc, noise_source=ns, kernels="numpy",
                 silhouette_truth=True)
    rng = np.random.default_rng(1)
    differing, total = 0, 0
    for k in range(12):
        st = SceneState(0.05 * k, float(rng.uniform(-0.05, 1.03)), float(rng.uniform(-0.3, 0.3)),
                        float(rng.normal(0, 0.8)), float(rng.normal(0, 1.5)))
        fl = FAULTS[k % len(FAULTS)]
        ia, ta = a.render(st, fl)
        ib, tb = b.render(st, fl)
        assert repr(ta) == repr(tb)                      # repr: NaN fields compare equal
        d = np.abs(ia.astype(int) - ib)
        assert d.max() <= 1
        differing += np.count_nonzero(d)
        total += d.size
    assert differing <= 1e-5 * total


@pytest.mark.parametrize("name", ["default", "bank", "blur", "bare"])
def test_the_frame_is_the_same_on_any_number_of_threads(name):
    """The raster pass in bands of rows on numba's threads (``threads``) draws exactly the
    frame the calling thread alone draws: each row depends on its own inputs only (its
    pixels' normals are their own hashes), so any difference is a bug (shared scratch, a row
    skipped or drawn twice). Three threads: more than this machine's cores, rows split
    unevenly (480 = 3 x 160, with the beam's and the ball's rows among them); faults too (the
    rectangle's radiance comes back to draw them)."""
    ph, sc, ns = CONFIGS[name]
    rig = default_rig()
    r = {n: Renderer(rig, ph, rng=np.random.default_rng(7), scene=sc, noise_source=ns, threads=n)
         for n in (1, 2, 3)}
    assert [r[n]._bands for n in (1, 2, 3)] == [1, 2, 3]
    rng = np.random.default_rng(2)
    for k in range(8):
        st = SceneState(0.05 * k, float(rng.uniform(-0.05, 1.03)), float(rng.uniform(-0.3, 0.3)),
                        float(rng.normal(0, 0.8)), float(rng.normal(0, 1.5)))
        fl = FAULTS[k % len(FAULTS)]
        frames = [r[n].render(st, fl)[0] for n in (1, 2, 3)]
        assert np.array_equal(frames[0], frames[1]) and np.array_equal(frames[0], frames[2]), (name, k)


@pytest.mark.parametrize("name", ["default", "blur"])
def test_rows_guessed_wrong_are_drawn_again(name):
    """On several threads the rows that show neither beam nor ball are drawn while one thread
    works out the beam and the ball (``render_kernels._bands``), from a guess made before
    (``_static_guess``); a row guessed wrong is drawn again. Told to guess every row static
    (a pad < 0), the frame must still be the one the calling thread alone draws, faults
    included (at the loop's angles the default guess is right; the test above sees it wrong
    only at its larger random angles)."""
    from vision.synthetic.render import KERNELS

    ph, sc, ns = CONFIGS[name]
    rig = default_rig()
    one = Renderer(rig, ph, rng=np.random.default_rng(7), scene=sc, noise_source=ns, threads=1)
    two = Renderer(rig, ph, rng=np.random.default_rng(7), scene=sc, noise_source=ns, threads=2)
    k = KERNELS.load()
    two._k_geo[k.G_GUESS_PAD] = -1.0
    rng = np.random.default_rng(3)
    for j in range(6):
        st = SceneState(0.05 * j, float(rng.uniform(0.0, 1.0)), float(rng.uniform(-0.3, 0.3)),
                        float(rng.normal(0, 0.2)), float(rng.normal(0, 1.5)))
        fl = FAULTS[j % len(FAULTS)]
        assert np.array_equal(one.render(st, fl)[0], two.render(st, fl)[0]), (name, j)


def test_default_threads_only_on_a_fast_threading_layer():
    """On numba's workqueue layer (where neither OpenMP nor TBB is installed) a frame's bands
    would cost more than they save (0.81 against 0.40 ms a frame on this machine): the default
    is the calling thread there; an explicit count is honoured. In a fresh process, since numba
    chooses its layer once."""
    code = ("from vision.synthetic.render import Renderer, default_rig; "
            "print(Renderer(default_rig())._bands, Renderer(default_rig(), threads=2)._bands)")
    env = dict(os.environ, NUMBA_THREADING_LAYER="workqueue", NUMBA_NUM_THREADS="2",
               PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=ROOT,
                         timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.split() == ["1", "2"]


_FORK_CHILD = """
import multiprocessing as mp, sys
import numpy as np
from vision.synthetic.render import Renderer, SceneState, default_rig
ST = SceneState(0.0, 0.31, 0.04, 0.2, 0.1)
def child(_):
    r = Renderer(default_rig(), rng=np.random.default_rng(1))
    img = r.render(ST)[0]
    return r._bands, img.tobytes(), PARENT.render(ST)[0].shape
if __name__ == "__main__":
    PARENT = Renderer(default_rig(), rng=np.random.default_rng(1), threads=2)
    ref = PARENT.render(ST)[0]                      # numba's pool started in this process
    with mp.get_context("fork").Pool(1) as pool:
        bands, img, shape = pool.map(child, [0])[0]
    print(bands, img == ref.tobytes(), shape == ref.shape)
"""


def test_a_child_forked_after_the_pool_started_draws_in_one_band(tmp_path):
    """GNU OpenMP terminates a forked child at its first parallel region once the parent has
    used it ("fork() called from a process already using GNU OpenMP"): a renderer in such a
    child, made there or inherited, draws its frames in one band, and the same frames."""
    script = tmp_path / "fork_child.py"
    script.write_text(_FORK_CHILD)
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, env=env, cwd=tmp_path,
                         timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.split()[-3:] == ["1", "True", "True"], out.stdout + out.stderr[-2000:]


def test_photometry_change_keeps_the_paths_together():
    """with_photometry repacks the kernels' constants (tone table, ramp width, shading)."""
    rig = default_rig()
    a = Renderer(rig, rng=np.random.default_rng(3))
    b = Renderer(rig, rng=np.random.default_rng(3), kernels="numpy")
    p = replace(Photometry(), psf_sigma_px=0.0, ball_shading=0.0, highlight=False, gain=0.6)
    a2, b2 = a.with_photometry(p), b.with_photometry(p)
    st = SceneState(0.0, 0.7, -0.05, 0.4, 0.3)
    ia, _ = a2.render(st)
    ib, _ = b2.render(st)
    assert np.array_equal(ia, ib)


def test_fresh_normals_are_standard_normal():
    """The table: equiprobable quantiles, mean 0 exactly, unit variance, tails to 4.33 sigma."""
    t = normal_table().astype(np.float64) / Z_SCALE
    assert t.sum() == 0.0                                # symmetric quantiles
    assert np.mean(t * t) == pytest.approx(1.0, abs=2e-6)   # rescaled, then rounded to 1/1024
    assert np.max(np.abs(t)) == pytest.approx(4.33, abs=0.01)
    kurt = np.mean(t ** 4)
    assert kurt == pytest.approx(3.0, abs=0.01)          # 3 - 0.002: the truncated tails
    # the draws of a frame: 307 200 normals, mean and std known to 0.2 % / 0.13 %, lag-1 and
    # lag-W correlation known to +-0.006 (3 sigma)
    z = fresh_normals_q(0x1234_5678_9ABC_DEF0, np.arange(480 * 640)).astype(np.float64) / Z_SCALE
    assert abs(z.mean()) < 0.006 and z.std() == pytest.approx(1.0, abs=0.005)
    img = z.reshape(480, 640)
    assert abs(np.corrcoef(img[:, 1:].ravel(), img[:, :-1].ravel())[0, 1]) < 0.006
    assert abs(np.corrcoef(img[1:].ravel(), img[:-1].ravel())[0, 1]) < 0.006
    # another key: uncorrelated with the first (same pixels)
    z2 = fresh_normals_q(0x1234_5678_9ABC_DEF1, np.arange(480 * 640)).astype(np.float64) / Z_SCALE
    assert abs(np.corrcoef(z, z2)[0, 1]) < 0.006


def test_quantise_rounds_half_up_and_saturates():
    lv = to_fixed(np.array([0.0, 10.49, 10.5, 254.6, 255.0]))
    sg = to_fixed(np.array([1.0, 0.0, 0.0, 2.0, 2.0]))
    out = quantise(lv, sg, np.array([-Z_SCALE, 0, 0, Z_SCALE, Z_SCALE]))
    assert out.tolist() == [0, 10, 11, 255, 255]


def test_bank_noise_is_a_translate():
    """What the bank option costs: two frames' fields are shifted copies (sign aside)."""
    bank = NoiseBank(48, 64, np.random.default_rng(0), pad=1000)
    (oa, sa), (ob, sb) = (17, 1), (503, -1)
    p = np.arange(48 * 64 - 600)
    za, zb = bank.normals_q(oa, sa, p + (ob - oa)), bank.normals_q(ob, sb, p)
    assert np.array_equal(za, -zb)


def test_numba_generator_reproduces_numpy_stream():
    """numba's Generator support draws numpy's exact stream (checked because the renderer does
    not use it: ~1 ms a VGA frame compiled, see vision.synthetic.noise)."""
    import numba

    @numba.njit
    def draws(rng, n):
        out = np.empty(n)
        for i in range(n):
            out[i] = rng.standard_normal()
        return out

    assert np.array_equal(draws(np.random.default_rng(9), 1000), np.random.default_rng(9).standard_normal(1000))


def test_bad_options_are_refused():
    with pytest.raises(ValueError, match="kernels"):
        Renderer(default_rig(), kernels="fortran")
    with pytest.raises(ValueError, match="noise_source"):
        Renderer(default_rig(), noise_source="pink")
    for bad in (0, -1, 1.5, True, "2"):
        with pytest.raises(ValueError, match="threads"):
            Renderer(default_rig(), threads=bad)


def test_loaded_kernels_refuse_other_types():
    """After loading, a call with other argument types raises instead of compiling mid-run."""
    from vision.synthetic.render import KERNELS

    k = KERNELS.load()
    assert KERNELS.loaded and KERNELS.load() is k
    with pytest.raises(TypeError):
        k.frame(*([np.zeros(1)] * 38))


def _run(code: str, env: dict) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True,
                          timeout=120)


def test_import_is_free_of_numba():
    """Importing the renderer, or building a numpy-reference one, does not import numba."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    code = ("import sys, numpy as np; import vision.synthetic.render as r; a = 'numba' in sys.modules; "
            "r.Renderer(r.default_rig(160, 120), kernels='numpy'); print(a, 'numba' in sys.modules)")
    res = _run(code, env)
    assert res.returncode == 0, res.stderr
    assert res.stdout.split() == ["False", "False"]


def test_compile_message_once_then_cache(tmp_path):
    """A kernel set compiles on the first load in an empty cache, with one line on stderr, and
    loads silently from numba's cache after that (a tiny kernel module, to stay fast)."""
    mod = tmp_path / "tiny_kernels.py"
    mod.write_text("import numba\nfrom numba import types as nt\n"
                   "@numba.njit(cache=True)\ndef add(a, b):\n    return a + b\n"
                   "SIGNATURES = [(add, [nt.float64(nt.float64, nt.float64)])]\n")
    env = dict(os.environ, PYTHONPATH=f"{ROOT}{os.pathsep}{tmp_path}", NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    code = ("from calibration.compiled import KernelSet; ks = KernelSet('tiny_kernels', 'the tiny kernels'); "
            "m = ks.load(); print(m.add(1.0, 2.0), ks.compile_time_s > 0)")
    first, second = _run(code, env), _run(code, env)
    assert first.returncode == 0 and second.returncode == 0, first.stderr + second.stderr
    assert first.stdout.split() == ["3.0", "True"] and second.stdout.split() == ["3.0", "False"]
    assert first.stderr.count("compiling the tiny kernels (first run only) ...") == 1
    assert "compiling" not in second.stderr


def test_scalar_projection_is_opencvs():
    """The per-frame ball centres are projected in scalar math (faster than cv2 for a few
    points): the same numbers as cv2.projectPoints (measured: identical to the last bit on this
    platform; 1e-9 px allows another libm)."""
    rig = default_rig()
    r = Renderer(rig, kernels="numpy", rng=np.random.default_rng(0))
    P = np.random.default_rng(0).uniform([-0.6, -0.2, -0.1], [0.6, 0.2, 0.1], (200, 3))
    a = np.array([r._project_point(*p) for p in P])
    assert np.allclose(a, r._project(P).reshape(-1, 2), rtol=0, atol=1e-9)
