"""The rig file and the camera file: reading with validation, writing readable YAML.

Format ``ballbeam-rig`` version 1 (see :mod:`calibration.rig` for the frames and conventions),
and the camera file in ROS camera_info layout. Loading validates everything and names the key
that is wrong; nothing is guessed.
"""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from calibration.beam_map import beam_points_px
from calibration.camera_model import CameraModel
from calibration.file_io import write_text_atomic
from calibration.rig import BeamGeometry, DetectionSettings, PlaneMap, Rig, VoltageMap
from calibration.validate import (
    RigFileError,
    require,
    require_choice,
    require_list,
    require_matrix,
    require_number,
)

FORMAT = "ballbeam-rig"
VERSION = 1

_BEAM_PX_KEYS = ("left_end_px", "pivot_px", "right_end_px")
_BEAM_PX_TOLERANCE = 0.5   # px; the file rounds to 1e-3 px, so only an edit can exceed this


#: keys that make a mapping a camera file (ROS camera_info), not a rig file
_CAMERA_KEYS = {"image_width", "image_height", "camera_matrix", "distortion_coefficients"}
#: bounds of the rig's values: a laboratory beam and a camera watching it; beyond them is a
#: unit slip (millimetres for metres, millivolts for volts) or a typo
MIN_BEAM_M, MAX_BEAM_M = 0.01, 20.0
MIN_BALL_RADIUS_M = 1e-4
MAX_VOLTS = 1000.0


def _check_keys(d: Any, where: str, known: set[str]) -> None:
    if not isinstance(d, dict):
        raise RigFileError(f"{where}: expected a mapping, got {type(d).__name__}")
    extra = set(d) - known
    if extra:
        raise RigFileError(f"{where}.{sorted(map(str, extra))[0]}: unknown key (known: {', '.join(sorted(known))})")


def _not_a_mapping(d: Any, what: str) -> RigFileError:
    """The error for a file whose YAML is not a mapping of keys (an empty file, a CSV, a list)."""
    if d is None:
        return RigFileError(f"the {what} is empty")
    return RigFileError(f"not a {what} (the file holds a {type(d).__name__}, not keys and values: "
                        "is it the right file?)")


def _beam_inside_image(rig: Rig) -> None:
    """Refuse a rig whose beam is nowhere in the image (nothing could ever be tracked)."""
    ends = beam_points_px(rig)
    w, h = rig.camera.width_px, rig.camera.height_px
    if not np.all(np.isfinite(ends)):
        raise RigFileError("plane.plane_from_image: the beam's image is not finite (the beam plane is edge-on "
                           "to the camera or behind it)")
    t = np.linspace(0.0, 1.0, 201)[:, None]
    pts = ends[0] + t * (ends[2] - ends[0])
    inside = (pts[:, 0] >= -0.5) & (pts[:, 0] <= w - 0.5) & (pts[:, 1] >= -0.5) & (pts[:, 1] <= h - 0.5)
    if not inside.any():
        (lx, ly), (rx, ry) = ends[0], ends[2]
        raise RigFileError(f"plane.plane_from_image: the beam's image (left end {lx:.0f},{ly:.0f}, right end "
                           f"{rx:.0f},{ry:.0f} px) lies outside the {w}x{h} image: nothing could be tracked")


def rig_to_dict(rig: Rig) -> dict:
    """The rig as a mapping in the file layout (version 1)."""
    plane: dict[str, Any] = {
        "source": rig.plane.source,
        "plane_from_image": [list(map(float, row)) for row in rig.plane.plane_from_image],
    }
    if rig.plane.rvec_cam_rig is not None:
        plane["rvec_cam_rig"] = list(map(float, rig.plane.rvec_cam_rig))
        plane["t_cam_rig_m"] = list(map(float, rig.plane.t_cam_rig_m))
    for key, px in zip(_BEAM_PX_KEYS, beam_points_px(rig)):
        plane[key] = [round(float(v), 3) for v in px]
    cam: Any = {"file": rig.camera_file} if rig.camera_file else rig.camera.to_ros_dict()
    d = rig.detection
    return {
        "format": FORMAT,
        "version": VERSION,
        "camera": cam,
        "beam": {
            "length_m": rig.beam.length_m,
            "pivot_from_left_m": rig.beam.pivot_from_left_m,
            "ball_centre_height_m": rig.beam.ball_centre_height_m,
            "ball_radius_m": rig.beam.ball_radius_m,
        },
        "plane": plane,
        "voltage": {
            "volts_at_left_V": rig.voltage.volts_at_left_V,
            "volts_at_right_V": rig.voltage.volts_at_right_V,
        },
        "detection": _detection_dict(d),
        "provenance": dict(rig.provenance),
    }


def _detection_dict(d: DetectionSettings) -> dict:
    out = {
        "polarity": d.polarity,
        "ball_radius_px": d.ball_radius_px,
        "min_circularity": d.min_circularity,
        "search_margin_px": d.search_margin_px,
        "beam_angle_source": d.beam_angle_source,
    }
    if d.ball_colour_bgr is not None:   # (absent: grey frames, or no colour model)
        out["ball_colour_bgr"] = [round(float(v), 1) for v in d.ball_colour_bgr]
        out["colour_tolerance"] = d.colour_tolerance
    if d.beam_edge_offset_px == d.beam_edge_offset_px:   # (absent: the strongest edge)
        out["beam_edge_offset_px"] = round(float(d.beam_edge_offset_px), 2)
    if d.silhouette_scale != 1.0:                        # (absent: the outline the radius gives)
        out["silhouette_scale"] = round(float(d.silhouette_scale), 4)
    return out


_TOP_KEYS = {"format", "version", "camera", "beam", "plane", "voltage", "detection", "provenance"}


def rig_from_dict(d: Any, base_dir: Path | None = None) -> Rig:
    """Validate a mapping in the file layout and build a :class:`Rig`.

    Raises
    ------
    RigFileError
        Naming the key that is missing, of the wrong type, unknown, or non-physical.
    """
    if not isinstance(d, dict):
        raise _not_a_mapping(d, "rig file")
    if "format" not in d and len(_CAMERA_KEYS & set(d)) >= 2:
        raise RigFileError("this is a camera file (ROS camera_info: image_width, camera_matrix, ...), not a rig "
                           "file: a rig file comes from `ballbeam calibrate beam --camera CAMERA.yaml ...`")
    fmt = require(d, "format", "rig")
    if fmt != FORMAT:
        raise RigFileError(f"format: expected {FORMAT!r}, got {fmt!r}" + (
            " (a track's metadata, not a rig file)" if fmt == "ballbeam-track" else ""))
    unknown = set(d) - _TOP_KEYS
    if unknown:
        raise RigFileError(f"{sorted(map(str, unknown))[0]}: unknown key (known: {', '.join(sorted(_TOP_KEYS))})")
    ver = require(d, "version", "rig")
    if isinstance(ver, str) and ver.strip() == str(VERSION):
        raise RigFileError(f"version: {ver!r} is a string; write version: {VERSION} (a number)")
    if isinstance(ver, bool) or not isinstance(ver, int) or ver != VERSION:
        raise RigFileError(f"version: unknown rig file version {ver!r} (this ballbeam reads version {VERSION}"
                           + ("; written by a newer ballbeam?" if isinstance(ver, int) and not isinstance(ver, bool)
                              and ver > VERSION else "") + ")")

    cam_d = require(d, "camera", "rig")
    camera_file = ""
    if isinstance(cam_d, dict) and "file" in cam_d:
        _check_keys(cam_d, "camera", {"file"})   # a reference, or the camera itself: not both
        if not isinstance(cam_d["file"], str) or not cam_d["file"]:
            raise RigFileError(f"camera.file: expected a file name, got {cam_d['file']!r}")
        camera_file = str(cam_d["file"])
        p = Path(camera_file)
        if not p.is_absolute() and base_dir is not None:
            p = base_dir / p
        if not p.exists():
            raise RigFileError(f"camera.file: {p} does not exist")
        try:
            camera = load_camera(p)
        except RigFileError as exc:
            raise RigFileError(f"camera.file: {exc}") from None
    else:
        camera = CameraModel.from_ros_dict(cam_d, "camera")

    b = require(d, "beam", "rig")
    _check_keys(b, "beam", {"length_m", "pivot_from_left_m", "ball_centre_height_m", "ball_radius_m"})
    length = require_number(b, "length_m", "beam", positive=True)
    if not MIN_BEAM_M <= length <= MAX_BEAM_M:
        raise RigFileError(f"beam.length_m: {length} m is not a laboratory beam (metres expected: {MIN_BEAM_M:g} .. "
                           f"{MAX_BEAM_M:g} m)")
    pivot = require_number(b, "pivot_from_left_m", "beam", nonnegative=True)
    if pivot > length:
        raise RigFileError(f"beam.pivot_from_left_m: {pivot} is beyond the beam length {length} "
                           f"(expected 0 .. {length} m)")
    beam = BeamGeometry(
        length_m=length,
        pivot_from_left_m=pivot,
        ball_centre_height_m=require_number(b, "ball_centre_height_m", "beam", lo=0.0, hi=length, unit="m"),
        ball_radius_m=require_number(b, "ball_radius_m", "beam", positive=True, lo=MIN_BALL_RADIUS_M, hi=length / 2,
                                     unit="m"),
    )

    p = require(d, "plane", "rig")
    _check_keys(p, "plane", {"source", "plane_from_image", "rvec_cam_rig", "t_cam_rig_m", *_BEAM_PX_KEYS})
    H = require_matrix(p, "plane_from_image", "plane", rows=3, cols=3)
    if abs(np.linalg.det(H)) < 1e-18:
        raise RigFileError("plane.plane_from_image: singular homography")
    rvec = tvec = None
    if "rvec_cam_rig" in p or "t_cam_rig_m" in p:
        rvec = tuple(require_list(p, "rvec_cam_rig", "plane", length=3))
        tvec = tuple(require_list(p, "t_cam_rig_m", "plane", length=3))
    plane = PlaneMap(
        plane_from_image=tuple(tuple(float(v) for v in row) for row in H),
        source=str(p.get("source", "unknown")),
        rvec_cam_rig=rvec,
        t_cam_rig_m=tvec,
    )

    rig_so_far = Rig(camera=camera, plane=plane, beam=beam)
    if rvec is not None:
        # the renderer draws through the pose, the vision maps through plane_from_image: an
        # edit of one of them alone would make the two disagree without a word
        try:
            from_pose = beam_points_px(replace(rig_so_far, plane=PlaneMap.from_pose(camera, rvec, tvec)))
        except np.linalg.LinAlgError:
            raise RigFileError("plane.rvec_cam_rig: the pose puts the beam plane edge-on to the camera") from None
        err = float(np.max(np.hypot(*(from_pose - beam_points_px(rig_so_far)).T)))
        if not err <= _BEAM_PX_TOLERANCE:
            raise RigFileError(
                f"plane.rvec_cam_rig: the pose (with plane.t_cam_rig_m) disagrees by {err:.1f} px with "
                "plane_from_image at the beam's ends; correct one of them or recalibrate")
    expected = None
    for key in _BEAM_PX_KEYS:
        if key in p:
            got = require_list(p, key, "plane", length=2)
            if expected is None:
                expected = beam_points_px(rig_so_far)
            err = float(np.hypot(*(got - expected[_BEAM_PX_KEYS.index(key)])))
            if err > _BEAM_PX_TOLERANCE:
                raise RigFileError(
                    f"plane.{key}: {got.tolist()} disagrees by {err:.1f} px with plane_from_image and the beam "
                    "geometry; these pixel points are written for reading only: remove them or recalibrate")

    _beam_inside_image(rig_so_far)

    v = require(d, "voltage", "rig")
    _check_keys(v, "voltage", {"volts_at_left_V", "volts_at_right_V"})
    voltage = VoltageMap(
        volts_at_left_V=require_number(v, "volts_at_left_V", "voltage", lo=-MAX_VOLTS, hi=MAX_VOLTS, unit="V"),
        volts_at_right_V=require_number(v, "volts_at_right_V", "voltage", lo=-MAX_VOLTS, hi=MAX_VOLTS, unit="V"),
    )
    if voltage.volts_at_left_V == voltage.volts_at_right_V:
        raise RigFileError("voltage.volts_at_right_V: must differ from volts_at_left_V")

    det = d.get("detection", {})
    _check_keys(det, "detection",
                {"polarity", "ball_radius_px", "min_circularity", "search_margin_px", "beam_angle_source",
                 "ball_colour_bgr", "colour_tolerance", "beam_edge_offset_px", "silhouette_scale"})
    dflt = DetectionSettings()
    colour = None
    if det.get("ball_colour_bgr") is not None:
        colour = tuple(float(v) for v in require_list(det, "ball_colour_bgr", "detection", length=3))
        if not all(0.0 <= v <= 255.0 for v in colour):
            raise RigFileError(f"detection.ball_colour_bgr: {list(colour)}: expected B, G, R in 0..255")
    w, h = camera.width_px, camera.height_px
    detection = DetectionSettings(
        polarity=require_choice(det, "polarity", "detection", ("bright", "dark"), dflt.polarity),
        # a ball wider than the image could never be seen whole
        ball_radius_px=require_number(det, "ball_radius_px", "detection", lo=0.0, hi=min(w, h) / 2,
                                      unit="px", default=dflt.ball_radius_px),
        min_circularity=require_number(det, "min_circularity", "detection", lo=0.0, hi=1.0,
                                       default=dflt.min_circularity),
        # how far from the beam's image the ball is searched: within the image (a huge margin
        # makes the search arrays huge: 1e9 px took 24 GB), and at least a pixel (the band
        # and the beam-angle profiles are sampled per pixel: below ~0.3 px they are empty)
        search_margin_px=require_number(det, "search_margin_px", "detection", lo=1.0, hi=float(max(w, h)),
                                        unit="px", default=dflt.search_margin_px),
        beam_angle_source=require_choice(det, "beam_angle_source", "detection",
                                         ("image", "encoder", "level"), dflt.beam_angle_source),
        ball_colour_bgr=colour,
        # (OpenCV's 8-bit Lab: a*, b* span 0..255)
        colour_tolerance=require_number(det, "colour_tolerance", "detection", positive=True, hi=128.0,
                                        default=dflt.colour_tolerance),
        # within the search band around the beam's image
        beam_edge_offset_px=require_number(det, "beam_edge_offset_px", "detection", lo=-float(max(w, h)),
                                           hi=float(max(w, h)), unit="px", default=dflt.beam_edge_offset_px),
        # an outline half or one and a half times the ball's is another object
        silhouette_scale=require_number(det, "silhouette_scale", "detection", lo=0.5, hi=1.5,
                                        default=dflt.silhouette_scale),
    )
    prov = d.get("provenance", {})
    if not isinstance(prov, dict):
        raise RigFileError("provenance: expected a mapping")
    return Rig(camera=camera, plane=plane, beam=beam, voltage=voltage, detection=detection,
               provenance=prov, camera_file=camera_file)


_HEADER = """\
# ballbeam rig file (format ballbeam-rig, version 1). Edit with care; ballbeam validates it.
# Rig frame: origin on the pivot axis in the plane of the ball's centre, X along the level beam
# to the right, Y up, Z towards the camera. Beam angle: positive when the right end is down.
# position = ball centre's distance from the beam's left end, metres.
# plane.plane_from_image: homography from undistorted pixels to rig (X, Y) in metres.
# plane.left_end_px / pivot_px / right_end_px: the level beam's axis in the image, for reading
#   (derived from plane_from_image; loading checks that they agree with it).
"""


class _Dumper(yaml.SafeDumper):
    """Mappings in block style (one key a line), lists of numbers inline: readable and diffable."""


def _represent_list(dumper: yaml.SafeDumper, data: list):
    flow = all(isinstance(v, (int, float, bool)) or v is None for v in data) or all(
        isinstance(v, list) and all(isinstance(e, (int, float)) for e in v) for v in data)
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=bool(data) and flow)


_Dumper.add_representer(list, _represent_list)


def _dump(d: dict) -> str:
    return yaml.dump(d, Dumper=_Dumper, sort_keys=False, default_flow_style=False, width=100)


def _read_yaml(path: Path, what: str) -> Any:
    """The YAML document in ``path``: ``FileNotFoundError`` when it is absent, ``RigFileError``
    naming the file when it is a folder, not text or not YAML."""
    if not path.exists():
        raise FileNotFoundError(f"{what} {path} does not exist")
    if not path.is_file():
        raise RigFileError(f"{path}: is not a file")
    try:
        return yaml.safe_load(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise RigFileError(f"{path}: not a text file (is it an image?)") from None
    except yaml.YAMLError as exc:
        raise RigFileError(f"{path}: not valid YAML: {exc}") from None


def save_rig(rig: Rig, path: str | Path) -> Path:
    """Write a rig file (YAML with a commented header). Returns the path.

    Raises
    ------
    RigFileError
        When the rig is one :func:`load_rig` would refuse (nothing is written).
    """
    path = Path(path)
    d = rig_to_dict(rig)
    try:   # never a file this package would refuse to read (the message names the key)
        rig_from_dict(yaml.safe_load(_dump(d)), base_dir=path.parent)
    except RigFileError as exc:
        raise RigFileError(f"{path}: not written: {exc}") from None
    text = _HEADER + _dump(d)
    write_text_atomic(path, text)     # never half a rig file, even on Ctrl-C or a full disk
    return path


def load_rig(path: str | Path) -> Rig:
    """Read and validate a rig file.

    Raises
    ------
    FileNotFoundError
        When the file does not exist.
    RigFileError
        When it is not valid; the message names the key.
    """
    path = Path(path)
    d = _read_yaml(path, "rig file")
    try:
        return rig_from_dict(d, base_dir=path.parent)
    except RigFileError as exc:
        raise RigFileError(f"{path}: {exc}") from None


def save_camera(camera: CameraModel, path: str | Path, extra: dict | None = None) -> Path:
    """Write a ROS camera_info style YAML file, plus ``extra`` blocks (provenance, report)."""
    path = Path(path)
    d = camera.to_ros_dict()
    if extra:
        d.update(extra)
    write_text_atomic(path, "# camera intrinsics (ROS camera_info layout) written by ballbeam\n" + _dump(d))
    return path


def load_camera(path: str | Path) -> CameraModel:
    """Read a ROS camera_info style YAML file; raises ``RigFileError`` naming the key."""
    path = Path(path)
    d = _read_yaml(path, "camera file")
    try:
        if not isinstance(d, dict):
            raise _not_a_mapping(d, "camera file")
        if d.get("format") == FORMAT:
            raise RigFileError("this is a rig file (format ballbeam-rig), not a camera file: give the camera file "
                               "written by `ballbeam calibrate camera` (ROS camera_info layout)")
        return CameraModel.from_ros_dict(d, "camera")
    except RigFileError as exc:
        raise RigFileError(f"{path}: {exc}") from None
