# The whole chain from images alone: landmarks and head masks are found in the capture images
# (needs the detect extra: pip install '.[detect]'). The rig's landmark and mask files are NOT
# used to build anything; on a synthetic rig they (and ground_truth/) only score the result:
# metrics.json landmarks.gt_err_px / landmarks.gt_err_mm (per group; gt_err_mm_raw before the
# convention offsets of workbench/data/landmark_conventions/dlib.json) and masks.iou.
name: detect
rig: ../sample_rigs/synthetic_3cam/rig.yaml
stages: [calibrate, landmarks, triangulate, masks, fit, texture, expressions, export, report]
landmarks:
  source: detect
  detector: dlib
masks:
  source: detect
