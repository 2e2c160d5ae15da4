"""Synthetic subjects and rig captures with ground truth (``workbench synth RIG_DIR``).

- :mod:`~workbench.synth.albedo` — procedural skin as a solid texture guided by 3D landmarks.
- :mod:`~workbench.synth.subject` — subjects: built identities, mesh files with landmarks, the toy head.
- :mod:`~workbench.synth.cameras` — the rig's camera fan with small lens distortion.
- :mod:`~workbench.synth.targets` — ChArUco planes, the two-plane calibration object, board poses.
- :mod:`~workbench.synth.capture` — head masks, visible landmarks, albedo baking.
- :mod:`~workbench.synth.rig` — writes the rig folder (atomically).
- :mod:`~workbench.synth.preview` — the ``--preview`` contact sheet.
- :mod:`~workbench.synth.cli` — ``add_parser`` / ``main`` for the ``workbench`` command.
"""
