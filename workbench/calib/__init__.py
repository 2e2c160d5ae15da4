"""Rig calibration algorithms over arrays (paper Sec. 2.1), COLMAP-style: data, estimators, solvers apart.

- :mod:`~workbench.calib.observations` — the one data type: target corners seen by the cameras.
- :mod:`~workbench.calib.targets` — OpenCV ChArUco / chessboard detection, the targets' 3D corners.
- :mod:`~workbench.calib.dlt` — normalized DLT resection and RQ decomposition into K, R, t.
- :mod:`~workbench.calib.epipolar` — normalized 8-point F, E = K2^T F K1, cheirality, Sampson error.
- :mod:`~workbench.calib.zhang` — OpenCV calibrateCamera / stereoCalibrate (Zhang; the peer route).
- :mod:`~workbench.calib.poses` — initial camera and board poses in one world frame.
- :mod:`~workbench.calib.refine` — joint bundle adjustment (analytic sparse Jacobian, Levenberg-Marquardt).
- :mod:`~workbench.calib.distortion` — which distortion terms each camera estimates (Wald tests on the joint problem).
- :mod:`~workbench.calib.weights` — per-view corner noise model (weights of the joint refinement).
- :mod:`~workbench.calib.determination` — how well the adjustment determines each camera (standard deviations).
- :mod:`~workbench.calib.solve` — a whole rig calibration from observations (method x extrinsics).
- :mod:`~workbench.calib.verify` — pycolmap Reconstruction, reprojection / Sampson errors, truth errors.
- :mod:`~workbench.calib.stereo_photos` — OpenCV's stereo sample photos as input (tests, benchmark).

The only code that reads the rig's calibration images or writes files is the ``calibrate``
stage (``workbench/stages/calibrate.py``).
"""
