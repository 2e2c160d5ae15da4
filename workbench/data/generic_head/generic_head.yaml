format: workbench-generic-model/1
mesh: generic_head.ply
mesh_units: mm
arrays: generic_head.npz
uv_from_mesh: false
landmarks: {'0': 1133, '1': 1434, '2': 2002, '3': 2195, '4': 2972, '5': 4573, '6': 6267, '7': 9017, '8': 11530, '9': 14270,
  '10': 16700, '11': 18387, '12': 19989, '13': 21083, '14': 21355, '15': 21943, '16': 22169, '17': 2700, '18': 4100, '19': 5702,
  '20': 7123, '21': 9714, '22': 13669, '23': 15897, '24': 17635, '25': 19451, '26': 20596, '27': 11779, '28': 11619, '29': 11768,
  '30': 11760, '31': 9279, '32': 10767, '33': 11436, '34': 12675, '35': 13980, '36': 4484, '37': 5249, '38': 6964, '39': 8798,
  '40': 6832, '41': 5384, '42': 14904, '43': 16488, '44': 18019, '45': 18923, '46': 18005, '47': 16324, '48': 7344, '49': 8527,
  '50': 10161, '51': 11572, '52': 12666, '53': 14520, '54': 16146, '55': 14812, '56': 13346, '57': 11391, '58': 9775, '59': 8495,
  '60': 7896, '61': 9991, '62': 11416, '63': 13583, '64': 15443, '65': 13578, '66': 11413, '67': 9797, ear_r_tragus: 1321,
  ear_r_helix_top: 403, ear_r_lobule: 693, ear_l_tragus: 21926, ear_l_helix_top: 22913, ear_l_lobule: 22544}
jaw_axis:
- [-56.0, -18.0, 2.0]
- [56.0, -18.0, 2.0]
muscles:
- name: zygomatic_major_l
  type: linear
  attachment: [59.335789, -19.430632, 61.466277]
  insertion: [22.706863, -68.666367, 91.900017]
  zone_deg: 40.0
  rs_mm: 68.498527
  rf_mm: 86.498527
- name: zygomatic_major_r
  type: linear
  attachment: [-59.335789, -19.430632, 61.466277]
  insertion: [-22.706863, -68.666367, 91.900017]
  zone_deg: 40.0
  rs_mm: 68.498527
  rf_mm: 86.498527
- name: levator_labii_superioris_l
  type: linear
  attachment: [31.524737, -16.548871, 84.156612]
  insertion: [12.306818, -58.580563, 105.198326]
  zone_deg: 35.0
  rs_mm: 50.781347
  rf_mm: 68.781347
- name: levator_labii_superioris_r
  type: linear
  attachment: [-31.524737, -16.548871, 84.156612]
  insertion: [-12.306818, -58.580563, 105.198326]
  zone_deg: 35.0
  rs_mm: 50.781347
  rf_mm: 68.781347
- name: depressor_anguli_oris_l
  type: linear
  attachment: [33.805892, -93.786285, 70.391914]
  insertion: [23.750481, -71.644859, 93.738747]
  zone_deg: 35.0
  rs_mm: 33.710957
  rf_mm: 51.710957
- name: depressor_anguli_oris_r
  type: linear
  attachment: [-33.805892, -93.786285, 70.391914]
  insertion: [-23.750481, -71.644859, 93.738747]
  zone_deg: 35.0
  rs_mm: 33.710957
  rf_mm: 51.710957
- name: frontalis_inner_l
  type: linear
  attachment: [12.483422, 60.719433, 76.266739]
  insertion: [15.133794, 30.447826, 95.008224]
  zone_deg: 40.0
  rs_mm: 35.702072
  rf_mm: 53.702072
- name: frontalis_inner_r
  type: linear
  attachment: [-12.483422, 60.719433, 76.266739]
  insertion: [-15.133794, 30.447826, 95.008224]
  zone_deg: 40.0
  rs_mm: 35.702072
  rf_mm: 53.702072
- name: frontalis_outer_l
  type: linear
  attachment: [38.46613, 61.925826, 60.106945]
  insertion: [46.579121, 29.051241, 77.641464]
  zone_deg: 40.0
  rs_mm: 38.131593
  rf_mm: 56.131593
- name: frontalis_outer_r
  type: linear
  attachment: [-38.46613, 61.925826, 60.106945]
  insertion: [-46.579121, 29.051241, 77.641464]
  zone_deg: 40.0
  rs_mm: 38.131593
  rf_mm: 56.131593
- name: corrugator_l
  type: linear
  attachment: [4.39091, 1.854895, 92.770808]
  insertion: [30.76123, 28.016743, 91.109871]
  zone_deg: 40.0
  rs_mm: 37.18326
  rf_mm: 55.18326
- name: corrugator_r
  type: linear
  attachment: [-4.39091, 1.854895, 92.770808]
  insertion: [-30.76123, 28.016743, 91.109871]
  zone_deg: 40.0
  rs_mm: 37.18326
  rf_mm: 55.18326
- name: risorius_l
  type: linear
  attachment: [53.541466, -65.169521, 47.374396]
  insertion: [23.809353, -69.184135, 91.900055]
  zone_deg: 30.0
  rs_mm: 53.690315
  rf_mm: 71.690315
- name: risorius_r
  type: linear
  attachment: [-53.541466, -65.169521, 47.374396]
  insertion: [-23.809353, -69.184135, 91.900055]
  zone_deg: 30.0
  rs_mm: 53.690315
  rf_mm: 71.690315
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
- name: depressor_labii_inferioris_l
  type: linear
  attachment: [17.72205, -98.332136, 87.147929]
  insertion: [9.945674, -78.883446, 102.818748]
  zone_deg: 35.0
  rs_mm: 26.159093
  rf_mm: 34.159093
- name: depressor_labii_inferioris_r
  type: linear
  attachment: [-17.72205, -98.332136, 87.147929]
  insertion: [-9.945674, -78.883446, 102.818748]
  zone_deg: 35.0
  rs_mm: 26.159093
  rf_mm: 34.159093
- name: buccinator_l
  type: linear
  attachment: [47.9989, -66.538119, 63.323571]
  insertion: [23.809353, -69.184135, 91.900055]
  zone_deg: 25.0
  rs_mm: 37.533332
  rf_mm: 47.533332
- name: buccinator_r
  type: linear
  attachment: [-47.9989, -66.538119, 63.323571]
  insertion: [-23.809353, -69.184135, 91.900055]
  zone_deg: 25.0
  rs_mm: 37.533332
  rf_mm: 47.533332
- name: levator_labii_superioris_alaeque_nasi_l
  type: linear
  attachment: [8.569862, -8.44826, 92.118179]
  insertion: [17.451082, -44.321857, 99.913658]
  zone_deg: 25.0
  rs_mm: 37.769837
  rf_mm: 45.769837
- name: levator_labii_superioris_alaeque_nasi_r
  type: linear
  attachment: [-8.569862, -8.44826, 92.118179]
  insertion: [-17.451082, -44.321857, 99.913658]
  zone_deg: 25.0
  rs_mm: 37.769837
  rf_mm: 45.769837
- name: procerus_l
  type: linear
  attachment: [2.628448, -4.775117, 97.999922]
  insertion: [3.003847, 27.942133, 96.493782]
  zone_deg: 20.0
  rs_mm: 32.754051
  rf_mm: 42.754051
- name: procerus_r
  type: linear
  attachment: [-2.628448, -4.775117, 97.999922]
  insertion: [-3.003847, 27.942133, 96.493782]
  zone_deg: 20.0
  rs_mm: 32.754051
  rf_mm: 42.754051
- name: platysma_l
  type: sheet
  attachment: [43.517381, -114.754285, 78.070956]
  insertion: [29.213968, -73.88739, 90.331024]
  width_axis: [-0.931203, -0.35308, 0.090529]
  width_mm: 34.0
  rf_mm: 63.0
  depth_mm: 12.0
- name: platysma_r
  type: sheet
  attachment: [-43.517381, -114.754285, 78.070956]
  insertion: [-29.213968, -73.88739, 90.331024]
  width_axis: [0.931203, -0.35308, 0.090529]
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
  center: [30.760517, 0.042069, 82.578571]
  axes:
  - [0.988098, 0.069418, -0.13727]
  - [-0.070082, 0.997541, 0.0]
  - [0.136932, 0.00962, 0.990534]
  semi_axes_mm: [22.922847, 31.121557]
- name: orbicularis_oculi_r
  type: sphincter
  center: [-30.760517, 0.042069, 82.578571]
  axes:
  - [0.988098, -0.069418, 0.13727]
  - [0.070082, 0.997541, 0.0]
  - [-0.136932, 0.00962, 0.990534]
  semi_axes_mm: [22.922847, 31.121557]
