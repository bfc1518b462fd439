"""Camera side of ballbeam: frame sources, ball detection, beam angle, and the synthetic camera.

Data flow: ``sources`` (frames) -> ``threshold`` -> ``blobs`` -> ``subpixel`` -> ``beam_angle``
-> ``sensor`` (pixels to metres and volts through a :class:`calibration.rig.Rig`).
``vision.synthetic`` renders frames from a plant state with exact ground truth.
"""
