"""Every frame source by one spec: recorded and live ones (:mod:`vision.sources`) and the
renderer's runs, ``synth:SCENARIO[:n=N][:seed=S]`` (:mod:`ballbeam.synthetic_runs`).

A ``synth:`` source is a :class:`vision.sources.FrameSource` like the others; the ground truth
of the frame last delivered is its ``truth``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import IO

from ballbeam.options import MAX_FRAMES, MAX_SEED, parse_number
from calibration.rig import Rig
from vision.sources import FrameSource, open_source as open_recorded, to_grey
from vision.types import Frame

SYNTH_PREFIX = "synth:"
DEFAULT_SYNTH_FRAMES = 100


def _runs():
    """:mod:`ballbeam.synthetic_runs`, imported when a ``synth:`` source is parsed or opened: it
    imports the control loop and scipy (~1 s) that a recorded source does not need (``ballbeam
    track`` of a folder starts in a fraction of that)."""
    import ballbeam.synthetic_runs as runs

    return runs


def __getattr__(name: str):
    if name == "NAMES":       # (the scenario names, from synthetic_runs, on first use)
        return _runs().NAMES
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@dataclass(frozen=True)
class SynthSpec:
    """A parsed ``synth:`` spec."""

    scenario: str
    n_frames: int
    seed: int


def parse_synth(spec: str, n_frames: int | None = None, seed: int = 0) -> SynthSpec:
    """``synth:NAME[:n=N][:seed=S]`` -> SynthSpec.

    Raises
    ------
    ValueError
        A malformed spec, an unknown scenario or option, or a frame count or seed out of range
        (:data:`ballbeam.options.MAX_FRAMES`, seeds >= 0); the message names the part.
    """
    NAMES = _runs().NAMES
    parts = spec.split(":")[1:]
    if not parts or not parts[0]:
        raise ValueError(f"{spec}: expected synth:SCENARIO[:n=N][:seed=S] (SCENARIO one of {', '.join(NAMES)})")
    name = parts[0]
    if name not in NAMES:
        raise ValueError(f"{spec}: unknown scenario {name!r}; expected one of {', '.join(NAMES)}")
    n, s = n_frames if n_frames is not None else DEFAULT_SYNTH_FRAMES, seed
    for opt in parts[1:]:
        k, eq, v = opt.partition("=")
        try:
            if k == "n" and eq:
                n = parse_number(v, lo=1, hi=MAX_FRAMES, integer=True, what="a frame count")
            elif k == "seed" and eq:
                s = parse_number(v, lo=0, hi=MAX_SEED, integer=True, what="a random seed")
            else:
                raise ValueError(f"unknown option {opt!r} (known: n=N, seed=S)")
        except ValueError as exc:
            raise ValueError(f"{spec}: {k}: {exc}" if k in ("n", "seed") and eq else f"{spec}: {exc}") from None
    return SynthSpec(name, int(n), int(s))


def open_synth(spec: str, n_frames: int | None = None, seed: int = 0, rig: Rig | None = None,
               progress: IO | None = None) -> FrameSource:
    """The frames of ``synth:SCENARIO[:n=N][:seed=S]``, rendered through ``rig`` (default: the
    simulated camera); ``progress``: where a long simulation before the first frame says so."""
    sp = parse_synth(spec, n_frames, seed)
    it = _runs().iter_frames(sp.scenario, sp.n_frames, sp.seed, rig, progress=progress)

    def gen():
        for i, (img, truth) in enumerate(it):
            src.truth = truth
            t = getattr(truth, "t_s", math.nan)
            yield Frame(to_grey(img), float(t) if t is not None else math.nan, i, "")

    src = FrameSource("synth", spec, gen(), math.nan, sp.n_frames)
    return src


def open_source(spec: str, *, fps: float | None = None, timestamps: str | Path | None = None,
                colour: bool = False,
                n_frames: int | None = None, seed: int = 0, rig: Rig | None = None,
                progress: IO | None = None) -> FrameSource:
    """Open any frame source.

    Parameters
    ----------
    spec : str
        Folder, image file, video file, camera index ("0", "cam:0"), or
        ``synth:SCENARIO[:n=N][:seed=S]`` (SCENARIO one of ``ballbeam.synthetic_runs.NAMES``).
    fps, timestamps, colour
        For recorded sources (:func:`vision.sources.open_source`).
    n_frames, seed : int
        For ``synth:`` (overridden by ``:n=`` / ``:seed=`` in the spec).
    rig : Rig, optional
        ``synth:`` only: the camera to render through.
    progress : text stream, optional
        ``synth:`` only: where a long closed-loop simulation says that it is running.
    """
    spec = str(spec)
    if spec.startswith(SYNTH_PREFIX):
        return open_synth(spec, n_frames, seed, rig, progress)
    return open_recorded(spec, fps=fps, timestamps=timestamps, colour=colour)


__all__ = ["NAMES", "SynthSpec", "parse_synth", "open_synth", "open_source"]
