format: workbench-generic-model/1
mesh: generic_head.ply
mesh_units: mm
arrays: generic_head.npz
uv_from_mesh: false
landmarks: {'0': 1127, '1': 1422, '2': 1983, '3': 2290, '4': 2988, '5': 4594, '6': 6266, '7': 9017, '8': 11534, '9': 14284,
  '10': 16705, '11': 18550, '12': 20148, '13': 21066, '14': 21256, '15': 21846, '16': 22172, '17': 2703, '18': 3979, '19': 5421,
  '20': 7452, '21': 9532, '22': 13676, '23': 15709, '24': 17538, '25': 19183, '26': 20591, '27': 11795, '28': 11787, '29': 11782,
  '30': 11772, '31': 9473, '32': 10572, '33': 11588, '34': 12703, '35': 13807, '36': 3972, '37': 4671, '38': 6195, '39': 7816,
  '40': 6461, '41': 4780, '42': 15673, '43': 17141, '44': 18771, '45': 19301, '46': 18597, '47': 16878, '48': 7367, '49': 8555,
  '50': 10166, '51': 11576, '52': 12694, '53': 14531, '54': 16139, '55': 14815, '56': 13387, '57': 11385, '58': 9780, '59': 8523,
  '60': 7938, '61': 9807, '62': 11410, '63': 13228, '64': 15409, '65': 13595, '66': 11407, '67': 9802, ear_r_tragus: 1308,
  ear_r_helix_top: 403, ear_r_lobule: 693, ear_l_tragus: 21930, ear_l_helix_top: 22913, ear_l_lobule: 22544}
jaw_axis:
- [-56.0, -18.0, 2.0]
- [56.0, -18.0, 2.0]
muscles:
- name: zygomatic_major_l
  type: linear
  attachment: [60.086564, -21.145178, 59.402404]
  insertion: [22.709925, -68.66568, 91.900291]
  zone_deg: 40.0
  rs_mm: 68.639084
  rf_mm: 86.639084
- name: zygomatic_major_r
  type: linear
  attachment: [-60.086564, -21.145178, 59.402404]
  insertion: [-22.709925, -68.66568, 91.900291]
  zone_deg: 40.0
  rs_mm: 68.639084
  rf_mm: 86.639084
- name: levator_labii_superioris_l
  type: linear
  attachment: [35.426787, -16.680099, 83.622714]
  insertion: [12.306818, -58.580563, 105.198326]
  zone_deg: 35.0
  rs_mm: 52.494656
  rf_mm: 70.494656
- name: levator_labii_superioris_r
  type: linear
  attachment: [-35.426787, -16.680099, 83.622714]
  insertion: [-12.306818, -58.580563, 105.198326]
  zone_deg: 35.0
  rs_mm: 52.494656
  rf_mm: 70.494656
- name: depressor_anguli_oris_l
  type: linear
  attachment: [33.813738, -93.799674, 70.356794]
  insertion: [23.750481, -71.644859, 93.738747]
  zone_deg: 35.0
  rs_mm: 33.746417
  rf_mm: 51.746417
- name: depressor_anguli_oris_r
  type: linear
  attachment: [-33.813738, -93.799674, 70.356794]
  insertion: [-23.750481, -71.644859, 93.738747]
  zone_deg: 35.0
  rs_mm: 33.746417
  rf_mm: 51.746417
- name: frontalis_inner_l
  type: linear
  attachment: [12.510184, 60.764548, 76.232385]
  insertion: [15.128406, 30.444759, 94.884789]
  zone_deg: 40.0
  rs_mm: 35.693933
  rf_mm: 53.693933
- name: frontalis_inner_r
  type: linear
  attachment: [-12.510184, 60.764548, 76.232385]
  insertion: [-15.128406, 30.444759, 94.884789]
  zone_deg: 40.0
  rs_mm: 35.693933
  rf_mm: 53.693933
- name: frontalis_outer_l
  type: linear
  attachment: [38.418297, 61.93946, 60.146329]
  insertion: [46.200756, 29.025959, 77.334641]
  zone_deg: 40.0
  rs_mm: 37.938151
  rf_mm: 55.938151
- name: frontalis_outer_r
  type: linear
  attachment: [-38.418297, 61.93946, 60.146329]
  insertion: [-46.200756, 29.025959, 77.334641]
  zone_deg: 40.0
  rs_mm: 37.938151
  rf_mm: 55.938151
- name: corrugator_l
  type: linear
  attachment: [4.884831, 2.432527, 93.692622]
  insertion: [30.580439, 27.885426, 90.848557]
  zone_deg: 40.0
  rs_mm: 36.279512
  rf_mm: 54.279512
- name: corrugator_r
  type: linear
  attachment: [-4.884831, 2.432527, 93.692622]
  insertion: [-30.580439, 27.885426, 90.848557]
  zone_deg: 40.0
  rs_mm: 36.279512
  rf_mm: 54.279512
- name: risorius_l
  type: linear
  attachment: [54.121939, -65.231023, 47.574868]
  insertion: [23.809294, -69.184044, 91.900063]
  zone_deg: 30.0
  rs_mm: 53.844273
  rf_mm: 71.844273
- name: risorius_r
  type: linear
  attachment: [-54.121939, -65.231023, 47.574868]
  insertion: [-23.809294, -69.184044, 91.900063]
  zone_deg: 30.0
  rs_mm: 53.844273
  rf_mm: 71.844273
- name: mentalis_l
  type: linear
  attachment: [6.370778, -77.389771, 96.784404]
  insertion: [11.811694, -100.244713, 97.067947]
  zone_deg: 45.0
  rs_mm: 23.495369
  rf_mm: 41.495369
- name: mentalis_r
  type: linear
  attachment: [-6.370778, -77.389771, 96.784404]
  insertion: [-11.811694, -100.244713, 97.067947]
  zone_deg: 45.0
  rs_mm: 23.495369
  rf_mm: 41.495369
- name: platysma_l
  type: sheet
  attachment: [43.536682, -114.774549, 78.052691]
  insertion: [29.233269, -73.907654, 90.312759]
  width_axis: [-0.931182, -0.353107, 0.090644]
  width_mm: 34.0
  rf_mm: 63.0
  depth_mm: 12.0
- name: platysma_r
  type: sheet
  attachment: [-43.536682, -114.774549, 78.052691]
  insertion: [-29.233269, -73.907654, 90.312759]
  width_axis: [0.931182, -0.353107, 0.090644]
  width_mm: 34.0
  rf_mm: 63.0
  depth_mm: 12.0
- name: orbicularis_oris
  type: sphincter
  center: [0.0, -68.599498, 94.86758]
  axes:
  - [1.0, 0.0, 0.0]
  - [0.0, 1.0, 0.0]
  - [0.0, 0.0, 1.0]
  semi_axes_mm: [30.810892, 17.353624]
- name: orbicularis_oculi_l
  type: sphincter
  center: [35.389285, -0.65383, 82.82378]
  axes:
  - [0.953126, -0.092299, -0.288151]
  - [0.096387, 0.995344, 0.0]
  - [0.286809, -0.027774, 0.957585]
  semi_axes_mm: [22.941675, 31.52972]
- name: orbicularis_oculi_r
  type: sphincter
  center: [-35.389285, -0.65383, 82.82378]
  axes:
  - [0.953126, 0.092299, 0.288151]
  - [-0.096387, 0.995344, 0.0]
  - [-0.286809, -0.027774, 0.957585]
  semi_axes_mm: [22.941675, 31.52972]
