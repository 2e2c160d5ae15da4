# The whole chain from images alone: landmarks and head masks are found in the capture images
# (needs the detect extra: pip install '.[detect]'). The rig's landmark and mask files are NOT
# used to build anything; on a synthetic rig they (and ground_truth/) only score the result:
# metrics.json landmarks.gt_err_px / landmarks.gt_err_mm (per group; gt_err_mm_raw before the
# convention offsets of workbench/data/landmark_conventions/dlib.json) and masks.iou.
name: detect
rig: ../sample_rigs/synthetic_3cam/rig.yaml
stages: [calibrate, landmarks, triangulate, masks, fit, refine, texture, expressions, export, report]
landmarks:
  source: detect
  detector: dlib
masks:
  source: detect
# The fit weights each landmark by 1/sigma^2 (sigma = triangulation and detection uncertainty
# combined) and drops the few the others contradict (leave-one-out test, workbench/fit/robust.py).
# Detected jaw points (iBUG 0-16) lie on the occluding contour, a different surface point in every
# view, so their triangulation is no correspondence: the fit leaves them out and lets the detected
# head masks place the outline (silhouette rounds). Keep both together: excluding the jaw without
# silhouette rounds leaves the lower face unconstrained.
# One multi-view outlier test: the landmarks stage's, with the detector's gate (max(3 px, 3 % of the
# face box)), which also moves the kept views with the convention offsets; triangulate's default
# outlier_px: auto leaves detected landmarks alone (its 4 px test is made for hand or ground-truth
# marks; a second test would give the fit other points than the ones the offsets were derived for).
# benchmarks/bench_detect_chain.py measures the chain; CHANGELOG.md has the figures behind these choices.
fit:
  use_weights: true
  rbf: {smoothing: auto}
  robust: true
  contour_landmarks: exclude
  silhouette_rounds: 2
