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
# The fit weights each landmark by 1/sigma^2 (sigma = triangulation and detection uncertainty
# combined) and drops the few the others contradict (leave-one-out test, workbench/fit/robust.py):
# inner-face p95 7.80 -> 6.17 mm on the sample rig, 3.77 -> 3.84 / 4.86 -> 4.77 mm on ICT heads 1 / 2.
# Detected jaw points (iBUG 0-16) lie on the occluding contour, a different surface point in every
# view, so their triangulation is no correspondence (jaw median 8.1 mm off, other groups 1.6-2.5):
# the fit leaves them out and lets the detected head masks place the outline (silhouette rounds).
# fit.surface_err_mm inner face | whole head, median/p95 mm, jaw fitted -> excluded + silhouette:
# sample rig 1.29/6.76 | 4.03/25.3 -> 1.12/3.54 | 1.82/17.0; ICT head 1 1.32/3.82 | 2.87/16.2 ->
# 1.02/4.26 | 1.97/12.6; ICT head 2 1.47/5.12 | 4.61/28.1 -> 1.09/4.78 | 1.55/13.6. Excluding
# alone: sample 1.36/5.64 | 3.54/23.8, ICT 1 1.66/6.28 | 3.86/14.3 (worse: keep both together).
# One multi-view outlier test: the landmarks stage's, with the detector's gate (max(3 px, 3 % of the
# face box)), which also moves the kept views with the convention offsets; triangulate's default
# outlier_px: auto leaves detected landmarks alone (its 4 px test, made for hand or ground-truth
# marks, dropped views again, so the fit got other points than the ones the offsets were derived
# for). fit inner face | whole head median/p95 mm, two tests -> one: sample rig 1.12/3.54 | 1.82/17.0
# -> 0.94/2.79 | 1.37/12.7; ICT heads 1 and 2 (two renders each) within -0.03..+0.02 mm inner-face
# median, whole-head median -0.05..-0.11 mm.
fit:
  use_weights: true
  rbf: {smoothing: auto}
  robust: true
  contour_landmarks: exclude
  silhouette_rounds: 2
