"""The synthetic camera: frames rendered from the plant's state, with exact ground truth.

Modules, in the order a frame is made:

* ``scene``: rig geometry (``default_rig``, ``SceneParams``, pixel rays, the sphere's silhouette);
* ``background``: the static wall, table and stand, rendered once;
* ``photometry``: the sensor (``Photometry``: exposure, gain, gamma, noise, lens blur);
* ``faults``: what goes wrong (``Faults``: lamps, flicker, distractor, occluder, no ball,
  dropped/corrupt frames, JPEG);
* ``render``: ``Renderer.render(SceneState) -> (image, GroundTruth)``;
* ``targets``: calibration targets through the same camera (``render_target``);
* ``scenarios``: named sequences (``iter_scenario``); ``writer`` and ``cli``: ``ballbeam render``.

Not for detection (``vision``) or dynamics (``control_loop``).
"""
