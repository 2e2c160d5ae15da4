# The targets of the README's table "Where it stands against its targets", by the metrics.json
# figure each one judges. The report shows them beside the figures of a run with ground truth.
# readme: the start of the README row that states the target (tests/report/test_targets.py checks
# that the row exists and that its target column holds the value, so the two cannot drift).
# at_most / at_least / within: [low, high] - the rule a figure meets; stated: how the README writes
# the target when not as the number itself (e.g. a fraction as a percentage).
- {figure: calibrate.focal_err_pct.max, at_most: 0.2, readme: "calibration, every route: focal / centre / RMS"}
- {figure: calibrate.center_err_mm.max, at_most: 0.5, readme: "calibration, every route: focal / centre / RMS"}
- {figure: calibrate.rms_px.overall, at_most: 0.3, readme: "calibration, every route: focal / centre / RMS"}
- {figure: calibrate.pp_err_px.max, at_most: 1, readme: "calibration, every route: principal point / rotation"}
- {figure: calibrate.rot_err_deg.max, at_most: 0.05, readme: "calibration, every route: principal point / rotation"}
- {figure: triangulate.sigma_pred_over_rmse, within: [0.75, 1.25], readme: "triangulation RMSE vs predicted 1-sigma", stated: "25 %"}
- {figure: fit.surface_err_mm.median, at_most: 0.5, readme: "fit, inner face median / p95"}
- {figure: fit.surface_err_mm.p95, at_most: 2, readme: "fit, inner face median / p95"}
- {figure: refine.surface_err_mm.median, at_most: 0.10, readme: "refine, inner face median / p95 (fit:"}
- {figure: refine.surface_err_mm.p95, at_most: 0.35, readme: "refine, inner face median / p95 (fit:"}
- {figure: refine.surface_err_mm_seen.p95, at_most: 0.6, readme: "refine, skin seen by >= 2 capture cameras"}
- {figure: texture.heldout_psnr_db, at_least: 36, readme: "texture: held-out PSNR"}
- {figure: texture.misfit.leak_cut, at_least: 0.5, readme: "texture: background leakage cut by the silhouette warp", stated: "50 %"}
- {figure: expressions.inverted_triangles_max, at_most: 0, readme: "expressions: inverted triangles, every preset"}
- {figure: expressions.lip_corner_strain.p95_cut, at_least: 0.5, readme: "expressions: lip-corner p95 strain cut by the springs", stated: "50 %"}
- {figure: masks.iou.min, at_least: 0.95, readme: "head masks (GrabCut) IoU"}
