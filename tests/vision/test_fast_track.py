"""The tracked frame's fast path (``vision.fast_track``) against the sensor's general path: the same
kernels with the same arguments, so every Detection and Measurement equal, field by field, on a
rendered sequence (ball rolling, beam tilting, the angle from the image and from an encoder, a
dark ball); and it is the path most tracked frames take (a fast path never taken would pass the
equality trivially)."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

import vision.sensor as sensor_mod
from vision.sensor import BallSensor
from vision.synthetic.render import Renderer, SceneState, default_rig
from vision.threshold import ball_up
from vision.types import Frame


def _frames(rig, n=120, invert=False):
    ren = Renderer(rig, rng=np.random.default_rng(7))
    out = []
    for i in range(n):
        t = 0.05 * i
        img, gt = ren.render(SceneState(t, 0.49 + 0.35 * math.sin(0.6 * t), 0.12 * math.sin(0.9 * t),
                                        velocity_mps=0.21 * math.cos(0.6 * t),
                                        beam_rate_radps=0.108 * math.cos(0.9 * t)))
        out.append((Frame(ball_up(img, "dark") if invert else img, t, i), gt.beam_angle_rad))
    return out


@pytest.mark.parametrize("case", ["image angle", "encoder", "dark ball"])
def test_the_fast_path_gives_the_general_paths_results(case, monkeypatch):
    rig = default_rig()
    if case == "encoder":
        rig = replace(rig, detection=replace(rig.detection, beam_angle_source="encoder"))
    if case == "dark ball":
        rig = replace(rig, detection=replace(rig.detection, polarity="dark"))
    frames = _frames(rig, invert=case == "dark ball")
    taken = []
    fast = sensor_mod.track_fast

    def counting(*a):
        out = fast(*a)
        taken.append(out is not None)
        return out

    results = {}
    for mode in ("general", "fast"):
        monkeypatch.setattr(sensor_mod, "track_fast", counting if mode == "fast" else (lambda *a: None))
        s = BallSensor(rig)
        results[mode] = [s.measure(f, a) for f, a in frames]
    # (NaN fields compare unequal: the reprs compare them as text)
    for (dg, mg), (df, mf) in zip(results["general"], results["fast"]):
        assert repr(dg) == repr(df)
        assert repr(mg) == repr(mf)
    assert sum(taken) >= 0.9 * len(frames)
    assert sum(m.status.value == "ok" for _, m in results["fast"]) >= 0.95 * len(frames)


def test_the_silhouette_terms_are_the_conics_and_radii():
    """SilhouetteTable.expected_terms_at (the fast path's, cached per grid cell) against
    expected_at, on and off the image's grid and at points of one cell asked twice."""
    from calibration.silhouette import SilhouetteTable

    rig = default_rig()
    table = SilhouetteTable(rig, 11.0)
    rng = np.random.default_rng(5)
    pts = np.column_stack([rng.uniform(-40, 680, 300), rng.uniform(-40, 520, 300)])
    pts = np.vstack([pts, pts + 0.3])          # (mostly the same cells again: from the cache)
    for x, y in pts.tolist():
        r, S = table.expected_at(x, y)
        rt, terms = table.expected_terms_at(x, y)
        assert rt == r
        assert (terms is None) == (S is None)
        if S is not None:
            assert terms == (S[0, 0], S[0, 1], S[1, 1])


def test_the_geometry_table_filled_as_needed_is_the_whole_tables_numbers():
    """beam_angle's table of the beam's points and normals, filled a block or a few rows at a time
    (as a run's angles need them) in any order, equals the whole table computed at once, to the
    bit (each point is projected on its own), and only the rows asked for are computed."""
    from vision import beam_angle as ba

    rig = default_rig()
    p = ba.BeamAngleParams()
    positions, _, _ = ba._stations(rig.beam.length_m, p.stations, p.span,
                                   float(p.band_px or rig.detection.search_margin_px))
    grid = np.arange(-0.5, 0.5 + 1e-9, ba._GEOM_STEP_RAD)
    pts, nrm = ba._geometry(rig, grid, positions)
    ba._GEOM_CACHE.clear()
    entry = ba._geometry_entry(rig, positions)
    ba._fill_rows(entry, positions, 0.0314)
    assert entry[4].sum() == ba._GEOM_BLOCK
    ba._fill_rows(entry, positions, np.array([-0.3, 0.2, 0.45]))
    assert entry[4].sum() == ba._GEOM_BLOCK + 6
    for a in np.random.default_rng(2).uniform(-0.55, 0.55, 40):
        ba._fill_rows(entry, positions, float(a))
    ba._fill_rows(entry, positions)
    assert entry[4].all()
    assert np.array_equal(entry[2], pts) and np.array_equal(entry[3], nrm)
