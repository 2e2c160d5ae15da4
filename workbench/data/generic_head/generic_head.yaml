format: workbench-generic-model/1
mesh: generic_head.ply
mesh_units: mm
arrays: generic_head.npz
uv_from_mesh: false
landmarks: {'0': 1084, '1': 1413, '2': 2034, '3': 2212, '4': 3152, '5': 4977, '6': 6188, '7': 9143, '8': 11565, '9': 14080,
  '10': 16600, '11': 18373, '12': 20186, '13': 21070, '14': 21289, '15': 21823, '16': 22138, '17': 2935, '18': 4175, '19': 5481,
  '20': 7541, '21': 9733, '22': 13224, '23': 15680, '24': 17538, '25': 19143, '26': 20497, '27': 11643, '28': 11782, '29': 11776,
  '30': 11629, '31': 9684, '32': 10836, '33': 11605, '34': 12638, '35': 13821, '36': 4165, '37': 4893, '38': 6355, '39': 8135,
  '40': 6601, '41': 5019, '42': 15456, '43': 17043, '44': 18436, '45': 19130, '46': 18269, '47': 16659, '48': 7468, '49': 8868,
  '50': 10493, '51': 11596, '52': 12305, '53': 14287, '54': 16003, '55': 14432, '56': 13112, '57': 11717, '58': 10110, '59': 8826,
  '60': 8267, '61': 9963, '62': 11452, '63': 13134, '64': 15387, '65': 13130, '66': 11292, '67': 9954, ear_r_tragus: 1323,
  ear_r_helix_top: 384, ear_r_lobule: 662, ear_l_tragus: 21953, ear_l_helix_top: 22937, ear_l_lobule: 22472}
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
