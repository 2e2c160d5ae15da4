# Calibration only: compare routes with --set calibrate.method=zhang / calibrate.extrinsics=epipolar.
name: calibrate
rig: ../sample_rigs/synthetic_3cam/rig.yaml
stages: [calibrate, report]
calibrate:
  compare_opencv: true   # also report what OpenCV alone (calibrateCamera + stereoCalibrate) gets
