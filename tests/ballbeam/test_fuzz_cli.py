"""Fuzz of the CLI's inputs (issue 12): bad values for every option and every rig and camera file
key of ``track``, ``render``, ``calibrate camera`` and ``calibrate beam``, random ones from a
seeded numpy Generator beside hand-picked ones.

Every run must end cleanly: exit code 1 or 2, no traceback, no "internal error", a message that
names the option or key, the input files unchanged (hashed before and after), and for a refusal
(exit 2) nothing written at all. The bounds below are the specification the values are drawn
outside of, written here independently of the code's own limits.

Small inputs (two VGA frames, five teach-in images, a camera file): refusals take milliseconds,
so the whole module runs in well under a minute (``pytest -q tests/ballbeam/test_fuzz_cli.py
--durations=3`` reports the slowest parts).
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
import yaml

from bad_inputs_kit import fingerprint, make_workspace, run_cli

SEED = 20261217
#: random bad values per option and per file key, besides the hand-picked ones
N_RANDOM = 8
#: the fewest CLI runs each group's test makes (a generator that yields nothing would make its
#: test pass vacuously; each test checks its own count, so the tests need not run in one
#: process or in order): options ~17-20 values each, file keys ~20 each
MINIMUM_RUNS = {"opt_track": 15, "opt_render": 30, "opt_camera": 60, "opt_beam": 100, "points": 40,
                "words": 30, "paths": 15, "files": 50, "rig_keys": 250, "camera_keys": 40, "rig_edges": 20,
                "opt_edges": 15}


@dataclass(frozen=True)
class Bounds:
    """The valid range of a number (None: unbounded on that side)."""

    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    integer: bool = False

    def holds(self, v: float) -> bool:
        """True when ``v`` is a valid value."""
        if self.lo is not None and (v <= self.lo if self.lo_open else v < self.lo):
            return False
        if self.hi is not None and (v >= self.hi if self.hi_open else v > self.hi):
            return False
        return not self.integer or v == int(v)


def random_bad_numbers(b: Bounds, rng: np.random.Generator, n: int) -> list[str]:
    """``n`` strings that are not valid values for ``b``: below or above the range, not finite,
    not a number, or (integers) not whole."""
    out: list[str] = []
    garbage = np.array(list("abcxyz!@#%^&*()_ =+[]{};'\"<>?/\\|~`é漢"))
    while len(out) < n:
        kind = int(rng.integers(0, 5))
        if kind == 0 and b.lo is not None:
            v = b.lo - 10 ** rng.uniform(-3, 6)
            out.append(str(int(math.floor(v))) if b.integer else repr(float(v)))
        elif kind == 1 and b.hi is not None:
            v = b.hi + max(1.0, abs(b.hi)) * 10 ** rng.uniform(-3, 6)
            out.append(str(int(b.hi) + 1 + int(rng.integers(0, 10**6))) if b.integer else repr(float(v)))
        elif kind == 2:
            out.append(str(rng.choice(["nan", "inf", "-inf", "NaN", "1e999", "-1e999", "+nan"])))
        elif kind == 3:
            s = "".join(rng.choice(garbage, size=int(rng.integers(1, 12))))
            try:
                float(s)
            except ValueError:
                out.append(s)
        elif kind == 4 and b.integer:
            lo = b.lo if b.lo is not None else -100
            out.append(f"{lo + rng.uniform(0.1, 0.9) + int(rng.integers(0, 50)):.3f}")
    return out


def hand_bad_numbers(b: Bounds) -> list[str]:
    """The usual suspects: empty, words, non-finite, the edges just outside, a unit typed in."""
    vals = ["", "abc", "nan", "inf", "-inf", "1,5", "0x10", "3mm", " "]
    if b.lo is not None:
        vals.append(str(int(b.lo)) if b.lo_open and b.lo == int(b.lo) else repr(b.lo - 1e-3 if not b.integer else b.lo - 1))
        vals.append("-1" if b.lo >= 0 else repr(b.lo * 10 - 1))
    if b.hi is not None:
        vals.append(str(int(b.hi) + 1) if b.integer else repr(b.hi * 10 + 1))
        vals.append("1e300" if not b.integer else str(10**30))
    if b.integer:
        vals += ["2.5", "1e3"]
    return vals


# --- the options: name -> valid range (the specification; beyond it is a typo or a unit slip) --
TRACK_OPTIONS = {"--fps": Bounds(1e-3, 1e6)}
RENDER_OPTIONS = {"--frames": Bounds(1, 100_000, integer=True), "--seed": Bounds(0, 2**63 - 1, integer=True)}
CAMERA_OPTIONS = {"--spacing": Bounds(0, 1.0, lo_open=True), "--max-view-rms": Bounds(0, 100, lo_open=True),
                  "--marker": Bounds(0, 1.0), "--holdout-every": Bounds(0, 1000, integer=True)}
BEAM_OPTIONS = {"--length": Bounds(0.01, 20), "--pivot": Bounds(0, 0.98),
                "--ball-height": Bounds(0, 0.98, hi_open=True), "--ball-radius": Bounds(1e-4, 0.49),
                "--plane-offset": Bounds(0, 1.0), "--volts-left": Bounds(-1000, 1000),
                "--volts-right": Bounds(-1000, 1000)}

# --- rig file keys: dotted path -> valid range; NOT_NUMBERS: non-numbers for any number key ----
RIG_NUMBERS = {
    "camera.image_width": Bounds(2, 65536, integer=True), "camera.image_height": Bounds(2, 65536, integer=True),
    "beam.length_m": Bounds(0.01, 20), "beam.pivot_from_left_m": Bounds(0, 0.98),
    "beam.ball_centre_height_m": Bounds(0, 0.98), "beam.ball_radius_m": Bounds(1e-4, 0.49),
    "voltage.volts_at_left_V": Bounds(-1000, 1000), "voltage.volts_at_right_V": Bounds(-1000, 1000),
    "detection.ball_radius_px": Bounds(0, 240), "detection.min_circularity": Bounds(0, 1),
    "detection.search_margin_px": Bounds(1, 640),
}
NOT_NUMBERS = [None, True, "x", "1e9", [], {}, [1, 2], float("nan"), float("inf"), 10**400]
RIG_OTHER = {
    "format": ["ballbeam-rig2", 1, None, [], "ballbeam-track"],
    "version": ["1", 2, 0, 1.5, True, None, [1]],
    "camera": ["camera.yaml", 5, None, [], {"file": 5}, {"file": "nope.yaml"}],
    "camera.camera_name": [5, [], {"a": 1}],
    "camera.camera_matrix": [[1, 2, 3], "K", {"rows": 3, "cols": 3, "data": [1] * 8},
                             {"rows": 3, "cols": 3, "data": [float("nan")] * 9},
                             {"rows": 3, "cols": 3, "data": [-745.0, 0, 323, 0, 745, 237, 0, 0, 1]},
                             {"rows": 3, "cols": 3, "data": [7.45e9, 0, 323, 0, 7.45e9, 237, 0, 0, 1]},
                             {"rows": 3, "cols": 3, "data": [745.0, 0, 1e7, 0, 745, 237, 0, 0, 1]},
                             {"rows": 1e9, "cols": 3, "data": [1]}],
    "camera.distortion_coefficients": [{"rows": 1, "cols": 3, "data": [0, 0, 0]}, [0, 0, 0, 0, "x"],
                                       {"rows": 1, "cols": 5, "data": [float("inf"), 0, 0, 0, 0]}],
    "camera.distortion_model": ["equidistant", 5, None],
    "camera.rectification_matrix": [[1, 2], "I", {"rows": 3, "cols": 3, "data": [float("nan")] * 9}],
    "camera.projection_matrix": [[1, 2], {"rows": 3, "cols": 4, "data": [1] * 3}],
    "plane": [None, 5, "plane", []],
    "plane.plane_from_image": [[[0, 0, 0], [0, 0, 0], [0, 0, 1]], [[1, 2], [3, 4]], "H",
                               [[float("nan")] * 3] * 3, [[1e-9, 0, 0], [0, 1e-9, 0], [0, 0, 1]]],
    "plane.rvec_cam_rig": [[0, 0], "r", [float("nan")] * 3, [0.0, 0.0, 0.0], [1e30, 0, 0]],
    "plane.t_cam_rig_m": [[0, 0], [0.0, 0.0, -1.3], [float("inf"), 0, 0], [0, 0, 1e9]],
    "plane.left_end_px": [[0, 0], [1, 2, 3], "p", [float("nan"), 0]],
    "beam": [None, 5, [0.98]],
    "beam.extra_key": [1],
    "voltage": [None, "0-10V"],
    "detection": [5, "bright", []],
    "detection.polarity": ["up", 1, None, ["bright"]],
    "detection.beam_angle_source": ["gyro", 0, None],
    "provenance": [5, "made by hand", [1]],
    "unknown_top_key": [1],
}
#: keys of a camera file (ROS camera_info) and what is bad for them (plus NOT_NUMBERS)
CAMERA_NUMBERS = {"image_width": Bounds(2, 65536, integer=True), "image_height": Bounds(2, 65536, integer=True)}
CAMERA_OTHER = {k.split(".", 1)[1]: v for k, v in RIG_OTHER.items() if k.startswith("camera.")}
CAMERA_OTHER["format"] = ["ballbeam-rig"]     # a rig file given as --camera


def _set(d: dict, dotted: str, value) -> dict:
    """A deep copy of ``d`` with ``dotted`` (a.b.c) set to ``value``."""
    d = copy.deepcopy(d)
    keys = dotted.split(".")
    node = d
    for k in keys[:-1]:
        node = node[k]
    node[keys[-1]] = value
    return d


def _dump(d) -> str:
    return yaml.safe_dump(d, sort_keys=False, allow_unicode=True)


# --- the workspace and the runs -----------------------------------------------------------------
@pytest.fixture(scope="module")
def ws(tmp_path_factory):
    return make_workspace(tmp_path_factory.mktemp("fuzz_in"), n_frames=2, teach=True)


@pytest.fixture(scope="module")
def out_root(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzz_out")


class Runner:
    """Runs cases and collects what went wrong (all cases run; one assertion at the end)."""

    def __init__(self, ws, out_root: Path, group: str):
        self.ws, self.group, self.k = ws, group, 0
        self.root = out_root / group
        self.root.mkdir(exist_ok=True)
        self.problems: list[str] = []
        self.runs = 0

    def done(self) -> None:
        """Every case as expected, and at least the group's ``MINIMUM_RUNS`` of them run."""
        assert self.problems == [], "\n".join(self.problems)
        assert self.runs >= MINIMUM_RUNS[self.group], (self.group, self.runs)

    def case_dir(self) -> Path:
        self.k += 1
        d = self.root / f"c{self.k:04d}"
        d.mkdir()
        return d

    def check(self, argv, names, what: str, codes=(1, 2), outdir: Path | None = None) -> None:
        """Run ``argv``; ``names``: fragments of which at least one must be in the message."""
        before = fingerprint(self.ws.inputs())
        o = run_cli(argv)
        self.runs += 1
        bad = []
        if o.code not in codes:
            bad.append(f"exit {o.code}")
        if o.traceback:
            bad.append("traceback")
        if "internal error" in o.err:
            bad.append("internal error")
        if isinstance(names, str):
            names = [names]
        # argparse's usage lines list every option: only the other lines count as the message
        said = "\n".join(ln for ln in (o.err + o.out).splitlines() if not ln.startswith(("usage:", " ")))
        if not any(n in said for n in names):
            bad.append(f"message names none of {names}")
        if fingerprint(self.ws.inputs()) != before:
            bad.append("an input file changed")
        if o.code == 2 and outdir is not None and any(outdir.rglob("*")):
            bad.append(f"refused but wrote {sorted(p.name for p in outdir.rglob('*'))[:3]}")
        if bad:
            last = o.err.strip().splitlines()[-1] if o.err.strip() else ""
            self.problems.append(f"{what}: {', '.join(bad)} | {last[:200]}")


def _track_base(ws, d: Path) -> list:
    return ["track", ws.frames, "--rig", ws.rig, "-o", d / "t.csv", "--no-progress"]


def _render_base(ws, d: Path) -> list:
    return ["render", d / "r", "--frames", "1", "--quiet"]


def _camera_base(ws, d: Path) -> list:
    imgs = [ws.frames / "frame_000000.png", ws.frames / "frame_000001.png", *(p for _, p in ws.teach[:2])]
    return ["calibrate", "camera", *imgs, "--pattern", "chessboard", "--size", "9x6", "--spacing", "0.025",
            "-o", d / "c.yaml"]


def _beam_base(ws, d: Path) -> list:
    return ["calibrate", "beam", "--length", "0.98", "--left", "50.1,205.1", "--right", "602.1,213.9",
            "--reference", ws.frames / "frame_000000.png", "-o", d / "b.yaml"]


def _teach_base(ws, d: Path) -> list:
    pairs = sum((["--ball-at", str(m), p] for m, p in ws.teach), [])
    return ["calibrate", "beam", "--length", "0.98", "--camera", ws.camera, *pairs, "-o", d / "b.yaml"]


BASES = {"track": _track_base, "render": _render_base, "camera": _camera_base, "beam": _beam_base,
         "teach": _teach_base}


def test_the_base_commands_work(ws, out_root):
    """Each fuzz case changes one thing in one of these; they must work as given (calibrate
    camera exits 1: the frames hold no chessboard, found after every check has passed)."""
    expected = {"track": 0, "render": 0, "camera": 1, "beam": 0, "teach": 0}
    for name, base in BASES.items():
        d = out_root / f"base_{name}"
        d.mkdir()
        o = run_cli(base(ws, d))
        assert (o.code, o.traceback) == (expected[name], False), (name, o.err[-500:])


OPTION_GROUPS = [("track", "track", TRACK_OPTIONS), ("render", "render", RENDER_OPTIONS),
                 ("camera", "camera", CAMERA_OPTIONS), ("beam", "beam", BEAM_OPTIONS)]


@pytest.mark.parametrize("group,base,opts", OPTION_GROUPS, ids=[g[0] for g in OPTION_GROUPS])
def test_bad_numbers_for_every_option(ws, out_root, group, base, opts):
    rng = np.random.default_rng([SEED, len(group)])
    r = Runner(ws, out_root, f"opt_{group}")
    for opt, b in opts.items():
        for v in hand_bad_numbers(b) + random_bad_numbers(b, rng, N_RANDOM):
            d = r.case_dir()
            argv = BASES[base](ws, d) + [f"{opt}={v}"]
            r.check(argv, opt, f"{group} {opt}={v!r}", outdir=d)
    r.done()


def test_extreme_valid_options_run_cleanly(ws, out_root):
    """The edges of the track and beam options' ranges: answered, never a crash (render and
    calibrate camera are left out: their edges are an hour of frames, or reach no fit here)."""
    r = Runner(ws, out_root, "opt_edges")
    for group, base, opts in (("track", "track", TRACK_OPTIONS), ("beam", "beam", BEAM_OPTIONS)):
        for opt, b in opts.items():
            tiny = 1e-6 * (b.hi - b.lo)
            for v in (b.lo + tiny if b.lo_open else b.lo, b.hi - tiny if b.hi_open else b.hi):
                d = r.case_dir()
                r.check(BASES[base](ws, d) + [f"{opt}={v!r}"], ["frames", "error:", "wrote", "teach-in"],
                        f"{group} {opt}={v!r} (valid)", codes=(0, 1, 2))
    r.done()


def test_bad_points_and_teach_in_positions(ws, out_root):
    rng = np.random.default_rng([SEED, 99])
    r = Runner(ws, out_root, "points")
    pixel = Bounds(-1e5, 1e5)
    for opt in ("--left", "--right"):
        vals = ["", "1", "1,2,3", "a,b", "nan,1", "1,inf", "1e6,0", "1;2", ","]
        vals += [f"{x},{200.0}" for x in random_bad_numbers(pixel, rng, N_RANDOM)]
        for v in vals:
            d = r.case_dir()
            r.check(_beam_base(ws, d) + [f"{opt}={v}"], opt, f"beam {opt}={v!r}", outdir=d)
    # the same point twice, or 5 px apart
    for left, right in (("300,200", "300,200"), ("300,200", "303,204")):
        d = r.case_dir()
        r.check(_beam_base(ws, d) + [f"--left={left}", f"--right={right}"], ["--left", "--right"],
                f"beam --left {left} --right {right}", outdir=d)
    # teach-in positions: on the beam (0 .. 0.98 m) or refused
    for v in hand_bad_numbers(Bounds(0, 0.98)) + random_bad_numbers(Bounds(0, 0.98), rng, N_RANDOM):
        d = r.case_dir()
        argv = _teach_base(ws, d)
        argv[argv.index("--ball-at") + 1] = v
        r.check(argv, "--ball-at", f"teach --ball-at {v!r}", outdir=d)
    r.done()


def test_bad_words_choices_and_specs(ws, out_root):
    """Options that take words: sizes, choices, dictionaries, synth: specs, figure formats."""
    r = Runner(ws, out_root, "words")
    for v in ("9", "9x", "axb", "1x6", "9x1", "1000x1000", "9x6x2", "-9x6", "9.5x6", "", "x"):
        d = r.case_dir()
        r.check(_camera_base(ws, d) + [f"--size={v}"], "--size", f"camera --size={v!r}", outdir=d)
    for opt, v in (("--pattern", "hexagons"), ("--distortion-model", "fisheye"), ("--model", "cubic")):
        d = r.case_dir()
        base = _camera_base if opt != "--model" else _beam_base
        r.check(base(ws, d) + [f"{opt}={v}"], opt, f"{opt}={v}", outdir=d)
    charuco = ["--pattern", "charuco", "--size", "7x5", "--spacing", "0.04"]
    for extra, name in ((["--dictionary", "DICT_NOPE"], "--dictionary"), (["--dictionary", "cv2"], "--dictionary"),
                        (["--marker", "0.05"], "--marker"), (["--size", "30x30"], "--size"),
                        (["--dictionary", "DICT_4X4_50", "--size", "20x20"], "--dictionary")):
        d = r.case_dir()
        r.check(_camera_base(ws, d) + charuco + extra, name, f"charuco {extra}", outdir=d)
    d = r.case_dir()
    r.check(_camera_base(ws, d) + ["--marker", "0.01"], "--marker", "--marker without charuco", outdir=d)
    d = r.case_dir()
    r.check(_camera_base(ws, d) + ["--holdout-every", "1"], "--holdout-every", "--holdout-every 1", outdir=d)
    for spec in ("synth:", "synth:nosuch", "synth:step:n=-5", "synth:step:n=abc", "synth:step:n=1e3",
                 "synth:step:n=0", "synth:step:seed=-1", "synth:step:n=100000001", "synth:step:x=1",
                 "synth:step:n", "synth:step:n=2:fps=3"):
        d = r.case_dir()
        r.check(["track", spec, "-o", d / "t.csv", "--no-progress"], spec, f"track {spec}", outdir=d)
    for plot in ("p.xyz", "p", "p.csv"):
        d = r.case_dir()
        r.check(_track_base(ws, d) + ["--plot", d / plot], "--plot", f"track --plot {plot}", outdir=d)
    for scen, pat in (("square", "charuco"), ("stress", "acircles")):
        d = r.case_dir()
        r.check(_render_base(ws, d) + ["--scenario", scen, "--pattern", pat], "--pattern",
                f"render --scenario {scen} --pattern {pat}", outdir=d)
    r.done()


def test_outputs_onto_inputs_are_refused(ws, out_root):
    """Every output onto every input (and the tricks: a link, a hard link, the frames' folder)."""
    r = Runner(ws, out_root, "paths")
    f0 = ws.frames / "frame_000000.png"
    link = out_root / "paths" / "link_to_rig.csv"
    link.symlink_to(ws.rig)
    hard = out_root / "paths" / "hard_truth.csv"
    hard.hardlink_to(ws.truth)
    for target in (ws.rig, ws.truth, f0, link, hard):
        d = r.case_dir()
        argv = _track_base(ws, d)
        argv[argv.index("-o") + 1] = target
        r.check(argv + ["--truth", ws.truth], ["-o"], f"track -o {target.name}", outdir=d)
    for opt, target in (("-o", ws.camera), ("--plot", ws.camera)):   # the camera file the rig refers to
        d = r.case_dir()
        r.check(["track", ws.frames, "--rig", ws.rig_ref, "-o", d / "t.csv", "--no-progress", opt, target], opt,
                f"track --rig RIG_REF {opt} camera.yaml", outdir=d)
    for opt, target in (("--plot", f0), ("--plot", ws.frames / "new.png"), ("--overlay", ws.frames)):
        d = r.case_dir()
        r.check(_track_base(ws, d) + [opt, target], opt, f"track {opt} {target.name}", outdir=d)
    d = r.case_dir()
    r.check(["track", ws.video, "--rig", ws.rig, "-o", d / "t.csv", "--no-progress", "--overlay", ws.video],
            "--overlay", "track VIDEO --overlay VIDEO", outdir=d)
    d = r.case_dir()
    r.check(_track_base(ws, d) + ["--plot", d / "t.csv"], "--plot", "track --plot = -o", outdir=d)
    d = r.case_dir()
    r.check(["track", ws.video, "--rig", ws.rig, "-o", ws.video, "--no-progress"], "-o", "track -o onto the video")
    d = r.case_dir()
    r.check(["track", ws.frames, "--rig", ws.rig, "-o", d / "x.csv", "--timestamps", ws.truth, "--plot", ws.truth],
            "--plot", "track --plot onto --timestamps")
    # the meta file beside -o: x.meta.yaml is the rig
    d = r.case_dir()
    meta_rig = d / "x.meta.yaml"
    meta_rig.write_text(ws.rig.read_text())
    r.check(["track", ws.frames, "--rig", meta_rig, "-o", d / "x.csv", "--no-progress"], ["--rig", "metadata"],
            "track -o whose metadata is the rig")
    for target in (f0, ws.teach[0][1]):
        d = r.case_dir()
        argv = _camera_base(ws, d)
        argv[argv.index("-o") + 1] = target
        r.check(argv, "-o", f"calibrate camera -o {target.name}")
    for target in (ws.camera, ws.teach[1][1]):
        d = r.case_dir()
        argv = _teach_base(ws, d)
        argv[argv.index("-o") + 1] = target
        r.check(argv, "-o", f"calibrate beam -o {target.name}")
    d = r.case_dir()
    r.check(["render", ws.frames, "--frames", "1", "--quiet", "--rig", ws.rig], ["OUTDIR", "--rig"],
            "render into the frames' folder through its own rig")
    d = r.case_dir()
    r.check(["render", ws.frames, "--frames", "1", "--quiet"], "OUTDIR", "render over the frames (earlier render)")
    r.done()


def test_bad_input_files(ws, out_root):
    """Files of the wrong kind or with bad rows, where each command reads them."""
    r = Runner(ws, out_root, "files")
    d0 = out_root / "files"
    png = ws.frames / "frame_000000.png"
    csvs = {"short row": "frame,t_s\n0,0.0\n1\n", "nan": "frame,t_s\n0,nan\n", "minus": "frame,t_s\n-1,0.0\n",
            "word": "frame,t_s\n0,soon\n", "no column": "time\n0.0\n", "twice": "frame,t_s\n0,0\n0,1\n",
            "empty": ""}
    for name, text in csvs.items():
        p = d0 / f"ts_{name.replace(' ', '_')}.csv"
        p.write_text(text)
        d = r.case_dir()
        r.check(_track_base(ws, d) + ["--timestamps", p], [str(p), "--timestamps"], f"--timestamps {name}", outdir=d)
        q = d0 / f"truth_{name.replace(' ', '_')}.csv"
        q.write_text(text.replace("t_s", "position_m"))
        d = r.case_dir()
        r.check(_track_base(ws, d) + ["--truth", q], [str(q), "--truth"], f"--truth {name}", outdir=d)
    for opt in ("--truth", "--timestamps"):
        for p in (png, ws.frames, d0 / "nope.csv"):
            d = r.case_dir()
            r.check(_track_base(ws, d) + [opt, p], [str(p), opt], f"{opt} {p.name}", outdir=d)
    d = r.case_dir()
    r.check(["track", "synth:step:n=2", "-o", d / "t.csv", "--timestamps", ws.truth], "--timestamps",
            "--timestamps with synth:", outdir=d)
    rng = np.random.default_rng([SEED, 7])
    junk = {"empty": b"", "png": png.read_bytes(), "csv": ws.truth.read_bytes(), "list": b"- 1\n- 2\n",
            "text": b"hello", "bad yaml": b"a: [1, 2\n", "tab": b"a:\n\t- 1\n"}
    junk.update({f"random {k}": rng.bytes(int(rng.integers(1, 400))) for k in range(N_RANDOM)})
    for name, data in junk.items():
        p = d0 / f"junk_{name.replace(' ', '_')}.yaml"
        p.write_bytes(data)
        d = r.case_dir()
        r.check(["track", ws.frames, "--rig", p, "-o", d / "t.csv"], str(p), f"--rig {name}", outdir=d)
        d = r.case_dir()
        argv = _beam_base(ws, d) + ["--camera", p]
        r.check(argv, str(p), f"--camera {name}", outdir=d)
    for p in (ws.camera, png, ws.frames, d0 / "nope.yaml"):
        d = r.case_dir()
        r.check(["track", ws.frames, "--rig", p, "-o", d / "t.csv"], [str(p)], f"--rig {p.name}", outdir=d)
        d = r.case_dir()
        r.check(_render_base(ws, d) + ["--rig", p], [str(p)], f"render --rig {p.name}", outdir=d)
    d = r.case_dir()
    r.check(_teach_base(ws, d) + ["--camera", ws.rig], str(ws.rig), "calibrate beam --camera RIG", outdir=d)
    for src in (d0 / "nope", d0 / "empty_dir", ws.truth):
        if src.name == "empty_dir":
            src.mkdir(exist_ok=True)
        d = r.case_dir()
        r.check(["track", src, "--rig", ws.rig, "-o", d / "t.csv", "--no-progress"], str(src),
                f"track SOURCE {src.name}", outdir=d)
    r.done()


def _key_cases(numbers: dict, other: dict, rng) -> list[tuple[str, object]]:
    cases = []
    for key, b in numbers.items():
        vals: list = list(NOT_NUMBERS)
        for s in hand_bad_numbers(b) + random_bad_numbers(b, rng, N_RANDOM):
            try:
                v = float(s)
            except ValueError:
                continue
            if math.isfinite(v) and not b.holds(v):     # "1e3" is a bad word, but 1000 a good number
                vals.append(int(v) if b.integer and v == int(v) and abs(v) < 1e18 else v)
        if b.integer:
            vals.append(2.5)
        cases += [(key, v) for v in vals]
    for key, vals in other.items():
        cases += [(key, v) for v in vals]
    return cases


def test_bad_rig_file_keys(ws, out_root):
    """Every key of the rig file, through ``track --rig`` (and a few through ``render --rig``)."""
    rng = np.random.default_rng([SEED, 11])
    rig = yaml.safe_load(ws.rig.read_text())
    r = Runner(ws, out_root, "rig_keys")
    cases = _key_cases(RIG_NUMBERS, RIG_OTHER, rng)
    cases += [("voltage.volts_at_right_V", 0.0), ("beam.pivot_from_left_m", 0.99)]   # = left; beyond the beam
    for k, (key, value) in enumerate(cases):
        d = r.case_dir()
        p = d.parent / f"rig_{k:04d}.yaml"
        p.write_text(_dump(_set(rig, key, value)))
        leaf = key.split(".")[-1]
        names = [leaf, key.split(".")[0] + ":"]
        if key.startswith("plane."):
            names += ["plane.rvec_cam_rig", "plane_from_image"]   # the pose is checked against the map
        if key == "camera":
            names += ["camera.file", "camera:", "camera."]
        r.check(["track", ws.frames, "--rig", p, "-o", d / "t.csv", "--no-progress"], names,
                f"rig {key}={value!r}", codes=(2,), outdir=d)
        if k % 25 == 0:
            d = r.case_dir()
            r.check(["render", d / "r", "--frames", "1", "--quiet", "--rig", p], names,
                    f"render --rig {key}={value!r}", codes=(2,), outdir=d)
    r.done()


def test_extreme_valid_rig_values_run_cleanly(ws, out_root):
    """The edges of each number's range, and random values inside it: the run may find no ball
    (exit 1) but must not crash (a 0.001 px search margin once did, in the beam-angle profiles)."""
    rng = np.random.default_rng([SEED, 17])
    rig = yaml.safe_load(ws.rig.read_text())
    for key in ("left_end_px", "pivot_px", "right_end_px"):   # for reading only; they follow the beam
        rig["plane"].pop(key)
    r = Runner(ws, out_root, "rig_edges")
    for k, (key, b) in enumerate(RIG_NUMBERS.items()):
        if key.startswith("camera."):
            continue     # another image size: every frame is wrong_size, nothing else is reached
        lo, hi = b.lo, b.hi
        tiny = 1e-3 * (hi - lo)
        vals = [lo + tiny if b.lo_open else lo, hi - tiny if b.hi_open else hi, float(rng.uniform(lo, hi))]
        for j, v in enumerate(vals):
            if key == "voltage.volts_at_right_V" and v == rig["voltage"]["volts_at_left_V"]:
                continue
            d = r.case_dir()
            p = d.parent / f"edge_{k:02d}_{j}.yaml"
            edited = _set(rig, key, v)
            if key == "beam.length_m":       # the pivot in the middle, as on the BW500
                edited["beam"]["pivot_from_left_m"] = v / 2
                edited["beam"]["ball_radius_m"] = min(0.02, v / 2)
                edited["beam"]["ball_centre_height_m"] = min(0.018, v)
            p.write_text(_dump(edited))
            # a beam 20 m long reaches far out of the image: its rig may be refused (exit 2)
            r.check(["track", ws.frames, "--rig", p, "-o", d / "t.csv", "--no-progress"], ["frames", "error:"],
                    f"rig {key}={v!r} (valid)", codes=(0, 1, 2))
    r.done()


def test_bad_camera_file_keys(ws, out_root):
    """Every key of the camera file, through ``calibrate beam --camera``."""
    rng = np.random.default_rng([SEED, 13])
    cam = yaml.safe_load(ws.camera.read_text())
    r = Runner(ws, out_root, "camera_keys")
    for k, (key, value) in enumerate(_key_cases(CAMERA_NUMBERS, CAMERA_OTHER, rng)):
        d = r.case_dir()
        p = d.parent / f"camera_{k:04d}.yaml"
        p.write_text(_dump(_set(cam, key, value)))
        names = [key, "rig file"] if key == "format" else [key]
        r.check(_beam_base(ws, d) + ["--camera", p], names, f"camera {key}={value!r}", codes=(2,), outdir=d)
    r.done()
