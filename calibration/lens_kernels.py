"""OpenCV's lens distortion of one normalised image point, as a numba kernel shared by the
compiled kernels that need it.

What this module is for: the forward model (radial k1..k6 rational, tangential p1, p2, thin
prism s1..s4; no tilt; written once, in ``calibration.camera_model.distort_normalised``)
compiled, in OpenCV's order of operations so that the results agree with ``cv2.projectPoints``
to the bit, for the renderer's projection
(``vision.synthetic.render_kernels._project``) and the error check of the iterative
undistortion (``vision.track_kernels.undistort``). Import it only from kernel modules (it
imports numba); the numpy path is ``calibration.camera_model``. Not for the inverse (the
undistortion iterates this model).
"""
from __future__ import annotations

from numba import njit

from calibration.camera_model import distort_normalised as _distort_normalised


#: calibration.camera_model.distort_normalised compiled (its docstring: the model, the order)
distort_normalised = njit(cache=True, error_model="numpy")(_distort_normalised)
