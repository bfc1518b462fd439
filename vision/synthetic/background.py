"""The static part of the synthetic scene: wall, table, floor, the beam's stand; lens falloff.

Rendered once per renderer (it does not move) as linear radiance, by casting the ray of every
pixel against the wall, table and floor planes, and by drawing the stand's faces (projected
through the lens with finely subdivided edges, so straight 3D edges bend like the lens bends
them) on a 4x4 supersampled canvas. Not for anything that moves (see ``render``).
"""
from __future__ import annotations

import cv2
import numpy as np

from calibration.rig import Rig
from vision.synthetic.scene import SceneParams, lamp_irradiance, project_rig

_SS = 4  # supersampling factor of the stand canvas


def _texture(rng: np.random.Generator, shape: tuple[int, int], sigmas_px: tuple[tuple[float, float], ...],
             weights: tuple[float, ...]) -> np.ndarray:
    """Zero-mean, unit-std multi-scale noise texture (float32), blurred per (sigma_x, sigma_y).

    Coarse scales are drawn on a coarser grid and resized (same statistics, far cheaper).
    """
    out = np.zeros(shape, np.float32)
    for (sx, sy), w in zip(sigmas_px, weights):
        f = max(1, int(min(sx, sy) // 3))
        small = (max(2, shape[0] // f), max(2, shape[1] // f))
        n = rng.standard_normal(small).astype(np.float32)
        n = cv2.GaussianBlur(n, (0, 0), sigmaX=sx / f, sigmaY=sy / f, borderType=cv2.BORDER_REFLECT)
        if f > 1:
            n = cv2.resize(n, (shape[1], shape[0]), interpolation=cv2.INTER_CUBIC)
        n /= max(float(n.std()), 1e-9)
        out += w * n
    out /= max(float(out.std()), 1e-9)
    return out


def _sample(tex: np.ndarray, u: np.ndarray, v: np.ndarray, u0: float, v0: float, step: float) -> np.ndarray:
    """Bilinear lookup of ``tex`` (rows = v) at metric coordinates, texel ``step`` metres."""
    mx = ((u - u0) / step).astype(np.float32)
    my = ((v - v0) / step).astype(np.float32)
    return cv2.remap(tex, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REFLECT)


def _subdivide(poly: np.ndarray, n: int = 24) -> np.ndarray:
    """Insert ``n`` points per edge of a closed 3D polygon (so that its image bends with the lens)."""
    out = []
    for a, b in zip(poly, np.roll(poly, -1, axis=0)):
        s = np.linspace(0.0, 1.0, n, endpoint=False)[:, None]
        out.append(a + s * (b - a))
    return np.vstack(out)


def _rect(x0, x1, y0, y1, z) -> np.ndarray:
    return np.array([[x0, y0, z], [x1, y0, z], [x1, y1, z], [x0, y1, z]], dtype=np.float64)


def _hflat(x0, x1, y, z0, z1) -> np.ndarray:
    return np.array([[x0, y, z0], [x1, y, z0], [x1, y, z1], [x0, y, z1]], dtype=np.float64)


def _disc(cx, cy, r, z, n=48) -> np.ndarray:
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.column_stack([cx + r * np.cos(a), cy + r * np.sin(a), np.full(n, z)])


def stand_polygons(params: SceneParams) -> list[tuple[np.ndarray, float, tuple[float, float, float]]]:
    """The stand and props, back to front: (polygon (N, 3) rig metres, albedo, outward normal)."""
    ty = params.table_y_m
    sa = params.stand_albedo
    up, front = (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)
    belt_top = np.array([[-0.028, 0.0, -0.023], [0.028, 0.0, -0.023]])
    pulley = np.array([0.10, ty + 0.10])
    belt = np.array([
        [belt_top[0, 0], -0.004, -0.023], [belt_top[1, 0], -0.004, -0.023],
        [pulley[0] + 0.016, pulley[1], -0.023], [pulley[0] - 0.016, pulley[1], -0.023],
    ])
    return [
        # control module on the table, back right, and a socket plate on the wall, top left
        (_rect(0.27, 0.50, ty, ty + 0.095, -0.25), 0.10, front),
        (_hflat(0.27, 0.50, ty + 0.095, -0.33, -0.25), 0.16, up),
        (_rect(-0.40, -0.32, 0.12, 0.20, params.wall_z_m + 0.002), 0.68, front),
        # post and hub behind the beam
        (_rect(-0.022, 0.022, ty + 0.05, -0.01, -0.03), sa, front),
        (_disc(0.0, -0.004, 0.032, -0.024), sa * 1.3, front),
        (belt, 0.05, front),
        # base block, motor box, motor pulley
        (_hflat(-0.15, 0.15, ty + 0.05, -0.08, 0.07), sa * 1.6, up),
        (_rect(-0.15, 0.15, ty, ty + 0.05, 0.07), sa, front),
        (_hflat(0.05, 0.16, ty + 0.13, -0.01, 0.03), sa * 1.5, up),
        (_rect(0.05, 0.16, ty + 0.05, ty + 0.13, 0.03), sa * 0.8, front),
        (_disc(pulley[0], pulley[1], 0.018, 0.031), 0.35, front),
    ]


def static_radiance(rig: Rig, params: SceneParams, rays_rig: np.ndarray, eye_rig_m: np.ndarray,
                    rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Linear radiance of everything that does not move (before lens falloff and sensor).

    Parameters
    ----------
    rays_rig : (H, W, 3) float array
        Direction of each pixel's ray in the rig frame (any length).
    eye_rig_m : (3,) camera centre in the rig frame.

    Returns
    -------
    ambient, lamps : (H, W) float32 arrays
        Relative radiance (1 ~ a white surface facing the camera at the pivot) from the room
        light and from the lamps; with the lamps at level ``k`` the scene is ``ambient + k lamps``.
    """
    H, W = rays_rig.shape[:2]
    if params.flat_background is not None:
        return np.full((H, W), params.flat_background, np.float32), np.zeros((H, W), np.float32)
    D = rays_rig
    C = np.asarray(eye_rig_m, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        lam_w = (params.wall_z_m - C[2]) / D[..., 2]
        P_w = C + lam_w[..., None] * D
        lam_t = (params.table_y_m - C[1]) / D[..., 1]
        P_t = C + lam_t[..., None] * D
    on_table = (P_w[..., 1] < params.table_y_m) & (lam_t > 0)
    on_floor = on_table & (P_t[..., 2] > params.table_front_z_m)

    # albedo textures in metric coordinates (2 mm texels): plaster wall, wood-grain table
    step = 0.002
    wall_tex = _texture(rng, (800, 1400), ((2.0, 2.0), (14.0, 14.0), (70.0, 70.0)), (0.5, 0.6, 1.0))
    table_tex = _texture(rng, (700, 1400), ((40.0, 1.2), (6.0, 1.5), (120.0, 40.0)), (0.8, 0.4, 0.6))
    a_wall = params.wall_albedo * (1 + params.texture_contrast * _sample(
        wall_tex, P_w[..., 0], P_w[..., 1], -1.4, -0.8, step))
    a_table = params.table_albedo * (1 + 1.5 * params.texture_contrast * _sample(
        table_tex, P_t[..., 0], P_t[..., 2], -1.4, -0.7, step))
    wall_light = lamp_irradiance(params, P_w, np.broadcast_to([0.0, 0.0, 1.0], P_w.shape))
    table_light = lamp_irradiance(params, P_t, np.broadcast_to([0.0, 1.0, 0.0], P_t.shape))
    amb = params.ambient * np.where(on_floor, params.floor_albedo, np.where(on_table, a_table, a_wall))
    lit = np.where(on_floor, params.floor_albedo * 0.3,
                   np.where(on_table, a_table * table_light, a_wall * wall_light))
    if not params.draw_stand:
        return amb.astype(np.float32), lit.astype(np.float32)

    # stand and props: light from a plane in front of the post (they are all close to it)
    lam_s = (-0.03 - C[2]) / D[..., 2]
    P_s = C + lam_s[..., None] * D
    for poly, albedo, normal in stand_polygons(params):
        img = project_rig(rig, _subdivide(poly))
        pts = np.round((img + 0.5) * _SS * 16 - 0.5 * 16).astype(np.int32)  # 4 fractional bits
        # draw in the polygon's bounding box only (whole output pixels)
        x0 = int(np.clip(np.floor(img[:, 0].min()) - 1, 0, W))
        x1 = int(np.clip(np.ceil(img[:, 0].max()) + 2, 0, W))
        y0 = int(np.clip(np.floor(img[:, 1].min()) - 1, 0, H))
        y1 = int(np.clip(np.ceil(img[:, 1].max()) + 2, 0, H))
        if x1 <= x0 or y1 <= y0:
            continue
        pts -= np.array([x0, y0]) * _SS * 16
        canvas = np.zeros(((y1 - y0) * _SS, (x1 - x0) * _SS), np.uint8)
        cv2.fillPoly(canvas, [pts], 255, lineType=cv2.LINE_8, shift=4)
        alpha = cv2.resize(canvas, (x1 - x0, y1 - y0), interpolation=cv2.INTER_AREA).astype(np.float32) / 255.0
        sl = (slice(y0, y1), slice(x0, x1))
        light = lamp_irradiance(params, P_s[sl], np.broadcast_to(np.asarray(normal, float), P_s[sl].shape))
        amb[sl] = amb[sl] * (1 - alpha) + alpha * albedo * params.ambient
        lit[sl] = lit[sl] * (1 - alpha) + alpha * albedo * light
    return amb.astype(np.float32), lit.astype(np.float32)


def lens_falloff(rays_cam: np.ndarray, strength: float = 0.5) -> np.ndarray:
    """Relative illumination of the lens: 1 - strength * (1 - cos^4 theta), (H, W) float32."""
    cos2 = 1.0 / (rays_cam[..., 0] ** 2 + rays_cam[..., 1] ** 2 + 1.0)
    return (1.0 - strength * (1.0 - cos2 * cos2)).astype(np.float32)
