"""Your own capture: printable calibration targets and a rig folder built from a folder of photos.

- :mod:`~workbench.capture.targets` — the ChArUco board and the two-plane object's plates as
  print-ready images at true scale, their assembly drawing and the matching ``calibration:``
  section of ``rig.yaml`` (``workbench targets OUT_DIR``).
- :mod:`~workbench.capture.init` — a rig folder (``rig.yaml`` with comments, copied images) from
  a folder of captures and calibration shots (``workbench init RIG_DIR --images DIR``).
- :mod:`~workbench.capture.rigtext` — ``rig.yaml`` as text with a comment on every key.
- :mod:`~workbench.capture.cli` — ``add_parser`` / ``main`` for both commands.
"""
