"""The synthetic camera: frames rendered from a given plant state, with exact ground truth.

Modules, in the order a frame is made:

* ``scene``: rig geometry (``default_rig``, ``SceneParams``, pixel rays, the sphere's silhouette);
* ``background``: the static wall, table and stand, rendered once;
* ``photometry``: the sensor (``Photometry``: exposure, gain, gamma, noise, lens blur);
* ``noise``: the frames' normals (fresh every frame by default, or a bank) and the output's
  fixed point;
* ``faults``: what goes wrong (``ImageFaults``: lamps, flicker, distractor, occluder, no ball,
  dropped/corrupt frames, JPEG);
* ``render``: ``Renderer.render(SceneState) -> (image, GroundTruth)``; the dynamic pixels are
  drawn by ``render_kernels`` (numba, through ``draw_compiled``; loaded and compiled once by
  ``calibration.compiled.KernelSet``) or by the numpy reference ``draw_numpy`` (``kernels="numpy"``);
* ``targets``: calibration targets through the same camera (``render_target``);
* ``sequences``: frames of given states (``render_states``), named sequences that need no
  simulation (``iter_sequence``: stress, calibration targets);
* ``writer``: frames, truth.csv and rig.yaml into a folder.

Floor 2 beside ``vision``: imports ``calibration`` only. It renders the states it is handed; the
closed-loop runs (simulate, then render) are ``ballbeam.synthetic_runs``. Not for detection
(``vision``) or dynamics (``control_loop``).
"""
