# The bad-input corpus: each entry corrupts a copy of a small valid project and runs a pipeline.
#
# Project (tests/reliability/project.py): rig/ (toy synthetic rig: rig.yaml without calibration,
# rig_prior.yaml with every camera's true K, dist, R, t; cameras right=0, center=1, left=2,
# heldout=3), generic/ (a copy of the shipped generic card), presets.yaml (a copy of the shipped
# expression presets), fast.yaml (landmarks, triangulate, fit on rig_prior.yaml), cal.yaml
# (calibrate first, on rig.yaml), expr.yaml (fast + masks + expressions), tex.yaml (fast + texture).
#
# Keys: id; pipeline (fast|cal); set (--set overrides); prepopulated (the run folder holds a
# valid earlier run of the same pipeline); via (inprocess|subprocess); out (the --out folder,
# relative to the project; default runs/<pipeline>; nothing in the project may change); corrupt (operations,
# paths relative to the project, applied in order); expect.file (path, relative to the project,
# that the error line names, or "--set KEY=VALUE" for a value an override gave) and expect.field
# (the field the line names right after it).
#
# Operations: delete PATH | truncate {file, keep: bytes} | write {file, text} |
# yaml_set {file, key: dotted.path (list indices as numbers), value} | yaml_del {file, key} |
# json_set {file, key, value} | resize_image {file, size: [w, h]} |
# landmarks_on_line {file} (every point moved onto the image diagonal) |
# fill_image {file, value} (every pixel set to value) | npz_scale {file, key, factor} |
# png_header_size {file, size: [w, h]} (the PNG header claims that size, the pixels stay) |
# npz_del {file, key} | copy {file, from} (the file replaced by a copy of another) |
# remap_image {file, values: {from: to}} | blur_image {file, ksize} | to_16bit {file} |
# to_grey {file} | convert_image {file, to, size (optional)} | mkdir PATH

# ------------------------------------------------------------------ rig.yaml
- id: rig_missing_image
  pipeline: fast
  via: subprocess
  corrupt: [{delete: rig/images/left.png}]
  expect: {file: rig/rig_prior.yaml, field: "cameras[2].image"}
- id: rig_truncated_image
  pipeline: fast
  set: [triangulate.overlays=true]
  prepopulated: true
  corrupt: [{truncate: {file: rig/images/center.png, keep: 300}}]
  expect: {file: rig/images/center.png, field: "cameras[1].image"}
- id: rig_image_wrong_size
  pipeline: fast
  set: [triangulate.overlays=true]
  corrupt: [{resize_image: {file: rig/images/center.png, size: [200, 150]}}]
  expect: {file: rig/images/center.png, field: "cameras[1].image"}
- id: rig_image_not_an_image
  pipeline: fast
  set: [triangulate.overlays=true]
  corrupt: [{write: {file: rig/images/right.png, text: "this is not a PNG\n"}}]
  expect: {file: rig/images/right.png, field: "cameras[0].image"}
- id: rig_mask_truncated
  pipeline: fast
  set: [fit.silhouette_rounds=1]
  prepopulated: true
  corrupt: [{truncate: {file: rig/masks/left.png, keep: 120}}]
  expect: {file: rig/masks/left.png, field: "cameras[2].mask"}
- id: rig_mask_wrong_size
  pipeline: fast
  set: [fit.silhouette_rounds=1]
  corrupt: [{resize_image: {file: rig/masks/right.png, size: [384, 383]}}]
  expect: {file: rig/masks/right.png, field: "cameras[0].mask"}
- id: rig_nan_focal_length
  pipeline: fast
  via: subprocess
  corrupt: [{yaml_set: {file: rig/rig_prior.yaml, key: cameras.0.K.0.0, value: .nan}}]
  expect: {file: rig/rig_prior.yaml, field: "cameras[0].K"}
- id: rig_inf_translation
  pipeline: fast
  prepopulated: true
  corrupt: [{yaml_set: {file: rig/rig_prior.yaml, key: cameras.1.t.2, value: .inf}}]
  expect: {file: rig/rig_prior.yaml, field: "cameras[1].t"}
- id: rig_negative_focal_length
  pipeline: fast
  corrupt: [{yaml_set: {file: rig/rig_prior.yaml, key: cameras.0.K.1.1, value: -1000.0}}]
  expect: {file: rig/rig_prior.yaml, field: "cameras[0].K"}
- id: rig_rotation_not_orthonormal
  pipeline: fast
  corrupt: [{yaml_set: {file: rig/rig_prior.yaml, key: cameras.2.R.0.0, value: 1.5}}]
  expect: {file: rig/rig_prior.yaml, field: "cameras[2].R"}
- id: rig_rotation_is_a_reflection
  pipeline: fast
  corrupt: [{yaml_set: {file: rig/rig_prior.yaml, key: cameras.2.R, value: [[-1, 0, 0], [0, 1, 0], [0, 0, 1]]}}]
  expect: {file: rig/rig_prior.yaml, field: "cameras[2].R"}
- id: rig_camera_behind_the_head
  pipeline: fast
  prepopulated: true
  corrupt: [{yaml_set: {file: rig/rig_prior.yaml, key: cameras.1.t.2, value: -1050.0}}]
  expect: {file: rig/rig_prior.yaml, field: "cameras[1]"}
- id: rig_K_wrong_shape
  pipeline: fast
  corrupt: [{yaml_set: {file: rig/rig_prior.yaml, key: cameras.0.K, value: [[1000, 0], [0, 1000]]}}]
  expect: {file: rig/rig_prior.yaml, field: "cameras[0].K"}
- id: rig_dist_wrong_length
  pipeline: fast
  corrupt: [{yaml_set: {file: rig/rig_prior.yaml, key: cameras.0.dist, value: [0.1]}}]
  expect: {file: rig/rig_prior.yaml, field: "cameras[0].dist"}
- id: rig_unknown_key
  pipeline: fast
  via: subprocess
  corrupt: [{yaml_set: {file: rig/rig_prior.yaml, key: cameras.0.focal, value: 1000}}]
  expect: {file: rig/rig_prior.yaml, field: "cameras[0].focal"}
- id: rig_wrong_type
  pipeline: fast
  corrupt: [{yaml_set: {file: rig/rig_prior.yaml, key: cameras.0.width, value: wide}}]
  expect: {file: rig/rig_prior.yaml, field: "cameras[0].width"}
- id: rig_zero_height
  pipeline: cal
  corrupt: [{yaml_set: {file: rig/rig.yaml, key: cameras.2.height, value: 0}}]
  expect: {file: rig/rig.yaml, field: "cameras[2].height"}
- id: rig_duplicate_camera_name
  pipeline: cal
  corrupt: [{yaml_set: {file: rig/rig.yaml, key: cameras.1.name, value: right}}]
  expect: {file: rig/rig.yaml, field: "cameras[1].name"}
- id: rig_no_cameras_key
  pipeline: cal
  corrupt: [{yaml_del: {file: rig/rig.yaml, key: cameras}}]
  expect: {file: rig/rig.yaml, field: "cameras"}
- id: rig_not_yaml
  pipeline: cal
  corrupt: [{write: {file: rig/rig.yaml, text: "cameras:\n  - {name: right, width: 384\n"}}]
  expect: {file: rig/rig.yaml, field: "line 3"}
- id: rig_units_not_mm
  pipeline: cal
  corrupt: [{yaml_set: {file: rig/rig.yaml, key: units, value: inch}}]
  expect: {file: rig/rig.yaml, field: "units"}
- id: rig_calibration_image_missing
  pipeline: cal
  prepopulated: true
  corrupt: [{delete: rig/calib/object_left.png}]
  expect: {file: rig/rig.yaml, field: "calibration.object.images.left"}
- id: rig_board_image_truncated
  pipeline: cal
  corrupt: [{truncate: {file: rig/calib/board_center_01.png, keep: 500}}]
  expect: {file: rig/calib/board_center_01.png, field: "calibration.board.images.center[1]"}
- id: rig_calibration_plane_axes_parallel
  pipeline: cal
  corrupt: [{yaml_set: {file: rig/rig.yaml, key: calibration.object.planes.0.y_axis, value: [1.0, 0.0, 0.0]}}]
  expect: {file: rig/rig.yaml, field: "calibration.object.planes[0]"}
- id: rig_board_square_negative
  pipeline: cal
  corrupt: [{yaml_set: {file: rig/rig.yaml, key: calibration.board.square_mm, value: -30}}]
  expect: {file: rig/rig.yaml, field: "calibration.board.square_mm"}

# ------------------------------------------------------------------ landmark files
- id: landmarks_outside_the_image
  pipeline: fast
  via: subprocess
  prepopulated: true
  corrupt: [{json_set: {file: rig/landmarks/left.json, key: "30", value: [5000.0, 10.0]}}]
  expect: {file: rig/landmarks/left.json, field: "30"}
- id: landmarks_nan
  pipeline: fast
  corrupt: [{json_set: {file: rig/landmarks/center.json, key: "8", value: [.nan, 100.0]}}]
  expect: {file: rig/landmarks/center.json, field: "8"}
- id: landmarks_unknown_name
  pipeline: fast
  corrupt: [{json_set: {file: rig/landmarks/right.json, key: nose_tip, value: [10.0, 10.0]}}]
  expect: {file: rig/landmarks/right.json, field: "nose_tip"}
- id: landmarks_wrong_type
  pipeline: fast
  corrupt: [{json_set: {file: rig/landmarks/right.json, key: "33", value: "here"}}]
  expect: {file: rig/landmarks/right.json, field: "33"}
- id: landmarks_not_json
  pipeline: fast
  corrupt: [{write: {file: rig/landmarks/right.json, text: "{\"30\": [1, 2],\n \"31\": [3, \n"}}]
  expect: {file: rig/landmarks/right.json, field: "line 3"}
- id: landmarks_not_an_object
  pipeline: fast
  corrupt: [{write: {file: rig/landmarks/right.json, text: "[[1, 2], [3, 4]]\n"}}]
  expect: {file: rig/landmarks/right.json, field: ""}
- id: landmarks_duplicated_name
  pipeline: fast
  prepopulated: true
  corrupt: [{write: {file: rig/landmarks/left.json, text: "{\"30\": [190.0, 200.0], \"31\": [180.0, 210.0], \"30\": [191.0, 201.0]}\n"}}]
  expect: {file: rig/landmarks/left.json, field: "30"}
- id: landmarks_all_collinear
  pipeline: fast
  prepopulated: true
  corrupt: [{landmarks_on_line: {file: rig/landmarks/center.json}}]
  expect: {file: rig/landmarks/center.json, field: ""}
- id: landmarks_too_few_views
  pipeline: fast
  corrupt:
    - {write: {file: rig/landmarks/left.json, text: "{}\n"}}
    - {write: {file: rig/landmarks/center.json, text: "{}\n"}}
  expect: {file: rig/rig_prior.yaml, field: "cameras"}
- id: landmarks_fit_subset_collinear
  pipeline: fast
  set: ["fit.landmarks=['27', '28', '29', '30']"]
  prepopulated: true
  corrupt: []
  expect: {file: "--set fit.landmarks=['27', '28', '29', '30']", field: "fit.landmarks"}

# ------------------------------------------------------------------ generic model cards
- id: card_missing_mesh
  pipeline: fast
  corrupt: [{delete: generic/generic_head.ply}]
  expect: {file: generic/generic_head.yaml, field: "mesh"}
- id: card_mesh_without_faces
  pipeline: fast
  via: subprocess
  corrupt:
    - {write: {file: generic/flat.obj, text: "v 0 0 0\nv 1 0 0\nv 0 1 0\n"}}
    - {yaml_set: {file: generic/generic_head.yaml, key: mesh, value: flat.obj}}
  expect: {file: generic/flat.obj, field: "faces"}
- id: card_mesh_index_out_of_range
  pipeline: fast
  corrupt:
    - {write: {file: generic/bad.obj, text: "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"}}
    - {yaml_set: {file: generic/generic_head.yaml, key: mesh, value: bad.obj}}
  expect: {file: generic/bad.obj, field: "faces"}
- id: card_mesh_nan_vertex
  pipeline: fast
  corrupt:
    - {write: {file: generic/nan.obj, text: "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n"}}
    - {yaml_set: {file: generic/generic_head.yaml, key: mesh, value: nan.obj}}
  expect: {file: generic/nan.obj, field: "vertices"}
- id: card_mesh_truncated_ply
  pipeline: fast
  prepopulated: true
  corrupt: [{truncate: {file: generic/generic_head.ply, keep: 4000}}]
  expect: {file: generic/generic_head.ply, field: ""}
- id: card_arrays_truncated
  pipeline: fast
  corrupt: [{truncate: {file: generic/generic_head.npz, keep: 2000}}]
  expect: {file: generic/generic_head.yaml, field: "arrays"}
- id: card_landmark_index_out_of_range
  pipeline: fast
  corrupt: [{yaml_set: {file: generic/generic_head.yaml, key: landmarks.30, value: 999999}}]
  expect: {file: generic/generic_head.yaml, field: "landmarks.30"}
- id: card_unknown_key
  pipeline: fast
  corrupt: [{yaml_set: {file: generic/generic_head.yaml, key: colour, value: red}}]
  expect: {file: generic/generic_head.yaml, field: "colour"}
- id: card_muscle_zone_too_wide
  pipeline: fast
  corrupt: [{yaml_set: {file: generic/generic_head.yaml, key: muscles.0.zone_deg, value: 270}}]
  expect: {file: generic/generic_head.yaml, field: "muscles.zygomatic_major_l.zone_deg"}
- id: card_jaw_weights_out_of_range
  pipeline: fast
  corrupt: [{npz_scale: {file: generic/generic_head.npz, key: jaw_weights, factor: 3.0}}]
  expect: {file: generic/generic_head.yaml, field: "arrays.jaw_weights"}

# ------------------------------------------------------------------ pipeline YAML
- id: pipeline_unknown_key
  pipeline: fast
  via: subprocess
  corrupt: [{yaml_set: {file: fast.yaml, key: fit.kernal, value: linear}}]
  expect: {file: fast.yaml, field: "fit.kernal"}
- id: pipeline_wrong_type
  pipeline: fast
  corrupt: [{yaml_set: {file: fast.yaml, key: fit.inner_radius_mm, value: big}}]
  expect: {file: fast.yaml, field: "fit.inner_radius_mm"}
- id: pipeline_unknown_stage
  pipeline: fast
  corrupt: [{yaml_set: {file: fast.yaml, key: stages.2, value: fitt}}]
  expect: {file: fast.yaml, field: "stages[2]"}
- id: pipeline_missing_rig
  pipeline: fast
  prepopulated: true
  corrupt: [{yaml_set: {file: fast.yaml, key: rig, value: rig/nope.yaml}}]
  expect: {file: fast.yaml, field: "rig"}
- id: pipeline_negative_value
  pipeline: fast
  corrupt: [{yaml_set: {file: fast.yaml, key: triangulate.outlier_px, value: -1}}]
  expect: {file: fast.yaml, field: "triangulate.outlier_px"}
- id: pipeline_stage_order
  pipeline: fast
  corrupt: [{yaml_set: {file: fast.yaml, key: stages, value: [triangulate, landmarks, fit]}}]
  expect: {file: fast.yaml, field: "stages"}
- id: pipeline_missing_upstream
  pipeline: fast
  corrupt: [{yaml_set: {file: fast.yaml, key: stages, value: [triangulate, fit]}}]
  expect: {file: fast.yaml, field: "stages"}
- id: pipeline_inf_value
  pipeline: fast
  prepopulated: true
  corrupt: [{yaml_set: {file: fast.yaml, key: fit.inner_radius_mm, value: .inf}}]
  expect: {file: fast.yaml, field: "fit.inner_radius_mm"}
- id: pipeline_bad_set_override
  pipeline: fast
  set: [fit.rbf.kernel=banana]
  corrupt: []
  expect: {file: "--set fit.rbf.kernel=banana", field: "fit.rbf.kernel"}
- id: pipeline_not_a_mapping
  pipeline: fast
  corrupt: [{write: {file: fast.yaml, text: "- landmarks\n- fit\n"}}]
  expect: {file: fast.yaml, field: ""}

# ------------------------------------------------------------------ expressions stage
- id: expressions_unknown_preset
  pipeline: expr
  set: ["expressions.presets=[neutral, grin]"]
  corrupt: []
  expect: {file: "--set expressions.presets=[neutral, grin]", field: "expressions.presets"}
- id: expressions_presets_file_missing
  pipeline: expr
  set: [expressions.presets_file=presets.yaml]
  corrupt: [{delete: presets.yaml}]
  expect: {file: "--set expressions.presets_file=presets.yaml", field: "expressions.presets_file"}
- id: expressions_presets_file_activation_above_one
  pipeline: expr
  set: [expressions.presets_file=presets.yaml]
  corrupt: [{yaml_set: {file: presets.yaml, key: presets.smile.muscles.zygomatic_major, value: 3.0}}]
  expect: {file: presets.yaml, field: "presets.smile.muscles.zygomatic_major"}
- id: expressions_presets_file_activation_nan
  pipeline: expr
  set: [expressions.presets_file=presets.yaml]
  corrupt: [{yaml_set: {file: presets.yaml, key: presets.smile.muscles.zygomatic_major, value: .nan}}]
  expect: {file: presets.yaml, field: "presets.smile.muscles.zygomatic_major"}
- id: expressions_presets_file_not_yaml
  pipeline: expr
  set: [expressions.presets_file=presets.yaml]
  corrupt: [{write: {file: presets.yaml, text: "presets: {smile: [\n"}}]
  expect: {file: presets.yaml, field: "line 2"}
- id: expressions_time_step_unstable
  pipeline: expr
  set: [expressions.rig.springs.dt=1.0]
  corrupt: []
  expect: {file: "--set expressions.rig.springs.dt=1.0", field: "expressions.rig.springs.dt"}
- id: expressions_unknown_region
  pipeline: expr
  set: ["expressions.rig.springs.pinned_regions=[skull, scalp]"]
  corrupt: []
  expect: {file: "--set expressions.rig.springs.pinned_regions=[skull, scalp]", field: "expressions.rig.springs.pinned_regions"}

# ------------------------------------------------------------------ masks stage
- id: masks_file_truncated
  pipeline: expr
  corrupt: [{truncate: {file: rig/masks/center.png, keep: 100}}]
  expect: {file: rig/masks/center.png, field: "cameras[1].mask"}
- id: masks_file_wrong_size
  pipeline: expr
  corrupt: [{resize_image: {file: rig/masks/left.png, size: [192, 192]}}]
  expect: {file: rig/masks/left.png, field: "cameras[2].mask"}
- id: masks_file_not_named
  pipeline: expr
  corrupt: [{yaml_del: {file: rig/rig_prior.yaml, key: cameras.0.mask}}]
  expect: {file: rig/rig_prior.yaml, field: "cameras[0].mask"}

# ------------------------------------------------------------------ texture stage
- id: texture_image_truncated
  pipeline: tex
  corrupt: [{truncate: {file: rig/images/left.png, keep: 700}}]
  expect: {file: rig/images/left.png, field: "cameras[2].image"}
- id: texture_mask_empty
  pipeline: tex
  via: subprocess
  corrupt: [{fill_image: {file: rig/masks/center.png, value: 0}}]
  expect: {file: rig/masks/center.png, field: "cameras[1].mask"}
- id: texture_unknown_warp_region
  pipeline: tex
  set: ["texture.warp_exclude_regions=[nowhere]"]
  corrupt: []
  expect: {file: "--set texture.warp_exclude_regions=[nowhere]", field: "texture.warp_exclude_regions"}
- id: texture_resolution_too_large
  pipeline: tex
  set: [texture.bake.resolution=100000]
  corrupt: []
  expect: {file: "--set texture.bake.resolution=100000", field: "texture.bake.resolution"}
- id: card_without_uv_atlas
  pipeline: tex
  corrupt: [{npz_del: {file: generic/generic_head.npz, key: uv}}]
  expect: {file: generic/generic_head.yaml, field: "arrays.uv"}

# ------------------------------------------------------------------ run folders (--out): owned, never the rig's
- id: runfolder_holds_the_users_files
  pipeline: fast
  via: subprocess
  corrupt:
    - {write: {file: runs/fast/notes.txt, text: "my notes\n"}}
    - {write: {file: runs/fast/export/my_scene.blend, text: "a scene\n"}}
    - {write: {file: runs/fast/fit/keep.txt, text: "keep me\n"}}
    - {write: {file: runs/fast/metrics.json, text: "{}\n"}}
  expect: {file: runs/fast, field: ""}
- id: runfolder_unmarked_run_with_a_users_file_added
  pipeline: fast
  prepopulated: true
  corrupt: [{delete: runs/fast/.workbench-run}, {write: {file: runs/fast/notes.txt, text: "my notes\n"}}]
  expect: {file: runs/fast, field: ""}
- id: runfolder_unmarked_with_a_stage_folder_without_manifest
  pipeline: fast
  prepopulated: true
  corrupt: [{delete: runs/fast/.workbench-run}, {delete: runs/fast/fit/manifest.json}]
  expect: {file: runs/fast, field: ""}
- id: runfolder_is_the_rig_folder
  pipeline: fast
  out: rig
  corrupt: []
  expect: {file: rig, field: ""}
- id: runfolder_holds_the_rig_folder
  pipeline: fast
  out: .
  corrupt: []
  expect: {file: ., field: ""}
- id: runfolder_is_the_generic_card_folder
  pipeline: fast
  out: generic
  corrupt: []
  expect: {file: generic, field: ""}
- id: runfolder_is_a_file
  pipeline: fast
  via: subprocess
  out: fast.yaml
  corrupt: []
  expect: {file: fast.yaml, field: ""}
- id: runfolder_under_a_file
  pipeline: fast
  out: fast.yaml/run
  corrupt: []
  expect: {file: fast.yaml/run, field: ""}
- id: runfolder_cannot_be_created
  pipeline: fast
  out: /proc/workbench-run
  corrupt: []
  expect: {file: /proc/workbench-run, field: ""}

# ------------------------------------------------------------------ image headers: checked before decoding
- id: rig_image_header_claims_a_huge_size
  pipeline: fast
  set: [triangulate.overlays=true]
  corrupt: [{png_header_size: {file: rig/images/center.png, size: [20000, 20000]}}]
  expect: {file: rig/images/center.png, field: "cameras[1].image"}
- id: rig_mask_header_claims_a_huge_size
  pipeline: fast
  set: [fit.silhouette_rounds=1]
  prepopulated: true
  corrupt: [{png_header_size: {file: rig/masks/right.png, size: [20000, 20000]}}]
  expect: {file: rig/masks/right.png, field: "cameras[0].mask"}

# ------------------------------------------------------------------ pipeline contradictions and escapes
- id: pipeline_lists_no_stage
  pipeline: fast
  via: subprocess
  corrupt: [{yaml_set: {file: fast.yaml, key: stages, value: []}}]
  expect: {file: fast.yaml, field: stages}
- id: pipeline_name_escapes_runs
  pipeline: fast
  prepopulated: true
  corrupt: [{yaml_set: {file: fast.yaml, key: name, value: ../../x}}]
  expect: {file: fast.yaml, field: name}
- id: pipeline_name_is_dot_dot
  pipeline: fast
  corrupt: [{yaml_set: {file: fast.yaml, key: name, value: ..}}]
  expect: {file: fast.yaml, field: name}
- id: calibrate_zhang_without_the_board
  pipeline: cal
  prepopulated: true
  corrupt: [{yaml_set: {file: cal.yaml, key: calibrate, value: {method: zhang, use_board: false}}}]
  expect: {file: cal.yaml, field: calibrate.use_board}

# ------------------------------------------------------------------ messages name what the user wrote
- id: pipeline_stage_listed_twice
  pipeline: fast
  corrupt: [{yaml_set: {file: fast.yaml, key: stages, value: [landmarks, landmarks, triangulate, fit]}}]
  expect: {file: fast.yaml, field: stages}
- id: pipeline_rig_is_the_rig_folder
  pipeline: fast
  corrupt: [{yaml_set: {file: fast.yaml, key: rig, value: rig}}]
  expect: {file: fast.yaml, field: rig}
- id: pipeline_section_is_not_a_mapping
  pipeline: fast
  corrupt: [{yaml_set: {file: fast.yaml, key: fit, value: 3}}]
  expect: {file: fast.yaml, field: fit}
- id: pipeline_union_value_of_the_wrong_type
  pipeline: fast
  corrupt: [{yaml_set: {file: fast.yaml, key: fit.rbf, value: {smoothing: lots}}}]
  expect: {file: fast.yaml, field: fit.rbf.smoothing}
- id: pipeline_list_item_of_the_wrong_type
  pipeline: fast
  corrupt: [{yaml_set: {file: fast.yaml, key: fit.landmarks, value: ["30", 31]}}]
  expect: {file: fast.yaml, field: "fit.landmarks[1]"}
- id: pipeline_set_value_names_the_set
  pipeline: fast
  via: subprocess
  set: [fit.rbf.smoothing=-1]
  corrupt: []
  expect: {file: "--set fit.rbf.smoothing=-1", field: fit.rbf.smoothing}

# ------------------------------------------------------------------ calibration not determined (calibrate.sigma.*)
- id: calibrate_toy_rig_not_determined_to_the_default_bounds
  pipeline: cal
  set: [calibrate.allow_weak=false]
  corrupt: []
  expect: {file: rig/rig.yaml, field: "cameras[0]"}
- id: calibrate_camera_whose_board_views_show_no_board
  pipeline: cal
  via: subprocess
  set: [calibrate.allow_weak=false, calibrate.max_sigma_pp_px=20, calibrate.max_sigma_center_mm=10]
  corrupt:
    - {copy: {file: rig/calib/board_left_00.png, from: rig/images/left.png}}
    - {copy: {file: rig/calib/board_left_01.png, from: rig/images/left.png}}
  expect: {file: rig/rig.yaml, field: "cameras[2]"}

# ------------------------------------------------------------------ checks before work: every camera's image, mask, landmarks
- id: mask_all_white
  pipeline: fast
  via: subprocess
  corrupt: [{fill_image: {file: rig/masks/left.png, value: 255}}]
  expect: {file: rig/masks/left.png, field: "cameras[2].mask"}
- id: mask_all_black_in_a_run_that_calibrates_first
  pipeline: cal
  corrupt: [{fill_image: {file: rig/masks/right.png, value: 0}}]
  expect: {file: rig/masks/right.png, field: "cameras[0].mask"}
- id: mask_values_zero_and_one
  pipeline: fast
  corrupt: [{remap_image: {file: rig/masks/center.png, values: {255: 1}}}]
  expect: {file: rig/masks/center.png, field: "cameras[1].mask"}
- id: mask_zero_bytes
  pipeline: tex
  corrupt: [{truncate: {file: rig/masks/left.png, keep: 0}}]
  expect: {file: rig/masks/left.png, field: "cameras[2].mask"}
- id: mask_with_grey_edges
  pipeline: fast
  prepopulated: true
  corrupt: [{blur_image: {file: rig/masks/right.png, ksize: 5}}]
  expect: {file: rig/masks/right.png, field: "cameras[0].mask"}
- id: mask_16_bit
  pipeline: fast
  corrupt: [{to_16bit: {file: rig/masks/center.png}}]
  expect: {file: rig/masks/center.png, field: "cameras[1].mask"}
- id: mask_inverted
  pipeline: fast
  corrupt: [{remap_image: {file: rig/masks/left.png, values: {0: 255, 255: 0}}}]
  expect: {file: rig/masks/left.png, field: "cameras[2].mask"}
- id: mask_of_the_heldout_camera_full
  pipeline: fast
  corrupt: [{fill_image: {file: rig/masks/heldout.png, value: 255}}]
  expect: {file: rig/masks/heldout.png, field: "cameras[3].mask"}
- id: image_16_bit
  pipeline: fast
  corrupt: [{to_16bit: {file: rig/images/right.png}}]
  expect: {file: rig/images/right.png, field: "cameras[0].image"}
- id: image_greyscale_for_the_texture
  pipeline: tex
  via: subprocess
  corrupt: [{to_grey: {file: rig/images/left.png}}]
  expect: {file: rig/images/left.png, field: "cameras[2].image"}
- id: image_of_the_heldout_camera_truncated
  pipeline: fast
  corrupt: [{truncate: {file: rig/images/heldout.png, keep: 5000}}]
  expect: {file: rig/images/heldout.png, field: "cameras[3].image"}
- id: image_jpeg_of_the_wrong_size
  pipeline: fast
  corrupt:
    - {convert_image: {file: rig/images/center.png, to: rig/images/center.jpg, size: [300, 300]}}
    - {yaml_set: {file: rig/rig_prior.yaml, key: cameras.1.image, value: images/center.jpg}}
  expect: {file: rig/images/center.jpg, field: "cameras[1].image"}
- id: image_jpeg_truncated
  pipeline: fast
  corrupt:
    - {convert_image: {file: rig/images/center.png, to: rig/images/center.jpg}}
    - {truncate: {file: rig/images/center.jpg, keep: 4000}}
    - {yaml_set: {file: rig/rig_prior.yaml, key: cameras.1.image, value: images/center.jpg}}
  expect: {file: rig/images/center.jpg, field: "cameras[1].image"}
- id: landmarks_off_the_head
  pipeline: fast
  prepopulated: true
  corrupt: [{json_set: {file: rig/landmarks/left.json, key: "30", value: [6.0, 6.0]}}]
  expect: {file: rig/landmarks/left.json, field: "30"}

# ------------------------------------------------------------------ more rig, landmark and pipeline values
- id: rig_nan_distortion
  pipeline: fast
  corrupt: [{yaml_set: {file: rig/rig_prior.yaml, key: cameras.0.dist.0, value: .nan}}]
  expect: {file: rig/rig_prior.yaml, field: "cameras[0].dist"}
- id: rig_nan_rotation
  pipeline: fast
  corrupt: [{yaml_set: {file: rig/rig_prior.yaml, key: cameras.2.R.1.1, value: .nan}}]
  expect: {file: rig/rig_prior.yaml, field: "cameras[2].R"}
- id: rig_unknown_camera_model
  pipeline: cal
  corrupt: [{yaml_set: {file: rig/rig.yaml, key: cameras.0.model, value: FISHEYE}}]
  expect: {file: rig/rig.yaml, field: "cameras[0].model"}
- id: rig_unknown_camera_role
  pipeline: fast
  corrupt: [{yaml_set: {file: rig/rig_prior.yaml, key: cameras.3.role, value: spare}}]
  expect: {file: rig/rig_prior.yaml, field: "cameras[3].role"}
- id: rig_negative_width
  pipeline: fast
  corrupt: [{yaml_set: {file: rig/rig_prior.yaml, key: cameras.0.width, value: -384}}]
  expect: {file: rig/rig_prior.yaml, field: "cameras[0].width"}
- id: rig_board_images_of_an_unknown_camera
  pipeline: cal
  corrupt: [{yaml_set: {file: rig/rig.yaml, key: calibration.board.images.nobody, value: [calib/board_left_00.png]}}]
  expect: {file: rig/rig.yaml, field: "calibration.board.images.nobody"}
- id: rig_landmarks_path_is_a_folder
  pipeline: fast
  corrupt: [{delete: rig/landmarks/left.json}, {mkdir: rig/landmarks/left.json}]
  expect: {file: rig/rig_prior.yaml, field: "cameras[2].landmarks"}
- id: landmarks_empty_file
  pipeline: fast
  corrupt: [{write: {file: rig/landmarks/center.json, text: ""}}]
  expect: {file: rig/landmarks/center.json, field: "line 1"}
- id: landmarks_three_coordinates
  pipeline: fast
  corrupt: [{json_set: {file: rig/landmarks/right.json, key: "36", value: [100.0, 120.0, 1.0]}}]
  expect: {file: rig/landmarks/right.json, field: "36"}
- id: pipeline_calibration_bound_not_positive
  pipeline: cal
  set: [calibrate.max_sigma_pp_px=0]
  corrupt: []
  expect: {file: "--set calibrate.max_sigma_pp_px=0", field: calibrate.max_sigma_pp_px}
- id: rig_calibration_object_image_of_the_wrong_size
  pipeline: cal
  corrupt: [{resize_image: {file: rig/calib/object_center.png, size: [200, 200]}}]
  expect: {file: rig/calib/object_center.png, field: "calibration.object.images.center"}
- id: rig_board_image_16_bit
  pipeline: cal
  prepopulated: true
  corrupt: [{to_16bit: {file: rig/calib/board_right_00.png}}]
  expect: {file: rig/calib/board_right_00.png, field: "calibration.board.images.right[0]"}
