"""Rig calibration algorithms over arrays: DLT + RQ, the normalized 8-point algorithm,
target detection, joint bundle adjustment and pycolmap verification (paper Sec. 2.1).

The only code that reads the rig file's calibration images or writes files is the
``calibrate`` stage (``workbench/stages/calibrate.py``).
"""
