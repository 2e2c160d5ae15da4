format: workbench-generic-model/1
mesh: generic_head.ply
mesh_units: mm
arrays: generic_head.npz
uv_from_mesh: false
landmarks: {'0': 1088, '1': 1419, '2': 2044, '3': 2224, '4': 3168, '5': 5006, '6': 6223, '7': 9190, '8': 11565, '9': 14038,
  '10': 16569, '11': 18353, '12': 20172, '13': 21060, '14': 21280, '15': 21817, '16': 22134, '17': 2949, '18': 4199, '19': 5512,
  '20': 7578, '21': 9786, '22': 13190, '23': 15649, '24': 17513, '25': 19125, '26': 20483, '27': 11644, '28': 11790, '29': 11784,
  '30': 11630, '31': 9735, '32': 10854, '33': 11606, '34': 12634, '35': 13780, '36': 4189, '37': 4923, '38': 6388, '39': 8174,
  '40': 6635, '41': 5048, '42': 15423, '43': 17017, '44': 18416, '45': 19112, '46': 18248, '47': 16630, '48': 7505, '49': 8914,
  '50': 10528, '51': 11597, '52': 12313, '53': 14247, '54': 15972, '55': 14393, '56': 13087, '57': 11724, '58': 10164, '59': 8871,
  '60': 8308, '61': 10016, '62': 11454, '63': 13109, '64': 15354, '65': 13105, '66': 11296, '67': 10007, ear_r_tragus: 1328,
  ear_r_helix_top: 386, ear_r_lobule: 666, ear_l_tragus: 21947, ear_l_helix_top: 22936, ear_l_lobule: 22470}
jaw_axis:
- [-56.0, -18.0, 2.0]
- [56.0, -18.0, 2.0]
muscles:
- name: zygomatic_major_l
  type: linear
  attachment: [51.498359, -21.945712, 55.446151]
  insertion: [22.991465, -67.572548, 91.900002]
  zone_deg: 40.0
  rs_mm: 64.987186
  rf_mm: 82.987186
- name: zygomatic_major_r
  type: linear
  attachment: [-51.498359, -21.945712, 55.446151]
  insertion: [-22.991465, -67.572548, 91.900002]
  zone_deg: 40.0
  rs_mm: 64.987186
  rf_mm: 82.987186
- name: levator_labii_superioris_l
  type: linear
  attachment: [34.572498, -17.113207, 81.057447]
  insertion: [12.161539, -58.554905, 104.56353]
  zone_deg: 35.0
  rs_mm: 52.651698
  rf_mm: 70.651698
- name: levator_labii_superioris_r
  type: linear
  attachment: [-34.572498, -17.113207, 81.057447]
  insertion: [-12.161539, -58.554905, 104.56353]
  zone_deg: 35.0
  rs_mm: 52.651698
  rf_mm: 70.651698
- name: depressor_anguli_oris_l
  type: linear
  attachment: [32.425607, -92.672609, 69.476706]
  insertion: [22.991465, -71.572548, 91.900002]
  zone_deg: 35.0
  rs_mm: 32.202792
  rf_mm: 50.202792
- name: depressor_anguli_oris_r
  type: linear
  attachment: [-32.425607, -92.672609, 69.476706]
  insertion: [-22.991465, -71.572548, 91.900002]
  zone_deg: 35.0
  rs_mm: 32.202792
  rf_mm: 50.202792
- name: frontalis_inner_l
  type: linear
  attachment: [14.552194, 65.494632, 83.659966]
  insertion: [15.276789, 30.75165, 95.825631]
  zone_deg: 40.0
  rs_mm: 36.818518
  rf_mm: 54.818518
- name: frontalis_inner_r
  type: linear
  attachment: [-14.552194, 65.494632, 83.659966]
  insertion: [-15.276789, 30.75165, 95.825631]
  zone_deg: 40.0
  rs_mm: 36.818518
  rf_mm: 54.818518
- name: frontalis_outer_l
  type: linear
  attachment: [41.657921, 64.486607, 63.362116]
  insertion: [47.8596, 29.951841, 78.710892]
  zone_deg: 40.0
  rs_mm: 38.297465
  rf_mm: 56.297465
- name: frontalis_outer_r
  type: linear
  attachment: [-41.657921, 64.486607, 63.362116]
  insertion: [-47.8596, 29.951841, 78.710892]
  zone_deg: 40.0
  rs_mm: 38.297465
  rf_mm: 56.297465
- name: corrugator_l
  type: linear
  attachment: [5.657728, 3.490339, 96.191418]
  insertion: [30.344887, 27.690224, 90.301292]
  zone_deg: 40.0
  rs_mm: 35.068273
  rf_mm: 53.068273
- name: corrugator_r
  type: linear
  attachment: [-5.657728, 3.490339, 96.191418]
  insertion: [-30.344887, 27.690224, 90.301292]
  zone_deg: 40.0
  rs_mm: 35.068273
  rf_mm: 53.068273
- name: risorius_l
  type: linear
  attachment: [51.021231, -64.474206, 45.925833]
  insertion: [23.991465, -69.072548, 91.900002]
  zone_deg: 30.0
  rs_mm: 53.529218
  rf_mm: 71.529218
- name: risorius_r
  type: linear
  attachment: [-51.021231, -64.474206, 45.925833]
  insertion: [-23.991465, -69.072548, 91.900002]
  zone_deg: 30.0
  rs_mm: 53.529218
  rf_mm: 71.529218
- name: mentalis_l
  type: linear
  attachment: [6.809285, -80.166961, 99.587031]
  insertion: [9.731483, -98.455435, 92.387729]
  zone_deg: 45.0
  rs_mm: 19.870518
  rf_mm: 37.870518
- name: mentalis_r
  type: linear
  attachment: [-6.809285, -80.166961, 99.587031]
  insertion: [-9.731483, -98.455435, 92.387729]
  zone_deg: 45.0
  rs_mm: 19.870518
  rf_mm: 37.870518
- name: orbicularis_oris
  type: sphincter
  center: [0.0, -68.602453, 94.843153]
  axes:
  - [1.0, 0.0, 0.0]
  - [0.0, 1.0, 0.0]
  - [0.0, 0.0, 1.0]
  semi_axes_mm: [30.991465, 17.357677]
- name: orbicularis_oculi_l
  type: sphincter
  center: [34.995439, -0.572856, 82.235462]
  axes:
  - [0.94611, -0.094979, -0.309606]
  - [0.099887, 0.994999, -0.0]
  - [0.308058, -0.030926, 0.950865]
  semi_axes_mm: [22.672828, 31.449033]
- name: orbicularis_oculi_r
  type: sphincter
  center: [-34.995439, -0.572856, 82.235462]
  axes:
  - [0.94611, 0.094979, 0.309606]
  - [-0.099887, 0.994999, -0.0]
  - [-0.308058, -0.030926, 0.950865]
  semi_axes_mm: [22.672828, 31.449033]
