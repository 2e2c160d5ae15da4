format: workbench-generic-model/1
mesh: generic_head.ply
mesh_units: mm
arrays: generic_head.npz
uv_from_mesh: false
landmarks: {'0': 1128, '1': 1423, '2': 1984, '3': 2291, '4': 2991, '5': 4566, '6': 6264, '7': 9015, '8': 11535, '9': 14288,
  '10': 16712, '11': 18574, '12': 20143, '13': 21064, '14': 21257, '15': 21846, '16': 22172, '17': 2705, '18': 3982, '19': 5415,
  '20': 7437, '21': 9532, '22': 13679, '23': 15727, '24': 17552, '25': 19183, '26': 20587, '27': 11796, '28': 11788, '29': 11783,
  '30': 11773, '31': 9472, '32': 10573, '33': 11589, '34': 12704, '35': 13809, '36': 4634, '37': 5536, '38': 6714, '39': 8401,
  '40': 6842, '41': 5524, '42': 15074, '43': 16625, '44': 17913, '45': 18793, '46': 18031, '47': 16490, '48': 7351, '49': 8549,
  '50': 10167, '51': 11577, '52': 12695, '53': 14535, '54': 16158, '55': 14819, '56': 13389, '57': 11386, '58': 9781, '59': 8517,
  '60': 7911, '61': 9631, '62': 11411, '63': 13604, '64': 15431, '65': 13598, '66': 11408, '67': 9803, ear_r_tragus: 1309,
  ear_r_helix_top: 403, ear_r_lobule: 694, ear_l_tragus: 21930, ear_l_helix_top: 22913, ear_l_lobule: 22544}
jaw_axis:
- [-56.0, -18.0, 2.0]
- [56.0, -18.0, 2.0]
muscles:
- name: zygomatic_major_l
  type: linear
  attachment: [59.041754, -19.353719, 61.804167]
  insertion: [22.709925, -68.66568, 91.900291]
  zone_deg: 40.0
  rs_mm: 68.245498
  rf_mm: 86.245498
- name: zygomatic_major_r
  type: linear
  attachment: [-59.041754, -19.353719, 61.804167]
  insertion: [-22.709925, -68.66568, 91.900291]
  zone_deg: 40.0
  rs_mm: 68.245498
  rf_mm: 86.245498
- name: levator_labii_superioris_l
  type: linear
  attachment: [31.780853, -16.619789, 84.673162]
  insertion: [12.306818, -58.580563, 105.198326]
  zone_deg: 35.0
  rs_mm: 50.608566
  rf_mm: 68.608566
- name: levator_labii_superioris_r
  type: linear
  attachment: [-31.780853, -16.619789, 84.673162]
  insertion: [-12.306818, -58.580563, 105.198326]
  zone_deg: 35.0
  rs_mm: 50.608566
  rf_mm: 68.608566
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
  insertion: [23.809303, -69.184029, 91.900055]
  zone_deg: 30.0
  rs_mm: 53.84426
  rf_mm: 71.84426
- name: risorius_r
  type: linear
  attachment: [-54.121939, -65.231023, 47.574868]
  insertion: [-23.809303, -69.184029, 91.900055]
  zone_deg: 30.0
  rs_mm: 53.84426
  rf_mm: 71.84426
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
  center: [30.954181, -0.11277, 83.175064]
  axes:
  - [0.992277, 0.066492, -0.104712]
  - [-0.06686, 0.997762, 0.0]
  - [0.104478, 0.007001, 0.994503]
  semi_axes_mm: [21.653111, 30.988661]
- name: orbicularis_oculi_r
  type: sphincter
  center: [-30.954181, -0.11277, 83.175064]
  axes:
  - [0.992277, -0.066492, 0.104712]
  - [0.06686, 0.997762, 0.0]
  - [-0.104478, 0.007001, 0.994503]
  semi_axes_mm: [21.653111, 30.988661]
