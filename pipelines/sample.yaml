# The main job: the whole pipeline on the shipped synthetic 3-camera rig (make demo).
# Every key has a default; `workbench config pipelines/sample.yaml` prints them all,
# `workbench config --doc` documents them, `--set stage.key=value` overrides any of them.
name: sample
rig: ../sample_rigs/synthetic_3cam/rig.yaml
stages: [calibrate, landmarks, triangulate, fit, refine, texture, expressions, blendshapes, export, report]
calibrate:
  method: dlt            # the paper's route: DLT + RQ on the 3D calibration object
  extrinsics: from_target
  refine: true
fit:
  rbf:
    kernel: linear       # phi(r) = -r, biharmonic in 3D (docs/method.md#rbf-warp)
  silhouette_rounds: 2   # our extension: pull the outline onto the head masks
# refine (our extension, docs/method.md#dense-refinement): the whole visible skin fitted to the
# views by patch NCC; its defaults are the tested ones. Texture, expressions and export use its head.
texture:
  bake:
    resolution: 2048       # texels per side of the shared atlas
    silhouette_warp: true  # the paper's modified interpolation against background bleeding
  evaluate:                # experiments the demo reports (each bakes again):
    compare_warp: true     #   the same bake without the warp: warp_on / warp_off figures
    misfit_scale: 1.05     #   a 5 % misfit head baked with and without the warp: misfit figures
expressions:
  presets: [neutral, smile, broad_smile, surprise, anger, sadness, disgust, fear, pucker, jaw_open, blink, brow_raise]
  timeline: [[0.0, neutral], [0.5, smile], [1.0, surprise], [1.5, neutral]]
