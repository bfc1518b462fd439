"""Calibration patterns: their model points and their detection in one image.

Four kinds, with OpenCV's pattern-size conventions (``--size CxR``):

* ``chessboard``: C x R *inner* corners, square side ``spacing_m``; ``cv2.findChessboardCornersSB``.
* ``charuco``: C x R *squares* (OpenCV's ``CharucoBoard`` size), square side ``spacing_m``,
  marker side ``marker_m``, ArUco dictionary ``dictionary``; OpenCV 5's
  ``cv2.aruco.CharucoDetector.detectBoard`` and ``CharucoBoard.matchImagePoints``.
* ``circles``: C x R circles, centre distance ``spacing_m``; ``cv2.findCirclesGrid``.
* ``acircles``: asymmetric grid as ``cv2.findCirclesGrid(..., CALIB_CB_ASYMMETRIC_GRID)``
  counts it (C circles per row, R rows); circle ``(i, j)`` (row i, column j) sits at
  ``((2 j + i mod 2) s, i s)`` with ``s = spacing_m``, the layout of OpenCV's calibration sample:
  ``s`` is the distance between rows, half the distance between circles within a row.

Pattern frame: origin at the first model point, x along the first row, y along the columns,
z = x cross y (away from the camera when the pattern faces it). Not for calibrating (see
``calibration.intrinsics``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

KINDS = ("chessboard", "charuco", "circles", "acircles")
#: a chessboard in an image with a longer side than this is looked for first in a copy reduced
#: by a whole factor to at most this size, its corners then refined at full size (the full size's
#: search where the reduced one finds nothing). ``benchmarks/bench_large_images.py``: POV-Ray
#: red_large's 8 board views at 4000 x 3000 (a phone's photos) 100.6 -> 3.8 s, and the reduced
#: search found one view the full size's missed; at 2560 x 1920 33.6 -> 14.1 s (one view found by
#: neither costs both searches), the same camera to the printed digits (fx, RMS); the corners
#: refined at full size are the full size's search's within 0.01 px
#: (``test_a_large_view_is_searched_reduced_and_refined_at_full_size``)
COARSE_SEARCH_MAX_SIDE_PX = 1280


@dataclass(frozen=True)
class PatternSpec:
    """A calibration pattern.

    Attributes
    ----------
    kind : str
        One of ``KINDS``.
    cols, rows : int
        OpenCV pattern size (see the module docstring for what is counted).
    spacing_m : float
        Square side (chessboard, charuco) or grid spacing (circles, acircles), metres.
    marker_m : float
        ChArUco marker side, metres (0: 0.75 of the square side).
    dictionary : str
        ChArUco ArUco dictionary name, e.g. ``"DICT_4X4_50"``.
    """

    kind: str
    cols: int
    rows: int
    spacing_m: float
    marker_m: float = 0.0
    dictionary: str = "DICT_4X4_50"

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"pattern kind {self.kind!r}: expected one of {', '.join(KINDS)}")
        if self.cols < 2 or self.rows < 2:
            raise ValueError(f"pattern size {self.cols}x{self.rows}: need at least 2x2")
        if not self.spacing_m > 0:
            raise ValueError(f"pattern spacing {self.spacing_m!r}: must be positive (metres)")
        if self.kind == "charuco":
            if self.marker_side_m >= self.spacing_m:
                raise ValueError("charuco marker side must be smaller than the square side")
            if not hasattr(cv2.aruco, self.dictionary):
                raise ValueError(f"unknown ArUco dictionary {self.dictionary!r}")

    @property
    def marker_side_m(self) -> float:
        """ChArUco marker side, metres."""
        return self.marker_m if self.marker_m > 0 else 0.75 * self.spacing_m

    @property
    def size(self) -> tuple[int, int]:
        """OpenCV pattern size (cols, rows)."""
        return (self.cols, self.rows)

    def charuco_board(self) -> "cv2.aruco.CharucoBoard":
        """The OpenCV board object (charuco only)."""
        d = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, self.dictionary))
        return cv2.aruco.CharucoBoard(self.size, self.spacing_m, self.marker_side_m, d)


def parse_size(text: str) -> tuple[int, int]:
    """``"9x6"`` -> (9, 6). Raises ``ValueError`` with the text when malformed."""
    try:
        c, r = (int(v) for v in text.lower().replace(",", "x").split("x"))
    except ValueError:
        raise ValueError(f"pattern size {text!r}: expected COLSxROWS, e.g. 9x6") from None
    return c, r


def object_points(spec: PatternSpec) -> np.ndarray:
    """All model points of the pattern in its own frame, in OpenCV's detection order.

    Returns
    -------
    (N, 3) float64 array, metres (z = 0)
    """
    s = spec.spacing_m
    if spec.kind == "charuco":
        return np.asarray(spec.charuco_board().getChessboardCorners(), dtype=np.float64).reshape(-1, 3)
    i, j = np.mgrid[0:spec.rows, 0:spec.cols]
    i, j = i.ravel(), j.ravel()
    if spec.kind == "acircles":
        x = (2 * j + i % 2) * s
    else:
        x = j * s
    return np.column_stack([x, i * s, np.zeros(len(i))]).astype(np.float64)


@dataclass(frozen=True)
class PatternDetection:
    """The pattern found (or not) in one image.

    Attributes
    ----------
    found : bool
    image_points : (N, 2) float64 array, pixels (empty when not found)
    object_points : (N, 3) float64 array, metres, matching ``image_points``
    reason : str
        Why not found; empty when found.
    method : str
        Which detector variant succeeded (for the report).
    """

    found: bool
    image_points: np.ndarray
    object_points: np.ndarray
    reason: str = ""
    method: str = ""


def _none(reason: str) -> PatternDetection:
    return PatternDetection(False, np.zeros((0, 2)), np.zeros((0, 3)), reason)


def _blob_detector(image_shape: tuple[int, int], dark: bool) -> "cv2.SimpleBlobDetector":
    """A blob detector for circle grids seen close up or obliquely.

    OpenCV's defaults cap a blob's area at 5000 px^2 and ask for near-round blobs; close or
    tilted views of a printed grid break both. Everything else stays at OpenCV's defaults:
    a smaller minimum area or a looser convexity let noise blobs in, and on the real
    circle-grid images they cost detections (24 or 13 of 25 instead of 25).
    """
    p = cv2.SimpleBlobDetector_Params()
    p.filterByColor = True
    p.blobColor = 0 if dark else 255
    p.maxArea = 0.02 * image_shape[0] * image_shape[1]
    p.filterByCircularity = False
    p.filterByInertia = True
    p.minInertiaRatio = 0.1       # an ellipse 10:1, a circle seen at ~84 degrees
    return cv2.SimpleBlobDetector_create(p)


def detect_pattern(image: np.ndarray, spec: PatternSpec) -> PatternDetection:
    """Find the pattern in a grey image.

    Parameters
    ----------
    image : (H, W) uint8 array
    spec : PatternSpec

    Returns
    -------
    PatternDetection
        With sub-pixel image points in OpenCV's pixel convention, or the reason for failing.
    """
    img = np.ascontiguousarray(image)
    if img.ndim == 3:
        img = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
    if img.dtype != np.uint8:
        return _none(f"expected an 8-bit image, got {img.dtype}")
    if spec.kind == "chessboard":
        return _detect_chessboard(img, spec)
    if spec.kind == "charuco":
        return _detect_charuco(img, spec)
    return _detect_circles(img, spec)


def _detect_chessboard(img: np.ndarray, spec: PatternSpec) -> PatternDetection:
    base = cv2.CALIB_CB_NORMALIZE_IMAGE | cv2.CALIB_CB_ACCURACY
    k = math.ceil(max(img.shape[:2]) / COARSE_SEARCH_MAX_SIDE_PX)
    if k > 1:
        small = cv2.resize(img, (img.shape[1] // k, img.shape[0] // k), interpolation=cv2.INTER_AREA)
        ok, corners = cv2.findChessboardCornersSB(small, spec.size, flags=base)
        if ok:
            # the reduced copy's pixel centres back on the full image's; refined twice, the
            # second time from where the first ended
            full = (corners.reshape(-1, 2).astype(np.float64) + 0.5) * k - 0.5
            refined = _refine_corners(img, _refine_corners(img, full, spec), spec)
            return PatternDetection(True, refined, object_points(spec), method=f"sb/{k}+subpix")
    for name, flags in (("sb", base), ("sb-exhaustive", base | cv2.CALIB_CB_EXHAUSTIVE)):
        ok, corners = cv2.findChessboardCornersSB(img, spec.size, flags=flags)
        if ok:
            return PatternDetection(True, _refine_corners(img, corners.reshape(-1, 2), spec),
                                    object_points(spec), method=name + "+subpix")
    return _none(f"chessboard with {spec.cols}x{spec.rows} inner corners not found")


def _refine_corners(img: np.ndarray, corners: np.ndarray, spec: PatternSpec) -> np.ndarray:
    """Polish chessboard corners with ``cv2.cornerSubPix`` in a window of ~0.35 square.

    findChessboardCornersSB is robust but, with squares of 10-25 px, its corners scatter by
    ~0.25 px; the gradient-orthogonality refinement brings them to < 0.1 px (measured on
    rendered boards). The window stays inside the square so no other corner enters it.
    """
    grid = corners.reshape(spec.rows, spec.cols, 2)
    side_px = float(np.median(np.hypot(*np.diff(grid, axis=1).reshape(-1, 2).T)))
    half = int(np.clip(0.35 * side_px, 2, 10))
    refined = cv2.cornerSubPix(img, corners.astype(np.float32).reshape(-1, 1, 2).copy(), (half, half), (-1, -1),
                               (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 50, 1e-4))
    out = refined.reshape(-1, 2).astype(np.float64)
    # a refinement that wandered off (blur, a marking) keeps the SB corner
    moved = np.hypot(*(out - corners).T) > 0.25 * side_px
    out[moved] = corners[moved]
    return out


def _detect_charuco(img: np.ndarray, spec: PatternSpec) -> PatternDetection:
    board = spec.charuco_board()
    det = cv2.aruco.CharucoDetector(board)
    cc, ci, mc, mi = det.detectBoard(img)
    n_markers = 0 if mi is None else len(mi)
    if cc is None or ci is None or len(cc) < 6:
        n = 0 if cc is None else len(cc)
        return _none(f"charuco: {n} corners from {n_markers} markers (need at least 6)")
    if board.checkCharucoCornersCollinear(ci):
        return _none(f"charuco: the {len(cc)} corners found are collinear")
    obj, imgp = board.matchImagePoints(cc, ci)
    return PatternDetection(True, np.asarray(imgp, np.float64).reshape(-1, 2),
                            np.asarray(obj, np.float64).reshape(-1, 3), method="charuco")


def _detect_circles(img: np.ndarray, spec: PatternSpec) -> PatternDetection:
    grid = cv2.CALIB_CB_ASYMMETRIC_GRID if spec.kind == "acircles" else cv2.CALIB_CB_SYMMETRIC_GRID
    attempts = [("default", None, grid), ("blob-dark", _blob_detector(img.shape, True), grid),
                ("blob-bright", _blob_detector(img.shape, False), grid)]
    if spec.kind == "acircles":
        attempts.append(("blob-dark-clustering", _blob_detector(img.shape, True),
                         grid | cv2.CALIB_CB_CLUSTERING))
    for name, blob, flags in attempts:
        if blob is None:
            ok, centres = cv2.findCirclesGrid(img, spec.size, flags=flags)
        else:
            ok, centres = cv2.findCirclesGrid(img, spec.size, flags=flags, blobDetector=blob)
        if ok:
            return PatternDetection(True, centres.reshape(-1, 2).astype(np.float64),
                                    object_points(spec), method=name)
    what = "asymmetric circle grid" if spec.kind == "acircles" else "circle grid"
    return _none(f"{what} of {spec.cols}x{spec.rows} circles not found")
