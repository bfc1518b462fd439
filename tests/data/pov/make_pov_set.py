#!/usr/bin/env python3
"""Regenerate the POV-Ray test set of the ballbeam package (images + exact truth).

An independent set of ray-traced frames of ball-and-beam rigs, for testing the package's vision
and calibration on images its own renderer did not make. This script does NOT import ballbeam:
the geometry, the camera model (OpenCV pinhole + plumb_bob distortion, applied after tracing) and
the truth are computed here from first principles with numpy and OpenCV only.

Conventions (the package's):

* pixels (x, y), origin at the CENTRE of pixel (0, 0);
* rig frame: origin on the pivot axis in the plane of the ball centre's path, X along the level
  beam to the right (as the camera sees it), Y up, Z towards the camera;
* beam angle alpha positive when the right end is down; position = distance of the ball centre
  from the beam's left end along the beam axis; with h = ball_centre_height_m (above the pivot
  axis, perpendicular to the beam) and x' = position - pivot_from_left_m the ball centre is
  X = x' cos(a) + h sin(a), Y = -x' sin(a) + h cos(a), Z = 0;
* camera pose rvec_cam_rig, t_cam_rig_m: p_cam = R p_rig + t, camera x right, y down, z forward.

Usage (needs povray on the PATH; one povray process at a time, niced)::

    python tests/data/pov/make_pov_set.py                 # everything, seed 2027
    python tests/data/pov/make_pov_set.py --only ivory_groove
    python tests/data/pov/make_pov_set.py --verify        # pixel-convention check renders
    python tests/data/pov/make_pov_set.py --truth-only    # rewrite truth files, no rendering
"""
from __future__ import annotations

import argparse
import csv
import datetime as _dt
import hashlib
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
import yaml

HERE = Path(__file__).resolve().parent
TEMPLATES = HERE / "templates"
DEFAULT_SEED = 2027
BOARD_THICKNESS_M = 0.004
CSV_FIELDS = ["file", "kind", "position_m", "beam_angle_rad", "ball_visible", "x_px", "y_px",
              "ellipse_x_px", "ellipse_y_px", "radius_px", "visible_fraction", "visible_x_px",
              "visible_y_px", "board_rvec", "board_tvec", "hand", "note"]


# ============================================================================================
# Camera: OpenCV pinhole + plumb_bob, and its POV-Ray statement
# ============================================================================================
@dataclass(frozen=True)
class Camera:
    """Intrinsics (pixels, origin at the centre of pixel (0, 0)) and pose (p_cam = R p_rig + t)."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    dist: tuple  # k1, k2, p1, p2, k3
    R: np.ndarray  # (3, 3) cam_from_rig
    t: np.ndarray  # (3,) metres

    @property
    def K(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def D(self) -> np.ndarray:
        return np.asarray(self.dist, dtype=np.float64)

    @property
    def rvec(self) -> np.ndarray:
        return cv2.Rodrigues(self.R)[0].ravel()

    @property
    def centre_rig(self) -> np.ndarray:
        return -self.R.T @ self.t

    @property
    def distorted(self) -> bool:
        return any(abs(v) > 0 for v in self.dist)

    def project(self, P_rig: np.ndarray) -> np.ndarray:
        """(N, 3) rig points -> (N, 2) distorted pixels (cv2.projectPoints)."""
        P = np.asarray(P_rig, np.float64).reshape(-1, 1, 3)
        img, _ = cv2.projectPoints(P, self.rvec, self.t, self.K, self.D)
        return img.reshape(-1, 2)

    def pixel_rays(self, xy_px: np.ndarray) -> np.ndarray:
        """(N, 2) distorted pixels -> (N, 3) ray directions in the rig frame (not normalised)."""
        n = undistort_normalised(np.asarray(xy_px, np.float64).reshape(-1, 2), self)
        d_cam = np.column_stack([n, np.ones(len(n))])
        return d_cam @ self.R  # (R^T d)^T


def distort_normalised(xy: np.ndarray, dist) -> np.ndarray:
    """OpenCV's plumb_bob forward model on normalised coordinates, (N, 2) -> (N, 2)."""
    k1, k2, p1, p2, k3 = dist
    x, y = xy[:, 0], xy[:, 1]
    r2 = x * x + y * y
    rad = 1 + r2 * (k1 + r2 * (k2 + r2 * k3))
    xd = x * rad + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
    yd = y * rad + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
    return np.column_stack([xd, yd])


def undistort_normalised(xy_px: np.ndarray, cam: Camera) -> np.ndarray:
    """Exact inverse of the forward model: distorted pixels -> ideal normalised coordinates.

    Fixed-point start (as cv2.undistortPoints) polished by Newton steps with a numerical
    Jacobian; asserts a forward residual below 1e-9 px so the remap and the truth agree.
    """
    xd = np.column_stack([(xy_px[:, 0] - cam.cx) / cam.fx, (xy_px[:, 1] - cam.cy) / cam.fy])
    if not cam.distorted:
        return xd
    x = xd.copy()
    for _ in range(20):  # fixed point: x = (xd - tangential(x)) / radial(x)
        f = distort_normalised(x, cam.dist)
        x = x + (xd - f)
    eps = 1e-7
    for _ in range(6):
        f = distort_normalised(x, cam.dist)
        r = xd - f
        fx = (distort_normalised(x + [eps, 0], cam.dist) - f) / eps
        fy = (distort_normalised(x + [0, eps], cam.dist) - f) / eps
        a, b, c, d = fx[:, 0], fy[:, 0], fx[:, 1], fy[:, 1]
        det = a * d - b * c
        x = x + np.column_stack([(d * r[:, 0] - b * r[:, 1]) / det, (-c * r[:, 0] + a * r[:, 1]) / det])
    res = np.abs(distort_normalised(x, cam.dist) - xd).max() * max(cam.fx, cam.fy)
    assert res < 1e-9, f"undistortion did not converge ({res:.2e} px)"
    return x


def camera_from_look(pos, target, roll_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """R (cam_from_rig) and t for a camera at ``pos`` looking at ``target`` (rig frame, Y up),
    rolled by ``roll_deg`` about its optical axis (positive: image content turns clockwise)."""
    pos, target = np.asarray(pos, float), np.asarray(target, float)
    z = target - pos
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    c, s = math.cos(math.radians(roll_deg)), math.sin(math.radians(roll_deg))
    x, y = c * x + s * y, -s * x + c * y
    R = np.vstack([x, y, z])
    return R, -R @ pos


def pov_camera(R: np.ndarray, C: np.ndarray, W: int, H: int, fx: float, fy: float,
               cx: float, cy: float) -> str:
    """POV-Ray perspective camera whose pixel (i, j) centre ray is the OpenCV ray of (i, j).

    POV-Ray shoots, for the image-plane point (u, v) in [-0.5, 0.5]^2 (u to the right, v up),
    the ray direction + u*right + v*up; pixel column i has its centre at u = (i + 0.5)/W - 0.5
    and row j at v = 0.5 - (j + 0.5)/H. With right = (W/fx) x_c, up = -(H/fy) y_c and
    direction = z_c + ((W/2 - 0.5 - cx)/fx) x_c + ((H/2 - 0.5 - cy)/fy) y_c the ray of pixel
    (i, j) is z_c + ((i - cx)/fx) x_c + ((j - cy)/fy) y_c: exactly OpenCV's pinhole.
    (x_c, y_c, z_c are the rows of R, the camera axes in the rig frame.)
    """
    xc, yc, zc = R[0], R[1], R[2]
    d = zc + ((W / 2 - 0.5 - cx) / fx) * xc + ((H / 2 - 0.5 - cy) / fy) * yc
    right = (W / fx) * xc
    up = -(H / fy) * yc
    return ("camera { perspective\n"
            f"  location {vec(C)}\n  direction {vec(d)}\n  right {vec(right)}\n  up {vec(up)}\n}}")


def vec(v) -> str:
    return "<" + ", ".join(f"{float(c):.10g}" for c in v) + ">"


# ============================================================================================
# Scene primitives (rig frame) with their POV-Ray statement and a ray caster for occlusion
# ============================================================================================
@dataclass
class Prim:
    """A primitive: 'box' (a=min, b=max, local), 'cyl' (a, b end centres, r), 'sph' (a, r),
    'plane' (a = normal, r = offset: normal . p = r). M: rig_from_local, rigid 4x4."""

    kind: str
    tex: str
    a: np.ndarray = None
    b: np.ndarray = None
    r: float = 0.0
    M: np.ndarray = field(default_factory=lambda: np.eye(4))
    extra: str = ""
    name: str = ""

    def pov(self) -> str:
        m = self.M
        mat = ("" if np.allclose(m, np.eye(4)) else
               " matrix <" + ", ".join(f"{v:.10g}" for v in
                                       [m[0, 0], m[1, 0], m[2, 0], m[0, 1], m[1, 1], m[2, 1],
                                        m[0, 2], m[1, 2], m[2, 2], m[0, 3], m[1, 3], m[2, 3]]) + ">")
        tex = self.tex if self.tex.lstrip().startswith("Chessboard") else f"texture {{ {self.tex} }}"
        if self.kind == "box":
            body = f"box {{ {vec(self.a)}, {vec(self.b)}"
        elif self.kind == "cyl":
            body = f"cylinder {{ {vec(self.a)}, {vec(self.b)}, {self.r:.10g}"
        elif self.kind == "sph":
            body = f"sphere {{ {vec(self.a)}, {self.r:.10g}"
        elif self.kind == "plane":
            body = f"plane {{ {vec(self.a)}, {self.r:.10g}"
        else:
            raise ValueError(self.kind)
        c = f"  // {self.name}\n" if self.name else ""
        return f"{c}{body} {tex}{mat} {self.extra} }}"

    def hit(self, O: np.ndarray, D: np.ndarray) -> np.ndarray:
        """Ray parameter of the first hit (> 1e-9) along O + s D for (N, 3) D, inf if none."""
        Rm, tm = self.M[:3, :3], self.M[:3, 3]
        o = Rm.T @ (O - tm)
        d = D @ Rm  # local directions, (N, 3)
        n = len(d)
        inf = np.full(n, np.inf)
        if self.kind == "box":
            with np.errstate(divide="ignore", invalid="ignore"):
                t1 = (self.a - o) / d
                t2 = (self.b - o) / d
            lo = np.where(np.isnan(t1), -np.inf, np.minimum(t1, t2))
            hi = np.where(np.isnan(t1), np.inf, np.maximum(t1, t2))
            # a zero direction component: inside the slab or not at all
            zero = d == 0
            inside = (o >= self.a) & (o <= self.b)
            lo = np.where(zero, np.where(inside, -np.inf, np.inf), lo)
            hi = np.where(zero, np.where(inside, np.inf, -np.inf), hi)
            tn, tf = lo.max(axis=1), hi.min(axis=1)
            ok = (tn <= tf) & (tf > 1e-9)
            return np.where(ok, np.maximum(tn, 0.0), inf)
        if self.kind == "sph":
            oc = o - self.a
            A = (d * d).sum(1)
            B = 2 * d @ oc
            Cc = oc @ oc - self.r ** 2
            disc = B * B - 4 * A * Cc
            sq = np.sqrt(np.maximum(disc, 0))
            t0 = (-B - sq) / (2 * A)
            t1 = (-B + sq) / (2 * A)
            t = np.where(t0 > 1e-9, t0, t1)
            return np.where((disc >= 0) & (t > 1e-9), t, inf)
        if self.kind == "plane":
            nrm = np.asarray(self.a, float)
            den = d @ nrm
            with np.errstate(divide="ignore", invalid="ignore"):
                t = (self.r - o @ nrm) / den
            return np.where((den != 0) & (t > 1e-9), t, inf)
        if self.kind == "cyl":
            p0, p1 = np.asarray(self.a, float), np.asarray(self.b, float)
            ax = p1 - p0
            L = np.linalg.norm(ax)
            ax = ax / L
            oc = o - p0
            dpar = d @ ax
            dperp = d - np.outer(dpar, ax)
            ocpar = oc @ ax
            ocperp = oc - ocpar * ax
            A = (dperp * dperp).sum(1)
            B = 2 * dperp @ ocperp
            Cc = ocperp @ ocperp - self.r ** 2
            disc = B * B - 4 * A * Cc
            sq = np.sqrt(np.maximum(disc, 0))
            best = inf.copy()
            with np.errstate(divide="ignore", invalid="ignore"):
                for t in ((-B - sq) / (2 * A), (-B + sq) / (2 * A)):
                    s = ocpar + t * dpar
                    ok = (disc >= 0) & (A > 0) & (t > 1e-9) & (s >= 0) & (s <= L)
                    best = np.where(ok & (t < best), t, best)
                for cpos in (0.0, L):  # end caps
                    t = (cpos - ocpar) / dpar
                    q = oc + t[:, None] * d - cpos * ax
                    qperp = q - np.outer(q @ ax, ax)
                    ok = (dpar != 0) & (t > 1e-9) & ((qperp * qperp).sum(1) <= self.r ** 2)
                    best = np.where(ok & (t < best), t, best)
            return best
        raise ValueError(self.kind)


def rigid(Rm: np.ndarray, t) -> np.ndarray:
    M = np.eye(4)
    M[:3, :3] = Rm
    M[:3, 3] = t
    return M


def beam_matrix(alpha: float) -> np.ndarray:
    """rig_from_beam for beam coordinates (u along the axis, w along the normal, z)."""
    c, s = math.cos(alpha), math.sin(alpha)
    return rigid(np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]]), [0, 0, 0])


def box(tex, lo, hi, M=None, name="", extra=""):
    return Prim("box", tex, np.asarray(lo, float), np.asarray(hi, float),
                M=np.eye(4) if M is None else M, name=name, extra=extra)


def cyl(tex, p0, p1, r, M=None, name="", extra=""):
    return Prim("cyl", tex, np.asarray(p0, float), np.asarray(p1, float), r,
                M=np.eye(4) if M is None else M, name=name, extra=extra)


def sph(tex, c, r, name="", extra=""):
    return Prim("sph", tex, np.asarray(c, float), None, r, name=name, extra=extra)


def plane(tex, n, d, name="", extra=""):
    return Prim("plane", tex, np.asarray(n, float), None, d, name=name, extra=extra)


# ============================================================================================
# Rigs
# ============================================================================================
@dataclass
class Rig:
    name: str
    title: str
    varies: str
    inc: str
    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    dist: tuple
    cam_pos: tuple
    cam_target: tuple
    cam_roll_deg: float
    length_m: float
    pivot_from_left_m: float
    ball_radius_m: float
    beam_kind: str            # groove | flat | rods | channel
    beam: dict                # dimensions, metres (see build_beam)
    lamps: list               # dicts: pos, rgb, fade_m, area (size_m, n) or None
    board: tuple              # inner corners cols, rows, square_m
    room: dict                # wall_z, table_y, table_front_z, wall/table textures etc.
    ball_look: str
    polarity: str
    n_board: int = 8
    n_track: int = 16
    n_sweep: int = 6
    sweep_position_frac: float = 0.62
    teach_fracs: tuple = (0.1, 0.3, 0.5, 0.7, 0.9)
    n_teach_tilt: int = 2
    noball_angles: tuple = (0.0, 0.1)
    board_depth_m: tuple = (0.45, 0.7)
    supersample: int = 2       # pinhole render scale for the distortion remap
    image_ext: str = "png"
    mono: bool = False         # a monochrome camera: 8-bit grey files (BT.601 luma of the render)
    clutter: bool = False
    hand_every: int = 0        # hand near the ball in every n-th track frame (0: never)
    hand_teach: tuple = ()     # teach indices with the hand
    aa: str = "+A0.05 +AM2 +R3"
    teach_tilt_range: tuple = (0.05, 0.15)   # |alpha| of the tilted teach frames, rad
    clutter_set: str = "desk"  # which clutter_objects (clutter=True): desk | colour_posters
    track_end_angles: bool = False  # track_02 / track_03 at alpha = +0.15 / -0.15 exactly
    colour_stats: bool = False  # rig_truth.yaml: hue, Lab chroma, wall contrast per teach frame
    jpeg_optimize: bool = False  # optimised Huffman tables: ~5 % smaller, the same decoded pixels

    # ---- derived --------------------------------------------------------------------------
    def camera(self) -> Camera:
        R, t = camera_from_look(self.cam_pos, self.cam_target, self.cam_roll_deg)
        return Camera(self.width, self.height, self.fx, self.fy, self.cx, self.cy,
                      tuple(self.dist), R, t)

    @property
    def u0(self) -> float:
        return -self.pivot_from_left_m

    @property
    def u1(self) -> float:
        return self.length_m - self.pivot_from_left_m

    @property
    def h(self) -> float:
        """Ball centre height above the pivot axis, from the beam's contact geometry."""
        b, r = self.beam, self.ball_radius_m
        if self.beam_kind == "groove":   # ball on the inner top edges of two rails
            return b["contact_w"] + math.sqrt(r * r - (b["groove_m"] / 2) ** 2)
        if self.beam_kind in ("flat", "channel"):   # ball on a flat face
            return b["contact_w"] + r
        if self.beam_kind == "rods":     # ball on two parallel rods (axes at w = rod_w)
            return b["rod_w"] + math.sqrt((r + b["rod_r"]) ** 2 - (b["rod_spacing_m"] / 2) ** 2)
        raise ValueError(self.beam_kind)

    @property
    def front_z(self) -> float:
        """Z of the beam's front face (what a pattern is held flat against)."""
        b = self.beam
        if self.beam_kind == "rods":
            return b["rod_spacing_m"] / 2 + b["rod_r"]
        if self.beam_kind == "channel":
            return b["inner_m"] / 2 + b["wall_t"]
        return b["depth_m"] / 2

    def ball_centre(self, position_m: float, alpha: float) -> np.ndarray:
        xp = position_m - self.pivot_from_left_m
        c, s = math.cos(alpha), math.sin(alpha)
        return np.array([xp * c + self.h * s, -xp * s + self.h * c, 0.0])


def build_beam(rig: Rig, alpha: float) -> list[Prim]:
    """The moving parts (beam coordinates u, w, z; pivot axis u = w = 0) and the static stand."""
    b, M = rig.beam, beam_matrix(alpha)
    u0, u1 = rig.u0, rig.u1
    P: list[Prim] = []
    k = rig.beam_kind
    if k == "groove":
        D, g, cw = b["depth_m"], b["groove_m"], b["contact_w"]
        rb = cw - b["rail_h"]                     # base top (groove floor)
        P.append(box("T_Beam", [u0, rb - b["base_t"], -D / 2], [u1, rb, D / 2], M, "beam base"))
        P.append(box("T_Rail", [u0, rb, g / 2], [u1, cw, D / 2], M, "front rail"))
        P.append(box("T_Rail", [u0, rb, -D / 2], [u1, cw, -g / 2], M, "back rail"))
        back, low = -D / 2, rb - b["base_t"]
    elif k == "flat":
        D, cw = b["depth_m"], b["contact_w"]
        P.append(box("T_Beam", [u0, cw - b["thick_m"], -D / 2], [u1, cw, D / 2], M, "beam"))
        low = cw - b["thick_m"]
        if low > 0.0:   # the pivot axis is below the beam: a bracket carries it
            P.append(box("T_Stand", [-0.03, -0.015, -D / 2 + 0.008], [0.03, low, D / 2 - 0.008],
                         M, "pivot bracket"))
            low = -0.015
        back = -D / 2
    elif k == "rods":
        s, rr, rw = b["rod_spacing_m"], b["rod_r"], b["rod_w"]
        for zz, nm in ((s / 2, "front rod"), (-s / 2, "back rod")):
            P.append(cyl("T_Rod", [u0, rw, zz], [u1, rw, zz], rr, M, nm))
        ez = s / 2 + rr + 0.008
        for lo_u, hi_u, nm in ((u0 - 0.022, u0, "left end block"), (u1, u1 + 0.022, "right end block")):
            P.append(box("T_EndBlock", [lo_u, rw - rr - 0.016, -ez], [hi_u, rw + rr + 0.003, ez], M, nm))
        P.append(box("T_EndBlock", [u0, rw - rr - 0.016, -0.008], [u1, rw - rr - 0.005, 0.008], M, "backbone"))
        P.append(box("T_EndBlock", [-0.02, -0.014, -s / 2 - rr], [0.02, rw - rr - 0.005, s / 2 + rr], M,
                     "pivot block"))
        back, low = -ez, -0.014
    elif k == "channel":
        wi, tw, tb, hw, cw = b["inner_m"], b["wall_t"], b["base_t"], b["wall_h"], b["contact_w"]
        zo = wi / 2 + tw
        P.append(box("T_Channel", [u0 - tw, cw - tb, -zo], [u1 + tw, cw, zo], M, "channel base"))
        P.append(box("T_Channel", [u0 - tw, cw, wi / 2], [u1 + tw, cw + hw, zo], M, "front wall"))
        P.append(box("T_Channel", [u0 - tw, cw, -zo], [u1 + tw, cw + hw, -wi / 2], M, "back wall"))
        P.append(box("T_Channel", [u0 - tw, cw, -wi / 2], [u0, cw + hw, wi / 2], M, "left end cap"))
        P.append(box("T_Channel", [u1, cw, -wi / 2], [u1 + tw, cw + hw, wi / 2], M, "right end cap"))
        P.append(box("T_Stand", [-0.025, -0.014, -zo + 0.004], [0.025, cw - tb, zo - 0.004], M, "pivot bracket"))
        back, low = -zo, -0.014
    else:
        raise ValueError(k)
    # static stand behind the beam: shaft, bearing block, post down to the table
    ty = rig.room["table_y"]
    P.append(cyl("T_Shaft", [0, 0, back + 0.001], [0, 0, back - 0.05], 0.006, name="pivot shaft"))
    P.append(box("T_Stand", [-0.022, -0.022, back - 0.06], [0.022, 0.022, back - 0.03], name="bearing block"))
    P.append(box("T_Stand", [-0.016, ty, back - 0.058], [0.016, -0.022, back - 0.032], name="post"))
    foot_back = max(back - 0.11, rig.room["wall_z"] + 0.005)
    P.append(box("T_Stand", [-0.09, ty, foot_back], [0.09, ty + 0.012, back + 0.01], name="stand foot"))
    return P


def build_room(rig: Rig) -> list[Prim]:
    r = rig.room
    P = [plane(r.get("wall_tex", "T_Wall"), [0, 0, 1], r["wall_z"], "wall"),
         box("T_Table", [-1.6, r["table_y"] - 0.03, r["wall_z"] - 0.01], [1.6, r["table_y"], r["table_front_z"]],
             name="table top"),
         plane("T_Floor", [0, 1, 0], r["table_y"] - 0.75, "floor")]
    if r.get("closed_room"):   # side walls, ceiling and the wall behind the camera (reflections)
        P += [plane("T_RoomLeft", [1, 0, 0], -1.3, "left wall"),
              plane("T_RoomRight", [-1, 0, 0], -1.3, "right wall"),
              plane("T_Ceiling", [0, -1, 0], -1.4, "ceiling"),
              plane("T_RoomBack", [0, 0, -1], -2.5, "wall behind the camera")]
    for p in r.get("extra", []):
        P.append(p)
    return P


def clutter_objects(rig: Rig) -> list[Prim]:
    """Static clutter behind the beam (rig with clutter=True)."""
    if rig.clutter_set == "colour_posters":
        return colour_clutter_objects(rig)
    ty, wz = rig.room["table_y"], rig.room["wall_z"]
    return [
        box("T_Cardboard", [-0.62, ty, wz + 0.03], [-0.40, ty + 0.16, wz + 0.19], name="cardboard box"),
        box("T_Book", [-0.36, ty, wz + 0.05], [-0.20, ty + 0.035, wz + 0.27], name="book"),
        box("T_Meter", [0.22, ty, -0.09], [0.30, ty + 0.045, -0.05], name="multimeter"),
        cyl("T_Can", [0.42, ty, wz + 0.12], [0.42, ty + 0.13, wz + 0.12], 0.038, name="tin can"),
        box("T_Cardboard", [0.58, ty, wz + 0.02], [0.78, ty + 0.24, wz + 0.16], name="second box"),
        box("T_Poster", [-0.55, 0.06, wz], [0.05, 0.42, wz + 0.002], name="printed poster"),
        box("T_Poster2", [0.25, 0.02, wz], [0.60, 0.30, wz + 0.002], name="printed sheet"),
        cyl("T_Cable", [-0.25, ty + 0.006, 0.05], [0.60, ty + 0.006, -0.02], 0.004, name="cable"),
    ]


def colour_clutter_objects(rig: Rig) -> list[Prim]:
    """Colourful clutter for a colour camera (clutter_set "colour_posters"): posters of other
    saturated hues behind the ball's path (hexagons in magenta / cyan / yellow, blue and orange
    stripes), greenish things that are NOT round (green and white stripes, a green box, a green
    binder standing on edge, a green cable), a red box, a yellow block and a blue tin."""
    ty, wz = rig.room["table_y"], rig.room["wall_z"]
    return [
        box("T_PosterHex", [-0.50, -0.19, wz], [-0.12, 0.15, wz + 0.002], name="hexagon poster"),
        box("T_PosterStripes", [0.02, -0.17, wz], [0.36, 0.13, wz + 0.002], name="striped poster"),
        box("T_PosterGreen", [0.42, -0.15, wz], [0.62, 0.09, wz + 0.002], name="green striped sheet"),
        box("T_RedBox", [0.14, ty, wz + 0.03], [0.34, ty + 0.17, wz + 0.19], name="red box"),
        box("T_GreenBox", [-0.68, ty, wz + 0.02], [-0.48, ty + 0.21, wz + 0.17], name="green box"),
        box("T_GreenBinder", [-0.31, ty, wz + 0.04], [-0.27, ty + 0.25, wz + 0.28], name="green binder"),
        box("T_Yellow", [0.50, ty, -0.11], [0.60, ty + 0.04, -0.05], name="yellow block"),
        cyl("T_BlueTin", [0.70, ty, wz + 0.10], [0.70, ty + 0.12, wz + 0.10], 0.04, name="blue tin"),
        cyl("T_GreenCable", [-0.50, ty + 0.0045, 0.05], [0.45, ty + 0.0045, -0.06], 0.0045,
            name="green cable"),
    ]


def hand_objects(rig: Rig, ball_c: np.ndarray, alpha: float, rng: np.random.Generator) -> list[Prim]:
    """A finger/stick (skin-coloured cylinder with a round tip) beside the ball, slightly in
    front of it: near it, and in some frames over part of its outline."""
    hr = 0.0105
    r = rig.ball_radius_m
    side = rng.choice([-1.0, 1.0])
    gap = rng.uniform(-0.014, 0.015)          # negative: the tip overlaps the ball's outline
    zoff = rng.uniform(0.004, 0.03)
    lift = rng.uniform(-0.1, 0.6) * r
    ax = np.array([math.cos(alpha), -math.sin(alpha), 0.0])
    nrm = np.array([math.sin(alpha), math.cos(alpha), 0.0])
    d = np.array([side * 0.35, 1.0, 0.55])
    d /= np.linalg.norm(d)
    for _ in range(200):   # move the finger forwards until it clears the ball by 1 mm
        tip = ball_c + side * (r + hr + gap) * ax + lift * nrm + [0, 0, zoff]
        s = np.clip((ball_c - tip) @ d, 0.0, 0.30)
        if np.linalg.norm(tip + s * d - ball_c) > r + hr + 0.001:
            break
        zoff += 0.001
    return [sph("T_Skin", tip, hr, "finger tip"),
            cyl("T_Skin", tip, tip + 0.30 * d, hr, name="finger")]


def board_objects(rig: Rig, M_rig_board: np.ndarray) -> list[Prim]:
    cols, rows, sq = rig.board
    m = sq + 0.7 * sq   # quiet zone: one square plus 0.7 square of white beyond the last squares
    lo = [-m, -m, 0.0]
    hi = [(cols - 1) * sq + m, (rows - 1) * sq + m, BOARD_THICKNESS_M]
    tex = f"Chessboard_Texture({cols}, {rows}, {sq}, <0.03, 0.03, 0.03>, <0.80, 0.80, 0.78>)"
    # the printed face is the box's z = 0 face: move the pattern origin to the first inner corner
    return [Prim("box", tex, np.array(lo), np.array(hi), M=M_rig_board, name="chessboard")]


def board_outline(rig: Rig) -> np.ndarray:
    """Corners of the printed pattern incl. quiet zone, board frame, (4, 3)."""
    cols, rows, sq = rig.board
    m = sq + 0.7 * sq
    return np.array([[-m, -m, 0], [(cols - 1) * sq + m, -m, 0],
                     [(cols - 1) * sq + m, (rows - 1) * sq + m, 0], [-m, (rows - 1) * sq + m, 0]])


def board_corners(rig: Rig) -> np.ndarray:
    """Inner corners in the board frame, OpenCV order (row-major, x fastest), (N, 3)."""
    cols, rows, sq = rig.board
    g = np.mgrid[0:rows, 0:cols]
    return np.column_stack([g[1].ravel() * sq, g[0].ravel() * sq, np.zeros(rows * cols)])


# --------------------------------------------------------------------------------------------
def _lamp(pos, rgb, fade=1.6, area=None):
    return {"pos": pos, "rgb": rgb, "fade_m": fade, "area": area}


def all_rigs() -> list[Rig]:
    rigs = [
        Rig(name="ivory_groove",
            title="ivory matte ping-pong ball in the groove of a dark beam, grey wall, one lamp",
            varies="bright matte ball; dark grooved beam (ball on two rail edges, bottom hidden by "
                   "the front rail); camera square to the beam; no distortion; one lamp, cast "
                   "shadows on the wall",
            inc="ivory_groove.inc", width=640, height=480, fx=620.0, fy=620.0, cx=318.6, cy=242.3,
            dist=(0.0, 0.0, 0.0, 0.0, 0.0),
            cam_pos=(0.01, 0.03, 1.10), cam_target=(0.01, 0.03, 0.0), cam_roll_deg=0.0,
            length_m=0.80, pivot_from_left_m=0.40, ball_radius_m=0.020, beam_kind="groove",
            beam={"depth_m": 0.040, "groove_m": 0.014, "rail_h": 0.006, "base_t": 0.024,
                  "contact_w": 0.018},
            lamps=[_lamp((-0.55, 0.85, 0.95), (1.35, 1.32, 1.25), 1.5)],
            board=(9, 6, 0.025),
            room={"wall_z": -0.20, "table_y": -0.26, "table_front_z": 0.12},
            ball_look="ivory/white matte ping-pong ball", polarity="bright",
            mono=True, noball_angles=(0.0, -0.13)),
        Rig(name="black_glossy",
            title="black glossy ball on a flat bright beam, bright wall, two lamps, camera above",
            varies="dark glossy ball with specular highlights on a bright flat beam (ball touching "
                   "the top face, fully visible); pivot axis 30 mm below the top face; camera 12 deg "
                   "above looking down; mild barrel distortion; two lamps, beam shadow on the wall; "
                   "fx != fy",
            inc="black_glossy.inc", width=640, height=480, fx=700.0, fy=701.2, cx=322.4, cy=236.8,
            dist=(-0.06, 0.02, 0.0, 0.0, 0.0),
            cam_pos=(0.03, 0.05 + 1.25 * math.sin(math.radians(12)), 1.25 * math.cos(math.radians(12))),
            cam_target=(0.03, 0.05, 0.0), cam_roll_deg=0.0,
            length_m=0.90, pivot_from_left_m=0.45, ball_radius_m=0.0225, beam_kind="flat",
            beam={"depth_m": 0.050, "thick_m": 0.018, "contact_w": 0.030},
            lamps=[_lamp((0.55, 0.85, 0.85), (1.1, 1.08, 1.02), 1.5),
                   _lamp((-0.95, 0.45, 0.75), (0.55, 0.57, 0.62), 1.5)],
            board=(8, 5, 0.030),
            room={"wall_z": -0.12, "table_y": -0.28, "table_front_z": 0.10},
            ball_look="black glossy ball, white specular highlights", polarity="dark",
            board_depth_m=(0.55, 0.8), mono=True),
        Rig(name="orange_rods",
            title="orange ball on two steel rods, beige wall, camera below and rolled",
            varies="coloured (orange) ball on two metallic rods (lower part hidden by the front rod); "
                   "pivot off-centre (0.30 of 0.70 m); camera 9 deg below looking up, rolled 3 deg; "
                   "tangential distortion; 720x540",
            inc="orange_rods.inc", width=720, height=540, fx=660.0, fy=660.0, cx=361.7, cy=268.1,
            dist=(-0.03, 0.01, 0.0004, -0.0003, 0.0),
            cam_pos=(0.06, -0.16, 1.02), cam_target=(0.06, 0.0, 0.0), cam_roll_deg=3.0,
            length_m=0.70, pivot_from_left_m=0.30, ball_radius_m=0.019, beam_kind="rods",
            beam={"rod_r": 0.005, "rod_spacing_m": 0.024, "rod_w": 0.010},
            lamps=[_lamp((0.25, 1.0, 0.8), (1.15, 1.1, 1.0), 1.6),
                   _lamp((-0.8, 0.2, 1.0), (0.45, 0.45, 0.5), 1.6)],
            board=(7, 5, 0.030),
            room={"wall_z": -0.25, "table_y": -0.24, "table_front_z": 0.10},
            ball_look="orange matte ball", polarity="bright", mono=True,
            noball_angles=(0.0, -0.11)),
        Rig(name="chrome_channel",
            title="chrome ball in an aluminium U-channel, yawed camera, strong barrel distortion",
            varies="reflective (chrome) ball partly hidden by the channel walls; camera yawed 25 deg "
                   "and 8 deg above; barrel distortion k1 = -0.2 (applied after tracing); closed "
                   "coloured room (reflections); small ball 16 mm",
            inc="chrome_channel.inc", width=640, height=480, fx=520.0, fy=520.0, cx=326.0, cy=239.0,
            dist=(-0.20, 0.05, 0.0, 0.0, 0.0),
            cam_pos=(0.75 * math.sin(math.radians(25)) * math.cos(math.radians(8)),
                     0.02 + 0.75 * math.sin(math.radians(8)),
                     0.75 * math.cos(math.radians(25)) * math.cos(math.radians(8))),
            cam_target=(0.0, 0.02, 0.0), cam_roll_deg=0.0,
            length_m=0.60, pivot_from_left_m=0.30, ball_radius_m=0.016, beam_kind="channel",
            beam={"inner_m": 0.036, "wall_t": 0.003, "base_t": 0.004, "wall_h": 0.014,
                  "contact_w": 0.016},
            lamps=[_lamp((0.1, 1.0, 0.45), (1.0, 1.0, 0.98), 1.4),
                   _lamp((-0.7, 0.4, 0.9), (0.5, 0.5, 0.55), 1.4)],
            board=(9, 6, 0.020),
            room={"wall_z": -0.30, "table_y": -0.22, "table_front_z": 0.12, "closed_room": True},
            ball_look="chrome (mirror) steel ball", polarity="mixed (reflective)",
            board_depth_m=(0.28, 0.45), mono=True, n_board=9,
            noball_angles=(0.0, 0.14)),
        Rig(name="green_clutter",
            title="green ball on a wooden beam, cluttered background, a finger near the ball",
            varies="green ball on a wooden flat beam (1.0 m, pivot off-centre 0.55 m, pivot axis "
                   "10 mm below the top face); clutter (boxes, can, book, posters with printed "
                   "patterns); a skin-coloured finger near / over the ball in some frames; camera "
                   "6 deg above, yawed 8 deg; distortion like the package's sample",
            inc="green_clutter.inc", width=640, height=480, fx=655.0, fy=655.0, cx=315.2, cy=244.9,
            dist=(-0.10, 0.08, 0.0003, 0.0002, 0.0),
            cam_pos=(0.05 - 1.45 * math.sin(math.radians(8)) * math.cos(math.radians(6)),
                     1.45 * math.sin(math.radians(6)),
                     1.45 * math.cos(math.radians(8)) * math.cos(math.radians(6))),
            cam_target=(0.05, 0.0, 0.0), cam_roll_deg=0.0,
            length_m=1.00, pivot_from_left_m=0.55, ball_radius_m=0.020, beam_kind="flat",
            beam={"depth_m": 0.045, "thick_m": 0.025, "contact_w": 0.010},
            lamps=[_lamp((0.4, 0.95, 1.0), (1.15, 1.05, 0.9), 1.7),
                   _lamp((-1.0, 0.6, 0.6), (0.5, 0.48, 0.45), 1.7)],
            board=(9, 6, 0.025),
            room={"wall_z": -0.32, "table_y": -0.25, "table_front_z": 0.14},
            ball_look="green matte ball", polarity="bright", clutter=True, mono=True,
            hand_every=4, hand_teach=(3,), board_depth_m=(0.5, 0.75),
            noball_angles=(0.0, 0.12)),
        Rig(name="red_large",
            title="red ball on a steel-grey grooved beam, 1280x960, strong lamp with soft shadows",
            varies="large image 1280x960, long focal length (1480 px); big red ball 25 mm; grooved "
                   "steel-grey beam with the pivot axis at the beam's bottom face; one strong lamp "
                   "with soft (area-light) shadows; camera 5 deg above, yawed 4 deg, rolled -1 deg; "
                   "no distortion",
            inc="red_large.inc", width=1280, height=960, fx=1480.0, fy=1480.0, cx=641.3, cy=477.9,
            dist=(0.0, 0.0, 0.0, 0.0, 0.0),
            cam_pos=(0.02 + 1.4 * math.sin(math.radians(4)) * math.cos(math.radians(5)),
                     0.03 + 1.4 * math.sin(math.radians(5)),
                     1.4 * math.cos(math.radians(4)) * math.cos(math.radians(5))),
            cam_target=(0.02, 0.03, 0.0), cam_roll_deg=-1.0,
            length_m=0.75, pivot_from_left_m=0.375, ball_radius_m=0.025, beam_kind="groove",
            beam={"depth_m": 0.050, "groove_m": 0.020, "rail_h": 0.008, "base_t": 0.020,
                  "contact_w": 0.028},
            lamps=[_lamp((-0.45, 0.9, 0.9), (1.7, 1.65, 1.55), 1.5, area=(0.25, 5))],
            board=(11, 8, 0.020),
            room={"wall_z": -0.18, "table_y": -0.24, "table_front_z": 0.12},
            ball_look="red matte ball (darker than the wall in grey, distinct in hue)",
            polarity="dark", image_ext="jpg",
            board_depth_m=(0.7, 1.0), aa="+A0.08 +AM2 +R2",
            noball_angles=(0.0, -0.09)),
        Rig(name="yellow_far",
            title="small yellow ball far away on a long light beam, dim low-contrast scene",
            varies="small ball (15 mm) far from the camera (2.2 m, about 7 px radius); long beam "
                   "1.0 m with the pivot at 0.60 m; low contrast (yellow ball, light-grey beam and "
                   "wall), dim warm light; 800x600, long lens, mild barrel distortion",
            inc="yellow_far.inc", width=800, height=600, fx=1050.0, fy=1050.0, cx=401.9, cy=297.2,
            dist=(-0.05, 0.0, 0.0, 0.0, 0.0),
            cam_pos=(0.10, 0.22, 2.2), cam_target=(0.10, 0.0, 0.0), cam_roll_deg=0.5,
            length_m=1.00, pivot_from_left_m=0.60, ball_radius_m=0.015, beam_kind="flat",
            beam={"depth_m": 0.030, "thick_m": 0.015, "contact_w": 0.015},
            lamps=[_lamp((0.6, 1.2, 1.4), (0.8, 0.7, 0.55), 2.0),
                   _lamp((-1.2, 0.8, 1.0), (0.3, 0.3, 0.3), 2.0)],
            board=(9, 6, 0.030),
            room={"wall_z": -0.22, "table_y": -0.30, "table_front_z": 0.12},
            ball_look="yellow matte ball, low contrast", polarity="bright",
            board_depth_m=(0.9, 1.3), mono=True, noball_angles=(0.0, -0.07)),
        # ---- colour cameras (JPEG q92), variants of orange_rods and green_clutter ------------
        # (appended: a rig's random stream is seeded by its index in this list)
        Rig(name="orange_rods_colour",
            title="orange ball on two steel rods, beige wall of nearly the same grey, colour camera",
            varies="colour camera (JPEG q92): an orange ball whose grey is within ~10-15 levels of "
                   "the beige wall behind it but whose hue differs strongly; glossy enough for a "
                   "lamp highlight; thicker rods (r 6 mm, 26 mm apart), 0.65 m with the pivot at "
                   "0.34 m; camera 7 deg above looking down, yawed 10 deg from the left, rolled "
                   "-2 deg; barrel + tangential distortion; 640x480",
            inc="orange_rods_colour.inc", width=640, height=480, fx=590.0, fy=590.0, cx=323.4,
            cy=236.9, dist=(-0.06, 0.03, -0.0003, 0.0004, 0.0),
            cam_pos=(0.03 - 0.95 * math.sin(math.radians(10)) * math.cos(math.radians(7)),
                     0.02 + 0.95 * math.sin(math.radians(7)),
                     0.95 * math.cos(math.radians(10)) * math.cos(math.radians(7))),
            cam_target=(0.03, 0.02, 0.0), cam_roll_deg=-2.0,
            length_m=0.65, pivot_from_left_m=0.34, ball_radius_m=0.020, beam_kind="rods",
            beam={"rod_r": 0.006, "rod_spacing_m": 0.026, "rod_w": 0.011},
            lamps=[_lamp((0.55, 0.75, 1.05), (1.25, 1.18, 1.05), 1.6),
                   _lamp((-0.95, 0.30, 0.85), (0.38, 0.40, 0.46), 1.6)],
            board=(8, 6, 0.025),
            room={"wall_z": -0.22, "table_y": -0.26, "table_front_z": 0.10},
            ball_look="orange matte ball with a lamp highlight (in grey barely darker than the "
                      "beige wall, distinct in hue)",
            polarity="dark", image_ext="jpg", colour_stats=True, teach_tilt_range=(0.08, 0.15),
            track_end_angles=True, jpeg_optimize=True, noball_angles=(0.0, 0.10)),
        Rig(name="green_clutter_colour",
            title="green ball on a wooden beam, colourful clutter behind, a finger near the ball, "
                  "colour camera",
            varies="colour camera (JPEG q92): green ball on a wooden flat beam (0.90 m, pivot at "
                   "0.40 m, pivot axis 12 mm below the top face) in front of posters of other "
                   "saturated hues, greenish things that are not round (striped sheet, box, "
                   "binder, cable), a red box; a skin-coloured finger near / over the ball in "
                   "some frames; camera 10 deg above, yawed 12 deg from the right, rolled 1.5 deg; "
                   "barrel + tangential distortion; 640x480",
            inc="green_clutter_colour.inc", width=640, height=480, fx=610.0, fy=610.0, cx=318.1,
            cy=241.7, dist=(-0.08, 0.05, -0.0002, 0.0003, 0.0),
            cam_pos=(0.05 + 1.2 * math.sin(math.radians(12)) * math.cos(math.radians(10)),
                     0.01 + 1.2 * math.sin(math.radians(10)),
                     1.2 * math.cos(math.radians(12)) * math.cos(math.radians(10))),
            cam_target=(0.05, 0.01, 0.0), cam_roll_deg=1.5,
            length_m=0.90, pivot_from_left_m=0.40, ball_radius_m=0.021, beam_kind="flat",
            beam={"depth_m": 0.040, "thick_m": 0.022, "contact_w": 0.012},
            lamps=[_lamp((-0.5, 1.0, 0.9), (1.15, 1.10, 1.0), 1.7),
                   _lamp((1.0, 0.4, 0.8), (0.45, 0.46, 0.52), 1.7)],
            board=(9, 6, 0.025),
            room={"wall_z": -0.30, "table_y": -0.26, "table_front_z": 0.13},
            ball_look="green matte ball among greenish and saturated clutter",
            polarity="dark", clutter=True, clutter_set="colour_posters", image_ext="jpg",
            colour_stats=True, hand_every=3, hand_teach=(3,), board_depth_m=(0.5, 0.75),
            teach_tilt_range=(0.08, 0.15), track_end_angles=True, jpeg_optimize=True,
            noball_angles=(0.0, -0.12)),
        # ---- appended in the second session: the classic lab rig ------------------------------
        Rig(name="steel_rods",
            title="polished steel ball on two steel rods, light wall, camera a little above",
            varies="reflective (polished steel) ball, fully visible on two rods (its lower part "
                   "behind the front rod), reflecting the wall, the table and the lamp; 25 mm "
                   "ball; 0.60 m beam, pivot at 0.30 m; camera 5 deg above, yawed 6 deg; mild "
                   "barrel distortion; one lamp and a dim fill; 640x480 mono",
            inc="steel_rods.inc", width=640, height=480, fx=690.0, fy=690.0, cx=321.5, cy=238.4,
            dist=(-0.05, 0.015, 0.0, 0.0, 0.0),
            cam_pos=(0.02 + 0.95 * math.sin(math.radians(6)) * math.cos(math.radians(5)),
                     0.01 + 0.95 * math.sin(math.radians(5)),
                     0.95 * math.cos(math.radians(6)) * math.cos(math.radians(5))),
            cam_target=(0.02, 0.01, 0.0), cam_roll_deg=0.0,
            length_m=0.60, pivot_from_left_m=0.30, ball_radius_m=0.0125, beam_kind="rods",
            beam={"rod_r": 0.004, "rod_spacing_m": 0.016, "rod_w": 0.008},
            lamps=[_lamp((0.3, 1.0, 0.9), (1.2, 1.18, 1.12), 1.6),
                   _lamp((-0.9, 0.3, 0.9), (0.35, 0.36, 0.40), 1.6)],
            board=(9, 6, 0.025),
            room={"wall_z": -0.22, "table_y": -0.24, "table_front_z": 0.10},
            ball_look="polished steel ball (reflects the room: darker than the wall in grey, a "
                      "bright lamp highlight)",
            polarity="mixed (reflective)", mono=True, noball_angles=(0.0, 0.12)),
        # ---- appended in the sixth session: two rigs made after the detector's last change, as
        # a holdout (their figures were measured before anything was changed for them) ---------
        Rig(name="white_sidelit",
            title="white ball on a black beam before a dark wall, one hard lamp low on the right",
            varies="bright matte ball on a black flat beam before a dark grey wall; one hard lamp "
                   "low on the right and no fill, so the ball's left half lies in its own shadow "
                   "near the wall's level (the outline shows on one side); camera 20 deg above "
                   "looking down, yawed -5 deg; pincushion distortion (k1 > 0); 640x480 mono",
            inc="white_sidelit.inc", width=640, height=480, fx=640.0, fy=640.0, cx=317.2, cy=243.5,
            dist=(0.05, -0.01, 0.0, 0.0, 0.0),
            cam_pos=(0.02 - 1.05 * math.sin(math.radians(-5)) * math.cos(math.radians(20)),
                     0.02 + 1.05 * math.sin(math.radians(20)),
                     1.05 * math.cos(math.radians(-5)) * math.cos(math.radians(20))),
            cam_target=(0.02, 0.02, 0.0), cam_roll_deg=0.0,
            length_m=0.80, pivot_from_left_m=0.40, ball_radius_m=0.020, beam_kind="flat",
            beam={"depth_m": 0.040, "thick_m": 0.020, "contact_w": 0.012},
            lamps=[_lamp((1.3, 0.35, 0.5), (1.9, 1.85, 1.75), 2.5)],
            board=(9, 6, 0.025),
            room={"wall_z": -0.20, "table_y": -0.26, "table_front_z": 0.12},
            ball_look="white matte ball lit from one side (its left half in shadow)",
            polarity="bright", mono=True, noball_angles=(0.0, -0.12)),
        Rig(name="blue_backlit_colour",
            title="blue ball on a light wooden beam, the wall behind brighter than the ball, colour",
            varies="colour camera (JPEG q92): a blue glossy ball on a light wooden beam (wood "
                   "grain) before a bright wall lit by a strong lamp behind and above the beam, a "
                   "weak fill from the camera's side; camera 12 deg below looking up, yawed 15 deg "
                   "from the right, rolled 4 deg; barrel distortion; 800x600",
            inc="blue_backlit_colour.inc", width=800, height=600, fx=760.0, fy=760.0, cx=402.7,
            cy=296.1, dist=(-0.08, 0.02, 0.0002, -0.0002, 0.0),
            cam_pos=(0.03 + 1.15 * math.sin(math.radians(15)) * math.cos(math.radians(-12)),
                     0.02 + 1.15 * math.sin(math.radians(-12)),
                     1.15 * math.cos(math.radians(15)) * math.cos(math.radians(-12))),
            cam_target=(0.03, 0.02, 0.0), cam_roll_deg=4.0,
            length_m=0.90, pivot_from_left_m=0.45, ball_radius_m=0.022, beam_kind="flat",
            beam={"depth_m": 0.045, "thick_m": 0.022, "contact_w": 0.012},
            lamps=[_lamp((0.1, 0.9, -0.15), (1.8, 1.75, 1.65), 1.8, area=(0.3, 4)),
                   _lamp((0.4, 0.1, 1.2), (0.35, 0.35, 0.38), 1.8)],
            board=(9, 6, 0.025),
            room={"wall_z": -0.28, "table_y": -0.26, "table_front_z": 0.12},
            ball_look="blue glossy ball, darker than the bright wall behind it",
            polarity="dark", image_ext="jpg", colour_stats=True, teach_tilt_range=(0.08, 0.15),
            track_end_angles=True, jpeg_optimize=True, noball_angles=(0.0, 0.11)),
        # ---- appended in the fourteenth session, a holdout like the two above: a camera far from
        # square to the beam and a wide-angle lens (measured before anything was changed for it)
        Rig(name="oblique_wide_colour",
            title="magenta ball on an aluminium beam seen 35 deg from the side, wide-angle lens, colour",
            varies="colour camera (JPEG q92), 960x540: a magenta rubber ball on a brushed "
                   "aluminium flat beam before a light wall; the camera 35 deg to the right of the "
                   "beam's normal and 22 deg above, 0.85 m from the pivot, so the beam's near end "
                   "is 0.65 m away and its far end 1.07 m (the ball 15 -> 9 px); a wide-angle lens "
                   "(85 deg across) with strong barrel distortion; a ceiling lamp and a fill",
            inc="oblique_wide_colour.inc", width=960, height=540, fx=525.0, fy=525.0, cx=481.1,
            cy=268.7, dist=(-0.28, 0.09, 0.0003, -0.0002, -0.012),
            cam_pos=(0.85 * math.sin(math.radians(35)) * math.cos(math.radians(22)),
                     0.03 + 0.85 * math.sin(math.radians(22)),
                     0.85 * math.cos(math.radians(35)) * math.cos(math.radians(22))),
            cam_target=(0.0, 0.03, 0.0), cam_roll_deg=0.0,
            length_m=0.80, pivot_from_left_m=0.40, ball_radius_m=0.019, beam_kind="flat",
            beam={"depth_m": 0.040, "thick_m": 0.020, "contact_w": 0.012},
            lamps=[_lamp((0.2, 1.1, 0.6), (1.5, 1.46, 1.38), 1.8),
                   _lamp((-1.0, 0.5, 0.9), (0.45, 0.46, 0.50), 1.8)],
            board=(9, 6, 0.035), board_depth_m=(0.38, 0.5),
            room={"wall_z": -0.30, "table_y": -0.26, "table_front_z": 0.14},
            ball_look="magenta matte rubber ball, darker than the wall in grey",
            polarity="dark", image_ext="jpg", colour_stats=True, teach_tilt_range=(0.08, 0.15),
            track_end_angles=True, jpeg_optimize=True, noball_angles=(0.0, -0.12),
            aa="+A0.1 +AM2 +R2"),
    ]
    return rigs


# ============================================================================================
# Frames
# ============================================================================================
@dataclass
class Frame:
    file: str
    kind: str
    alpha: float
    position_m: float | None     # None: no ball
    board_M: np.ndarray | None = None   # rig_from_board
    board_rt: tuple | None = None       # (rvec, tvec) cam_from_board
    hand_seed: int | None = None
    note: str = ""


def plan_frames(rig: Rig, seed: int) -> list[Frame]:
    rig_index = [r.name for r in all_rigs()].index(rig.name)
    rng = np.random.default_rng([seed, rig_index])
    cam = rig.camera()
    L, r = rig.length_m, rig.ball_radius_m
    lo_pos, hi_pos = r + 0.004, L - r - 0.004
    F: list[Frame] = []
    for i, M in enumerate(board_poses(rig, cam, rng)):
        Rcb = cam.R @ M[:3, :3]
        tcb = cam.R @ M[:3, 3] + cam.t
        F.append(Frame(f"board/board_{i:02d}.png", "board", 0.0, None, M,
                       (cv2.Rodrigues(Rcb)[0].ravel(), tcb), note="board view, level beam, no ball"))
    k = 0
    for fr in rig.teach_fracs:
        F.append(Frame(f"teach/teach_{k:02d}.png", "teach", 0.0, round(fr * L, 6),
                       hand_seed=int(rng.integers(1 << 30)) if k in rig.hand_teach else None,
                       note=f"level, ball at {fr:.0%} of the length"))
        k += 1
    for j in range(rig.n_teach_tilt):
        a = float(rng.uniform(*rig.teach_tilt_range)) * (1 if j % 2 == 0 else -1)
        pos = float(rng.uniform(0.25, 0.75)) * L
        F.append(Frame(f"teach/teach_{k:02d}.png", "teach", round(a, 6), round(pos, 6),
                       note="tilted"))
        k += 1
    sweep_pos = round(rig.sweep_position_frac * L, 6)
    angles = np.linspace(-0.15, 0.15, rig.n_sweep) + rng.uniform(-0.006, 0.006, rig.n_sweep)
    angles = np.clip(angles, -0.15, 0.15)
    for j, a in enumerate(angles):
        F.append(Frame(f"sweep/sweep_{j:02d}.png", "sweep", round(float(a), 6), sweep_pos,
                       note="ball held at a fixed position while the beam is swept"))
    for j in range(rig.n_track):
        if j == 0:
            pos = rng.uniform(lo_pos, lo_pos + 0.03 * L)
        elif j == 1:
            pos = rng.uniform(hi_pos - 0.03 * L, hi_pos)
        else:
            pos = rng.uniform(lo_pos, hi_pos)
        a = rng.uniform(-0.15, 0.15)
        if rig.track_end_angles and j in (2, 3):   # the angle range's ends, after the draw
            a = 0.15 if j == 2 else -0.15           # (same random stream as without)
        hs = int(rng.integers(1 << 30))
        hand = rig.hand_every and j % rig.hand_every == 1
        note = ("near an end" if j < 2 else
                "beam at the end of the angle range" if rig.track_end_angles and j in (2, 3) else "")
        F.append(Frame(f"track/track_{j:02d}.png", "track", round(float(a), 6), round(float(pos), 6),
                       hand_seed=hs if hand else None, note=note))
    for j, a in enumerate(rig.noball_angles):
        F.append(Frame(f"noball/noball_{j:02d}.png", "noball", float(a), None, note="no ball"))
    # a pattern held flat against the level beam's front face (plane-pose calibration)
    cols, rows, sq = rig.board
    Zs = rig.front_z + BOARD_THICKNESS_M
    X0 = -(cols - 1) * sq / 2 + 0.013
    Y0 = (rows - 1) * sq / 2 + rig.h - 0.011
    Mb = rigid(np.diag([1.0, -1.0, -1.0]), [X0, Y0, Zs])
    Rcb = cam.R @ Mb[:3, :3]
    tcb = cam.R @ Mb[:3, 3] + cam.t
    F.append(Frame("noball/board_on_beam.png", "noball", 0.0, None, Mb,
                   (cv2.Rodrigues(Rcb)[0].ravel(), tcb),
                   note=f"pattern flat on the level beam's front face; its surface is "
                        f"{Zs:.4f} m in front of the ball-centre plane"))
    # the beam tilted each way with the ball at its lower end, where a ball on a tilted beam
    # comes to rest (against an end stop: its position known); teach-in images that measure the
    # camera's tilt about the beam's axis, which tilted images near the pivot hardly do. Added
    # after the rest (tenth session) from their own random stream: every frame above unchanged
    rng_end = np.random.default_rng([seed, rig_index, 7])
    for j, sign in enumerate((1.0, -1.0)):
        a = sign * float(rng_end.uniform(0.08, 0.15))
        pos = hi_pos if a > 0 else lo_pos
        F.append(Frame(f"endstop/endstop_{j:02d}.png", "endstop", round(a, 6), round(pos, 6),
                       note="tilted, the ball at the lower end (as against an end stop)"))
    return F


def board_poses(rig: Rig, cam: Camera, rng: np.random.Generator) -> list[np.ndarray]:
    """Random chessboard poses (rig_from_board), spread over the image, all inside it."""
    out = []
    W, H = rig.width, rig.height
    # aim points: centre, the four quadrants and edges, then random
    aims = [(0.5, 0.5), (0.25, 0.27), (0.75, 0.27), (0.25, 0.73), (0.75, 0.73),
            (0.5, 0.22), (0.5, 0.78), (0.2, 0.5), (0.8, 0.5), (0.5, 0.5)]
    outline = board_outline(rig)
    cols, rows, sq = rig.board
    centre_b = np.array([(cols - 1) * sq / 2, (rows - 1) * sq / 2, 0.0])
    ty, tfz = rig.room["table_y"], rig.room["table_front_z"]
    for i in range(rig.n_board):
        ax, ay = aims[i % len(aims)]
        for attempt in range(4000):
            shrink = min(attempt / 4000, 0.6)
            depth = rng.uniform(*rig.board_depth_m)
            u = W * (ax + rng.uniform(-0.08, 0.08) * (1 - shrink)) - 0.5
            v = H * (ay + rng.uniform(-0.08, 0.08) * (1 - shrink)) - 0.5
            n = undistort_normalised(np.array([[u, v]]), cam)[0]
            c_cam = np.array([n[0], n[1], 1.0]) * depth
            # tilt towards the image edges plus random tilt; a few views rotated ~90 deg
            rx = rng.uniform(-35, 35) * (1 - shrink)
            ry = rng.uniform(-35, 35) * (1 - shrink)
            rz = rng.uniform(-15, 15) + (90.0 if i % 5 == 3 else 0.0)
            Rb = (cv2.Rodrigues(np.radians([rx, 0, 0]))[0] @ cv2.Rodrigues(np.radians([0, ry, 0]))[0]
                  @ cv2.Rodrigues(np.radians([0, 0, rz]))[0])
            t_cb = c_cam - Rb @ centre_b
            P_cam = outline @ Rb.T + t_cb
            if (P_cam[:, 2] < 0.15).any():
                continue
            # the printed face must face the camera
            if (Rb[:, 2] @ t_cb) <= 0.05 * np.linalg.norm(t_cb):
                continue
            M = rigid(cam.R.T @ Rb, cam.R.T @ (t_cb - cam.t))
            P_rig = outline @ M[:3, :3].T + M[:3, 3]
            full = np.vstack([P_rig, P_rig + M[:3, 2] * BOARD_THICKNESS_M])
            if not ((full[:, 2] > max(tfz, 0.06) + 0.01) | (full[:, 1] > ty + 0.01)).all():
                continue
            if (full[:, 2] < rig.front_z + 0.03).any():
                continue
            px = cam.project(P_rig)
            m = 6
            if ((px[:, 0] < m) | (px[:, 0] > W - 1 - m) | (px[:, 1] < m) | (px[:, 1] > H - 1 - m)).any():
                continue
            # inner-corner spacing at least 11 px everywhere
            cpx = cam.project(board_corners(rig) @ M[:3, :3].T + M[:3, 3]).reshape(rows, cols, 2)
            if min(np.linalg.norm(np.diff(cpx, axis=0), axis=2).min(),
                   np.linalg.norm(np.diff(cpx, axis=1), axis=2).min()) < 11:
                continue
            area = cv2.contourArea(px.astype(np.float32))
            if area < 0.18 * W * H:
                continue
            out.append(M)
            break
        else:
            raise RuntimeError(f"{rig.name}: no board pose for view {i}")
    return out


def frame_prims(rig: Rig, fr: Frame) -> list[Prim]:
    P = build_room(rig) + build_beam(rig, fr.alpha)
    if rig.clutter:
        P += clutter_objects(rig)
    if fr.position_m is not None:
        c = rig.ball_centre(fr.position_m, fr.alpha)
        P.append(sph("T_Ball", c, rig.ball_radius_m, "ball"))
        if fr.hand_seed is not None:
            P += hand_objects(rig, c, fr.alpha, np.random.default_rng(fr.hand_seed))
    if fr.board_M is not None:
        P += board_objects(rig, fr.board_M)
    return P


# ============================================================================================
# Truth
# ============================================================================================
def silhouette_truth(cam: Camera, c_rig: np.ndarray, r: float, n: int = 2048):
    """Projected centre, silhouette area centroid and mean radius, distorted pixels.

    The occluding contour is the circle where the tangent cone from the camera centre touches
    the sphere: centre C + (B - C)(1 - r^2/d^2), radius r sqrt(d^2 - r^2)/d, normal to B - C.
    Its n points are projected with the lens; the polygon's area centroid is the silhouette's
    centre and sqrt(area / pi) the mean apparent radius.
    """
    C = cam.centre_rig
    v = c_rig - C
    d = np.linalg.norm(v)
    e3 = v / d
    e1 = np.cross(e3, [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(e3, e1)
    q = C + v * (1 - r * r / (d * d))
    rho = r * math.sqrt(d * d - r * r) / d
    th = np.linspace(0, 2 * np.pi, n, endpoint=False)
    pts = q + rho * (np.outer(np.cos(th), e1) + np.outer(np.sin(th), e2))
    px = cam.project(pts)
    x, y = px[:, 0], px[:, 1]
    x1, y1 = np.roll(x, -1), np.roll(y, -1)
    cr = x * y1 - x1 * y
    A = cr.sum() / 2
    cxp = ((x + x1) * cr).sum() / (6 * A)
    cyp = ((y + y1) * cr).sum() / (6 * A)
    centre = cam.project(c_rig[None])[0]
    return centre, np.array([cxp, cyp]), math.sqrt(abs(A) / math.pi), px


def visibility(cam: Camera, prims: list[Prim], ball: Prim, contour_px: np.ndarray):
    """Share of the ball's silhouette (distorted image, inside the frame) not hidden by any other
    object, and the centroid of the visible part. Samples the silhouette's bounding box on a
    fine pixel grid and casts each sample's ray against every primitive."""
    lo = np.floor(contour_px.min(0)) - 1
    hi = np.ceil(contour_px.max(0)) + 1
    span = (hi - lo).max()
    step = max(span / 260.0, 0.02)
    xs = np.arange(lo[0], hi[0], step) + step / 2
    ys = np.arange(lo[1], hi[1], step) + step / 2
    gx, gy = np.meshgrid(xs, ys)
    pts = np.column_stack([gx.ravel(), gy.ravel()])
    D = cam.pixel_rays(pts)
    O = cam.centre_rig
    tb = ball.hit(O, D)
    on = np.isfinite(tb)
    pts, D, tb = pts[on], D[on], tb[on]
    inside = ((pts[:, 0] >= -0.5) & (pts[:, 0] <= cam.width - 0.5)
              & (pts[:, 1] >= -0.5) & (pts[:, 1] <= cam.height - 0.5))
    occl = np.zeros(len(pts), bool)
    for p in prims:
        if p is ball:
            continue
        occl |= p.hit(O, D) < tb
    vis = inside & ~occl
    frac = vis.sum() / max(len(pts), 1)
    vc = pts[vis].mean(0) if vis.any() else np.array([np.nan, np.nan])
    return float(frac), vc


def truth_row(rig: Rig, cam: Camera, fr: Frame, prims: list[Prim]) -> dict:
    row = {k: "" for k in CSV_FIELDS}
    row.update(file=fr.file, kind=fr.kind, beam_angle_rad=f"{fr.alpha:.6f}", ball_visible=0,
               hand=int(fr.hand_seed is not None), note=fr.note)
    if fr.board_rt is not None:
        row["board_rvec"] = " ".join(f"{v:.9f}" for v in fr.board_rt[0])
        row["board_tvec"] = " ".join(f"{v:.9f}" for v in fr.board_rt[1])
    if fr.position_m is None:
        return row
    c = rig.ball_centre(fr.position_m, fr.alpha)
    ctr, ell, rad, contour = silhouette_truth(cam, c, rig.ball_radius_m)
    ball = next(p for p in prims if p.name == "ball")
    frac, vc = visibility(cam, prims, ball, contour)
    inframe = 0 <= ctr[0] <= cam.width - 1 and 0 <= ctr[1] <= cam.height - 1
    row.update(position_m=f"{fr.position_m:.6f}", ball_visible=int(inframe and frac > 0),
               x_px=f"{ctr[0]:.6f}", y_px=f"{ctr[1]:.6f}", ellipse_x_px=f"{ell[0]:.6f}",
               ellipse_y_px=f"{ell[1]:.6f}", radius_px=f"{rad:.6f}", visible_fraction=f"{frac:.5f}",
               visible_x_px=f"{vc[0]:.5f}", visible_y_px=f"{vc[1]:.5f}")
    return row


# ============================================================================================
# Rendering
# ============================================================================================
def povray_version() -> str:
    try:
        out = subprocess.run(["povray", "--version"], capture_output=True, text=True).stderr
    except FileNotFoundError:
        return "povray not found"
    for line in out.splitlines():
        if line.startswith("POV-Ray"):
            return line.strip()
    return out.strip().splitlines()[0] if out.strip() else "unknown"


def lights_pov(rig: Rig) -> str:
    out = []
    for L in rig.lamps:
        s = f"light_source {{ {vec(L['pos'])} color rgb {vec(L['rgb'])}\n  fade_distance {L['fade_m']} fade_power 2"
        if L.get("area"):
            size, n = L["area"]
            s += (f"\n  area_light <{size}, 0, 0>, <0, 0, {size}>, {n}, {n} adaptive 1 circular orient")
        out.append(s + " }")
    return "\n".join(out)


def write_pov(path: Path, rig: Rig, prims: list[Prim], cam_stmt: str) -> None:
    tpl = (TEMPLATES / "frame.pov.in").read_text()
    objs = "\n".join(p.pov() for p in prims)
    path.write_text(tpl.replace("@RIG_INC@", rig.inc).replace("@CAMERA@", cam_stmt)
                    .replace("@LIGHTS@", lights_pov(rig)).replace("@OBJECTS@", objs))


def run_povray(workdir: Path, pov: str, out: str, W: int, H: int, aa: str,
               extra: tuple = ()) -> None:
    cmd = (["nice", "-n", "10", "povray", f"+I{pov}", f"+O{out}", f"+W{W}", f"+H{H}", "+FN8",
            "-D", "-J", "+Q9", "+WT1", "-V", "-GR", "-GS", "-GD"] + aa.split() + list(extra))
    p = subprocess.run(cmd, cwd=workdir, capture_output=True, text=True)
    if p.returncode != 0 or not (workdir / out).exists():
        raise RuntimeError(f"povray failed ({p.returncode}):\n{p.stderr[-3000:]}")


def render_image(rig: Rig, cam: Camera, prims: list[Prim], workdir: Path, tag: str,
                 aa: str | None = None, extra: tuple = (), linear: bool = False) -> np.ndarray:
    """Render the scene through the rig's camera: BGR uint8 (H, W, 3). ``linear``: the file
    POV-Ray writes is linear (File_Gamma=1.0), not sRGB."""
    aa = aa or rig.aa
    C = cam.centre_rig
    if not cam.distorted:
        write_pov(workdir / f"{tag}.pov", rig, prims,
                  pov_camera(cam.R, C, cam.width, cam.height, cam.fx, cam.fy, cam.cx, cam.cy))
        run_povray(workdir, f"{tag}.pov", f"{tag}.png", cam.width, cam.height, aa, extra)
        return cv2.imread(str(workdir / f"{tag}.png"), cv2.IMREAD_UNCHANGED)
    maps, (Wp, Hp, fxp, fyp, cxp, cyp) = distortion_maps(cam, rig.supersample)
    write_pov(workdir / f"{tag}.pov", rig, prims, pov_camera(cam.R, C, Wp, Hp, fxp, fyp, cxp, cyp))
    run_povray(workdir, f"{tag}.pov", f"{tag}.png", Wp, Hp, aa, extra)
    pin = cv2.imread(str(workdir / f"{tag}.png"), cv2.IMREAD_UNCHANGED)
    return apply_distortion(pin, maps, cam, rig.supersample, linear)


_MAPS: dict = {}


def distortion_maps(cam: Camera, s: int):
    """Where each (supersampled) output pixel comes from in a wider undistorted render.

    Output sub-pixel k (of s per pixel) has the centre x = (k + 0.5)/s - 0.5 in output pixels.
    It is undistorted exactly (undistort_normalised) to the ideal pixel x_u = fx x_n + cx; the
    pinhole render covers all of them plus a margin, has the same focal length times s and the
    principal point cx_p = s (cx - ox + 0.5) - 0.5 (ox: the render's first column in output
    pixels), so x_u sits at s (x_u - ox + 0.5) - 0.5 in it.
    """
    key = (cam.width, cam.height, cam.fx, cam.fy, cam.cx, cam.cy, cam.dist, s)
    if key in _MAPS:
        return _MAPS[key]
    W, H = cam.width, cam.height
    ks = (np.arange(W * s) + 0.5) / s - 0.5
    ls = (np.arange(H * s) + 0.5) / s - 0.5
    gx, gy = np.meshgrid(ks, ls)
    n = undistort_normalised(np.column_stack([gx.ravel(), gy.ravel()]), cam)
    xu = cam.fx * n[:, 0] + cam.cx
    yu = cam.fy * n[:, 1] + cam.cy
    m = 4
    ox, oy = math.floor(xu.min()) - m, math.floor(yu.min()) - m
    Wp = (math.ceil(xu.max()) + m - ox + 1) * s
    Hp = (math.ceil(yu.max()) + m - oy + 1) * s
    mx = (s * (xu - ox + 0.5) - 0.5).reshape(H * s, W * s).astype(np.float32)
    my = (s * (yu - oy + 0.5) - 0.5).reshape(H * s, W * s).astype(np.float32)
    cxp, cyp = s * (cam.cx - ox + 0.5) - 0.5, s * (cam.cy - oy + 0.5) - 0.5
    res = ((mx, my), (Wp, Hp, s * cam.fx, s * cam.fy, cxp, cyp))
    _MAPS[key] = res
    return res


def apply_distortion(pin: np.ndarray, maps, cam: Camera, s: int, linear: bool = False) -> np.ndarray:
    """Bilinear remap of the pinhole render (in linear light) to the supersampled distorted grid,
    then an s x s box average down to the output pixels (uint8 in, uint8 out)."""
    mx, my = maps
    f = pin.astype(np.float32) / 255.0
    lin = f if linear else srgb_to_linear(f)
    big = cv2.remap(lin, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    small = cv2.resize(big, (cam.width, cam.height), interpolation=cv2.INTER_AREA)
    out = small if linear else linear_to_srgb(small)
    return np.clip(np.round(out * 255.0), 0, 255).astype(np.uint8)


def srgb_to_linear(v):
    return np.where(v <= 0.04045, v / 12.92, ((v + 0.055) / 1.055) ** 2.4)


def linear_to_srgb(v):
    v = np.clip(v, 0, 1)
    return np.where(v <= 0.0031308, v * 12.92, 1.055 * v ** (1 / 2.4) - 0.055)


# ============================================================================================
# Driver
# ============================================================================================
def fmt_list(a, nd=9):
    return [float(round(float(v), nd)) for v in np.ravel(a)]


def measure_appearance(rig: Rig, cam: Camera, img: np.ndarray, row: dict) -> dict:
    """Rough rendered colours: ball core (BGR median) and the ring around it."""
    ex, ey, rad = float(row["ellipse_x_px"]), float(row["ellipse_y_px"]), float(row["radius_px"])
    yy, xx = np.mgrid[:img.shape[0], :img.shape[1]]
    d = np.hypot(xx - ex, yy - ey)
    core = img[(d < 0.55 * rad) & (yy < ey + 0.2 * rad)]
    ring = img[(d > 1.5 * rad) & (d < 2.5 * rad)]
    b = np.median(core, axis=0)
    g = np.median(ring, axis=0)
    grey = lambda c: 0.114 * c[0] + 0.587 * c[1] + 0.299 * c[2]
    return {"ball_bgr_median": [int(v) for v in b], "surroundings_bgr_median": [int(v) for v in g],
            "ball_grey_minus_surroundings": round(float(grey(b) - grey(g)), 1),
            "measured_on": row["file"] + " (colour render, before any mono conversion; core: "
                           "within 0.55 radius of the centre; surroundings: ring 1.5-2.5 radii)"}


def colour_appearance(img: np.ndarray, row: dict) -> dict:
    """Colour figures of one frame (rig.colour_stats): hue and saturation (OpenCV HSV of the
    median BGR; hue in degrees), the CIE Lab chroma distance (OpenCV 8-bit a*, b* units, the
    package's vision.appearance units) between the ball core and the ring around it, and the
    grey contrast against the upper half of the ring alone (the wall or poster right above the
    ball, without the beam and the rods below it). Regions as measure_appearance."""
    ex, ey, rad = float(row["ellipse_x_px"]), float(row["ellipse_y_px"]), float(row["radius_px"])
    yy, xx = np.mgrid[:img.shape[0], :img.shape[1]]
    d = np.hypot(xx - ex, yy - ey)
    core_m = (d < 0.55 * rad) & (yy < ey + 0.2 * rad)
    ring_m = (d > 1.5 * rad) & (d < 2.5 * rad)
    above_m = ring_m & (yy < ey - 0.5 * rad)
    lab = cv2.cvtColor(img, cv2.COLOR_BGR2LAB).astype(np.float64)
    regions = (("ball", core_m), ("ring", ring_m), ("above", above_m))
    med = {k: np.median(img[m], axis=0) for k, m in regions}
    ab = {k: np.median(lab[m][:, 1:], axis=0) for k, m in regions}
    grey = lambda c: 0.114 * c[0] + 0.587 * c[1] + 0.299 * c[2]
    hsv = lambda c: cv2.cvtColor(np.uint8([[np.round(c)]]), cv2.COLOR_BGR2HSV)[0, 0]
    hb, hr, ha = hsv(med["ball"]), hsv(med["ring"]), hsv(med["above"])
    return {"file": row["file"],
            "ball_bgr_median": [int(v) for v in med["ball"]],
            "wall_above_bgr_median": [int(v) for v in med["above"]],
            "ball_grey_minus_surroundings": round(float(grey(med["ball"]) - grey(med["ring"])), 1),
            "ball_grey_minus_wall_above": round(float(grey(med["ball"]) - grey(med["above"])), 1),
            "ball_hue_deg": 2 * int(hb[0]), "ball_saturation": int(hb[1]),
            "surroundings_hue_deg": 2 * int(hr[0]), "surroundings_saturation": int(hr[1]),
            "wall_above_hue_deg": 2 * int(ha[0]), "wall_above_saturation": int(ha[1]),
            "chroma_distance_lab_surroundings": round(float(np.hypot(*(ab["ball"] - ab["ring"]))), 1),
            "chroma_distance_lab_wall_above": round(float(np.hypot(*(ab["ball"] - ab["above"]))), 1)}


def colour_summary(frames: list[dict]) -> dict:
    """The colour figures of the teach frames without a finger: per frame and their range."""
    def span(k):
        v = [f[k] for f in frames]
        return [min(v), max(v)]
    return {"colour_figures_means": "OpenCV HSV of the median BGR (hue in degrees 0-360, "
                                    "saturation 0-255); chroma distance in OpenCV 8-bit Lab a*, b* "
                                    "units; wall_above: the upper half of the 1.5-2.5 radii ring",
            "colour_range_over_teach": {k: span(k) for k in
                                        ("ball_grey_minus_surroundings", "ball_grey_minus_wall_above",
                                         "ball_hue_deg", "surroundings_hue_deg", "wall_above_hue_deg",
                                         "chroma_distance_lab_surroundings",
                                         "chroma_distance_lab_wall_above")},
            "colour_per_teach_frame": frames}


def polarity(rig: Rig, appearance: dict) -> str:
    """bright/dark from the measured grey difference; the reflective ball stays 'mixed'."""
    if rig.polarity.startswith("mixed") or "ball_grey_minus_surroundings" not in appearance:
        return rig.polarity
    return "bright" if appearance["ball_grey_minus_surroundings"] > 0 else "dark"


def rig_yaml(rig: Rig, cam: Camera, seed: int, command: str, appearance: dict, n_images: dict) -> dict:
    cols, rows, sq = rig.board
    b = rig.beam
    beam = {"kind": rig.beam_kind, "length_m": rig.length_m, "pivot_from_left_m": rig.pivot_from_left_m,
            "ball_radius_m": rig.ball_radius_m, "ball_centre_height_m": round(rig.h, 9),
            "front_face_z_m": round(rig.front_z, 6)}
    if rig.beam_kind == "groove":
        beam.update(beam_thickness_m=round(b["base_t"] + b["rail_h"], 6), beam_depth_m=b["depth_m"],
                    groove_width_m=b["groove_m"], rail_height_m=b["rail_h"],
                    contact_line_above_pivot_m=b["contact_w"],
                    pivot_axis_below_beam_top_m=b["contact_w"],
                    note="ball rests on the two rails' inner top edges; the front rail hides its bottom")
    elif rig.beam_kind == "flat":
        beam.update(beam_thickness_m=b["thick_m"], beam_depth_m=b["depth_m"],
                    contact_line_above_pivot_m=b["contact_w"],
                    pivot_axis_below_beam_top_m=b["contact_w"],
                    note="ball touches the flat top face")
    elif rig.beam_kind == "rods":
        beam.update(rod_radius_m=b["rod_r"], rod_spacing_m=b["rod_spacing_m"],
                    rod_axes_above_pivot_m=b["rod_w"], beam_thickness_m=2 * b["rod_r"],
                    note="rod_spacing_m is centre to centre, in Z (front rod at Z = +spacing/2); "
                         "end blocks beyond both ends; the front rod hides the ball's bottom")
    elif rig.beam_kind == "channel":
        beam.update(channel_inner_width_m=b["inner_m"], channel_wall_thickness_m=b["wall_t"],
                    channel_base_thickness_m=b["base_t"], channel_wall_height_m=b["wall_h"],
                    beam_thickness_m=b["base_t"] + b["wall_h"],
                    contact_line_above_pivot_m=b["contact_w"],
                    note="ball rolls on the channel floor; the front wall hides its lower part")
    lvl = cam.project(np.array([[rig.u0, 0, 0], [0, 0, 0], [rig.u1, 0, 0]]))
    path = cam.project(np.array([[rig.u0, rig.h, 0], [0, rig.h, 0], [rig.u1, rig.h, 0]]))
    return {
        "format": "ballbeam-pov-truth", "version": 1,
        "rig": rig.name, "title": rig.title, "varies": rig.varies,
        "camera": {"image_width": rig.width, "image_height": rig.height,
                   "camera_matrix": [fmt_list(r) for r in cam.K],
                   "distortion_model": "plumb_bob",
                   "dist_coeffs": fmt_list(cam.D),
                   "rvec_cam_rig": fmt_list(cam.rvec), "t_cam_rig_m": fmt_list(cam.t),
                   "camera_centre_rig_m": fmt_list(cam.centre_rig, 6),
                   "placed_by": {"position_rig_m": fmt_list(rig.cam_pos, 6),
                                 "looks_at_rig_m": fmt_list(rig.cam_target, 6),
                                 "roll_deg": rig.cam_roll_deg},
                   "distortion_applied": ("after tracing: wider pinhole render at %dx, exact inverse "
                                          "of the plumb_bob model, bilinear remap in linear light, "
                                          "%dx%d box average" % (rig.supersample, rig.supersample,
                                                                 rig.supersample))
                   if cam.distorted else "none (rendered directly)"},
        "beam": beam,
        "level_beam_px": {"axis_left_end_px": fmt_list(lvl[0], 4), "pivot_px": fmt_list(lvl[1], 4),
                          "axis_right_end_px": fmt_list(lvl[2], 4),
                          "ball_path_left_end_px": fmt_list(path[0], 4),
                          "ball_path_pivot_px": fmt_list(path[1], 4),
                          "ball_path_right_end_px": fmt_list(path[2], 4)},
        "board": {"pattern": "chessboard", "inner_corners_cols_x_rows": f"{cols}x{rows}",
                  "square_m": sq, "quiet_zone_m": round(0.7 * sq, 6), "thickness_m": BOARD_THICKNESS_M,
                  "frame": "origin at the first inner corner, x along the columns, y along the rows, "
                           "z into the board; object points (i*square, j*square, 0) row-major; "
                           "board_rvec/board_tvec in truth.csv: p_cam = R p_board + t",
                  "board_on_beam_plane_offset_m": round(rig.front_z + BOARD_THICKNESS_M, 6)},
        "ball": {"look": rig.ball_look, "polarity": polarity(rig, appearance),
                 "polarity_means": "in the grey image, relative to what surrounds the ball "
                                   "(measured: ball_grey_minus_surroundings)",
                 "radius_m": rig.ball_radius_m, **appearance},
        "lamps": [{"position_rig_m": list(L["pos"]), "rgb_linear": list(L["rgb"]),
                   "fade_distance_m": L["fade_m"], "fade_power": 2,
                   "soft_shadow_area_m": L["area"][0] if L.get("area") else None} for L in rig.lamps],
        "room": {k: v for k, v in rig.room.items() if k != "extra"},
        "clutter": rig.clutter, "hand_in_some_frames": bool(rig.hand_every or rig.hand_teach),
        "images": n_images,
        "image_format": rig.image_ext + (" quality 92" if rig.image_ext == "jpg" else "")
                        + (", 8-bit grey (monochrome camera: BT.601 luma of the sRGB render)"
                           if rig.mono else ", 8-bit BGR colour"),
        "provenance": {"tool": "tests/data/pov/make_pov_set.py", "povray": povray_version(),
                       "date_utc": _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat(),
                       "command": command, "seed": seed,
                       "antialiasing": rig.aa + " -J +Q9",
                       "script_sha256": hashlib.sha256(Path(__file__).read_bytes()).hexdigest()[:16],
                       "opencv": cv2.__version__, "numpy": np.__version__},
    }


class _Dumper(yaml.SafeDumper):
    """Block-style mappings, flow-style lists of numbers (one matrix row per line)."""


def _represent_list(dumper, data):
    flow = all(not isinstance(v, (list, dict)) for v in data)
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow)


_Dumper.add_representer(list, _represent_list)


def check_in_view(rig: Rig, cam: Camera) -> None:
    for a in (-0.15, 0.0, 0.15):
        P = (beam_matrix(a)[:3, :3] @ np.array([[rig.u0, 0, 0], [rig.u1, 0, 0],
                                                 [rig.u0, rig.h + rig.ball_radius_m, 0],
                                                 [rig.u1, rig.h + rig.ball_radius_m, 0]]).T).T
        px = cam.project(P)
        if ((px < 5) | (px > [rig.width - 6, rig.height - 6])).any():
            raise RuntimeError(f"{rig.name}: the beam leaves the image at alpha {a}: {px}")


def make_rig(rig: Rig, seed: int, command: str, render: bool, keep_pov: bool, kinds: tuple = ()) -> None:
    """Render a rig's frames (``kinds``: only the frames of these kinds, the others' images
    kept; their truth rows are rewritten all the same) and write its truth files."""
    cam = rig.camera()
    check_in_view(rig, cam)
    out = HERE / rig.name
    frames = plan_frames(rig, seed)
    rows = []
    t_all = time.time()
    appearance = {}
    colour_frames: list[dict] = []
    subs = kinds or ("board", "teach", "sweep", "track", "noball", "endstop")
    if render:   # no stale images from an earlier plan
        for sub in subs:
            for f in (out / sub).glob("*.*"):
                if f.suffix in (".png", ".jpg", ".pov"):
                    f.unlink()
    with tempfile.TemporaryDirectory(prefix=f"pov_{rig.name}_") as td:
        wd = Path(td)
        for f in TEMPLATES.glob("*.inc"):
            shutil.copy(f, wd / f.name)
        for i, fr in enumerate(frames):
            fr.file = fr.file.replace(".png", "." + rig.image_ext)
            prims = frame_prims(rig, fr)
            row = truth_row(rig, cam, fr, prims)
            rows.append(row)
            dst = out / fr.file
            if render and fr.kind in subs:
                t0 = time.time()
                img = render_image(rig, cam, prims, wd, "frame")
                if fr.kind == "teach" and not appearance and row["ball_visible"] == 1:
                    appearance = measure_appearance(rig, cam, img, row)
                if (rig.colour_stats and fr.kind == "teach" and row["ball_visible"] == 1
                        and fr.hand_seed is None):
                    colour_frames.append(colour_appearance(img, row))
                if rig.mono:
                    img = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
                dst.parent.mkdir(parents=True, exist_ok=True)
                if rig.image_ext == "png":
                    cv2.imwrite(str(dst), img, [cv2.IMWRITE_PNG_COMPRESSION, 9])
                else:
                    cv2.imwrite(str(dst), img, [cv2.IMWRITE_JPEG_QUALITY, 92]
                                + ([cv2.IMWRITE_JPEG_OPTIMIZE, 1] if rig.jpeg_optimize else []))
                if keep_pov:
                    shutil.copy(wd / "frame.pov", dst.with_suffix(".pov"))
                print(f"[{rig.name}] {i + 1:2d}/{len(frames)} {fr.file:28s} {time.time() - t0:5.1f} s "
                      f"{dst.stat().st_size / 1024:6.1f} KiB", flush=True)
    if not appearance and (out / "rig_truth.yaml").exists():   # --truth-only: keep the measurement
        old = yaml.safe_load((out / "rig_truth.yaml").read_text()).get("ball", {})
        appearance = {k: v for k, v in old.items() if k in
                      ("ball_bgr_median", "surroundings_bgr_median", "ball_grey_minus_surroundings",
                       "measured_on") or k.startswith("colour")}
    if colour_frames:
        appearance = dict(appearance, **colour_summary(colour_frames))
    with open(out / "truth.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=CSV_FIELDS)
        w.writeheader()
        w.writerows(rows)
    counts = {}
    for fr in frames:
        counts[fr.kind] = counts.get(fr.kind, 0) + 1
    y = rig_yaml(rig, cam, seed, command, appearance, counts)
    header = ("# POV-Ray test set of the ballbeam package: the true rig of the images in this folder.\n"
              "# Written by tests/data/pov/make_pov_set.py; do not edit (regenerate instead).\n"
              "# Units in the keys. Rig frame: origin on the pivot axis in the plane of the ball\n"
              "# centre's path, X along the level beam to the right, Y up, Z towards the camera.\n"
              "# Pose: p_cam = R(rvec_cam_rig) p_rig + t_cam_rig_m (OpenCV camera axes).\n"
              "# Pixels: origin at the centre of pixel (0, 0). Beam angle: right end down positive.\n")
    if render and kinds and (out / "rig_truth.yaml").exists():   # most images are the earlier run's
        old = yaml.safe_load((out / "rig_truth.yaml").read_text()).get("provenance", {})
        for k in ("date_utc", "command", "povray"):
            if k in old:
                y["provenance"][k] = old[k]
        y["provenance"]["rendered_later"] = [*old.get("rendered_later", []), {
            "kinds": list(kinds), "date_utc": _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat(),
            "command": command}]
    elif not render and (out / "rig_truth.yaml").exists():   # the images are the earlier run's
        old = yaml.safe_load((out / "rig_truth.yaml").read_text()).get("provenance", {})
        for k in ("date_utc", "command", "povray"):
            if k in old:
                y["provenance"][k] = old[k]
        y["provenance"]["truth_rewritten"] = {"date_utc": _dt.datetime.now(_dt.timezone.utc).replace(
            microsecond=0).isoformat(), "command": command}
    (out / "rig_truth.yaml").write_text(header + yaml.dump(y, Dumper=_Dumper, sort_keys=False, width=100))
    print(f"[{rig.name}] done: {len(frames)} frames in {time.time() - t_all:.0f} s", flush=True)


# ---- verification renders -------------------------------------------------------------------
def verify(rigs: list[Rig]) -> None:
    """Self-luminous small spheres at known 3-D points, rendered through each rig's camera in
    linear light with dense antialiasing; the intensity centroid of each blob is compared with
    the area centroid of the sphere's projected silhouette (distorted)."""
    print("rig               n  mean_dx   mean_dy   rms_px   max_px")
    for rig in rigs:
        cam = rig.camera()
        rng = np.random.default_rng(7)
        W, H = rig.width, rig.height
        prims, truth = [], []
        for _ in range(40):
            for _try in range(200):
                xy = rng.uniform([0.06 * W, 0.06 * H], [0.94 * W, 0.94 * H])
                d = rng.uniform(0.6, 1.2) * np.linalg.norm(cam.t)
                n = undistort_normalised(xy[None], cam)[0]
                Pc = np.array([n[0], n[1], 1.0]) * d
                P = cam.R.T @ (Pc - cam.t)
                r = 3.0 * d / cam.fx  # ~3 px radius
                _, ell, _, _ = silhouette_truth(cam, P, r)
                if all(np.linalg.norm(ell - t) > 16 for t in truth):
                    prims.append(sph("T_Emit", P, r, "dot"))
                    truth.append(ell)
                    break
        saved = rig.lamps
        rig.lamps = []
        try:
            with tempfile.TemporaryDirectory(prefix="pov_verify_") as td:
                wd = Path(td)
                for f in TEMPLATES.glob("*.inc"):
                    shutil.copy(f, wd / f.name)
                img = render_image(rig, cam, prims, wd, "verify", aa="+A0.0 +AM2 +R4",
                                   extra=("File_Gamma=1.0",), linear=True)
        finally:
            rig.lamps = saved
        if img.ndim == 3:
            img = img[..., 1]
        img = img.astype(np.float64)
        errs = []
        for t in truth:
            x0, y0 = int(round(t[0])), int(round(t[1]))
            win = img[y0 - 7:y0 + 8, x0 - 7:x0 + 8]
            yy, xx = np.mgrid[y0 - 7:y0 + 8, x0 - 7:x0 + 8]
            s = win.sum()
            errs.append([(win * xx).sum() / s - t[0], (win * yy).sum() / s - t[1]])
        e = np.array(errs)
        print(f"{rig.name:16s} {len(e):2d} {e[:, 0].mean():+.4f}  {e[:, 1].mean():+.4f}  "
              f"{np.sqrt((e ** 2).sum(1).mean()):.4f}   {np.hypot(e[:, 0], e[:, 1]).max():.4f}",
              flush=True)


def verify_masks(rigs: list[Rig], seed: int) -> None:
    """POV-Ray's own silhouette of the ball against the truth: each teach frame and the first
    track frames re-rendered as a mask (ball self-luminous white, everything else unlit black,
    same camera and lens pipeline, linear light, dense antialiasing). The mask's area centroid
    is compared with visible_x/y (the centroid of the unhidden part of the silhouette computed by
    the ray caster), its area with visible_fraction * pi radius_px^2."""
    print("rig               frames  centroid err rms / max px   area ratio min..max   "
          "(fully visible: centroid - ellipse rms px)")
    for rig in rigs:
        cam = rig.camera()
        frames = [f for f in plan_frames(rig, seed) if f.kind == "teach"]
        frames += [f for f in plan_frames(rig, seed) if f.kind == "track"][:6]
        errs, ratios, full = [], [], []
        saved = rig.lamps
        rig.lamps = []
        try:
            with tempfile.TemporaryDirectory(prefix="pov_mask_") as td:
                wd = Path(td)
                for f in TEMPLATES.glob("*.inc"):
                    shutil.copy(f, wd / f.name)
                for fr in frames:
                    prims = frame_prims(rig, fr)
                    row = truth_row(rig, cam, fr, prims)
                    for p in prims:
                        p.tex = "T_Emit" if p.name == "ball" else "T_Black"
                    img = render_image(rig, cam, prims, wd, "mask", aa="+A0.0 +AM2 +R3",
                                       extra=("File_Gamma=1.0",), linear=True)
                    m = img[..., 1].astype(np.float64) / 255.0
                    yy, xx = np.mgrid[:m.shape[0], :m.shape[1]]
                    area = m.sum()
                    c = np.array([(m * xx).sum() / area, (m * yy).sum() / area])
                    vis = np.array([float(row["visible_x_px"]), float(row["visible_y_px"])])
                    errs.append(c - vis)
                    a_true = float(row["visible_fraction"]) * math.pi * float(row["radius_px"]) ** 2
                    ratios.append(area / a_true)
                    if float(row["visible_fraction"]) > 0.9999:
                        full.append(c - np.array([float(row["ellipse_x_px"]), float(row["ellipse_y_px"])]))
        finally:
            rig.lamps = saved
        e = np.array(errs)
        fl = (f"{np.sqrt((np.array(full) ** 2).sum(1).mean()):.4f} ({len(full)} frames)" if full else "none")
        print(f"{rig.name:16s} {len(e):4d}    {np.sqrt((e ** 2).sum(1).mean()):.4f} / "
              f"{np.hypot(e[:, 0], e[:, 1]).max():.4f}          {min(ratios):.4f}..{max(ratios):.4f}        {fl}",
              flush=True)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                epilog="example: python tests/data/pov/make_pov_set.py --only ivory_groove",
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--only", action="append", default=[], metavar="RIG",
                   help="render only this rig (repeatable); rigs: " + ", ".join(r.name for r in all_rigs()))
    p.add_argument("--seed", type=int, default=DEFAULT_SEED, help="random seed (default %(default)s)")
    p.add_argument("--truth-only", action="store_true", help="rewrite truth.csv / rig_truth.yaml only")
    p.add_argument("--verify", action="store_true", help="pixel-convention check renders, then exit")
    p.add_argument("--keep-pov", action="store_true", help="keep each frame's .pov beside its image")
    p.add_argument("--kinds", nargs="+", default=[], metavar="KIND",
                   choices=["board", "teach", "sweep", "track", "noball", "endstop"],
                   help="render only the frames of these kinds (the other images kept; every truth row "
                        "rewritten): e.g. --kinds endstop")
    p.add_argument("--colour", action="store_true",
                   help="write colour PNGs for the monochrome rigs too (not what is committed: "
                        "they are ~3x larger)")
    args = p.parse_args(argv)
    rigs = all_rigs()
    names = [r.name for r in rigs]
    for o in args.only:
        if o not in names:
            p.error(f"unknown rig {o!r}; rigs: {', '.join(names)}")
    if args.only:
        rigs = [r for r in rigs if r.name in args.only]
    if (args.verify or not args.truth_only) and shutil.which("povray") is None:
        print("povray not found (apt-get install povray)", file=sys.stderr)
        return 2
    if args.verify:
        verify(rigs)
        verify_masks(rigs, args.seed)
        return 0
    command = "python tests/data/pov/make_pov_set.py " + " ".join(argv if argv is not None else sys.argv[1:])
    for rig in rigs:
        if args.colour:
            rig.mono = False
        make_rig(rig, args.seed, command.strip(), render=not args.truth_only, keep_pov=args.keep_pov,
                 kinds=tuple(args.kinds))
    return 0


if __name__ == "__main__":
    sys.exit(main())
