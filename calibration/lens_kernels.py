"""OpenCV's lens distortion of one normalised image point, as a numba kernel shared by the
compiled kernels that need it.

What this module is for: the one copy of the forward model (radial k1..k6 rational, tangential
p1, p2, thin prism s1..s4; no tilt), in OpenCV's order of operations so that the results agree
with ``cv2.projectPoints`` to the bit, for the renderer's projection
(``vision.synthetic.render_kernels._project``) and the error check of the iterative
undistortion (``vision.track_kernels.undistort``). Import it only from kernel modules (it
imports numba); the numpy path is ``calibration.camera_model``. Not for the inverse (the
undistortion iterates this model).
"""
from __future__ import annotations

from numba import njit


@njit(cache=True, error_model="numpy")
def distort_normalised(x, y, k):
    """The distorted normalised point ``(xd, yd)`` of the ideal ``(x, y)``; ``k`` = OpenCV's 12
    coefficients k1, k2, p1, p2, k3, k4, k5, k6, s1, s2, s3, s4 (a float64 array or view)."""
    r2 = x * x + y * y
    r4 = r2 * r2
    r6 = r4 * r2
    a1 = 2 * x * y
    a2 = r2 + 2 * x * x
    a3 = r2 + 2 * y * y
    cdist = 1 + k[0] * r2 + k[1] * r4 + k[4] * r6
    icdist2 = 1.0 / (1 + k[5] * r2 + k[6] * r4 + k[7] * r6)
    xd = x * cdist * icdist2 + k[2] * a1 + k[3] * a2 + k[8] * r2 + k[9] * r4
    yd = y * cdist * icdist2 + k[2] * a3 + k[3] * a1 + k[10] * r2 + k[11] * r4
    return xd, yd
