"""The demo says what the default's latency identification found (table note, metrics.json)."""
from __future__ import annotations

import json

import pytest

from ballbeam.demo import DemoOptions, run_demo


@pytest.mark.parametrize("extra", [0.0, 1.0])
def test_demo_reports_the_identified_latency(tmp_path, extra):
    """Ideal sensor at the camera's sigma (fast), 30 s: with one unmodelled sample the note names +1 and the JSON
    carries it; without, the note says the nominal latency was kept."""
    opts = DemoOptions(sensor="ideal", ideal_sigma_m=0.11e-3, extra_latency_samples=extra, duration_s=30.0,
                       write_figures=False, out_dir=str(tmp_path))
    res = run_demo(opts, command="test")
    note = [n for n in res.notes if "latency" in n]
    assert len(note) == 1
    meta = json.loads((tmp_path / "metrics.json").read_text())
    ident = meta["latency_identification"]["camera-lqg"]
    assert ident["extra_samples"] == pytest.approx(extra)
    if extra:
        assert "identified" in note[0] and "+1.00" in note[0]
        assert ident["first_switch_s"] is not None
    else:
        assert "kept" in note[0] and ident["switches"] == []
