"""The application on top of the three libraries: the ``ballbeam`` command and the compositions.

Floors (each imports only the floors below it):

* ``calibration`` (floor 1): the rig as data and its files, every map pixels <-> plane <->
  position <-> volts, the sphere's silhouette geometry, lens and rig fitting;
* ``vision`` (floor 2): images -> Detection -> Measurement; ``vision.synthetic`` beside it:
  a given state -> an image with exact truth;
* ``control_loop`` (apart): plant, design, estimation, controllers, simulation; no pixels;
* ``ballbeam`` (floor 3, this package): the compositions - the camera in the loop
  (``camera_loop``), closed-loop frames for ``synth:`` sources (``synthetic_runs``, ``sources``),
  the rig calibration from images (``calibrate_rig``), the demo (``demo``), the tie between the
  plant's and the camera's rig (``rig_link``) - and the whole CLI (``cli``, ``commands``,
  ``errors``: one error policy, one way to record the command line).
"""

from calibration.compiled import cache_missing as _cache_missing
from calibration.compiled import compile_in_parallel as _compile_in_parallel
from calibration.compiled import compile_lock as _compile_lock
from control_loop.compiled import PLANT_KERNELS as _PLANT_KERNELS

# the loop's kernels, compiled on a cold cache with helper processes as the vision's and the
# renderer's are, and one process at a time (control_loop may not import calibration; the
# application ties them)
_PLANT_KERNELS.parallel = _compile_in_parallel
_PLANT_KERNELS.cache_missing = _cache_missing
_PLANT_KERNELS.lock = _compile_lock
