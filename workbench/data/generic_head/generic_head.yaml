format: workbench-generic-model/1
mesh: generic_head.ply
mesh_units: mm
arrays: generic_head.npz
uv_from_mesh: false
landmarks: {'0': 1145, '1': 1438, '2': 1998, '3': 2305, '4': 2851, '5': 4739, '6': 6410, '7': 8695, '8': 11685, '9': 14314,
  '10': 16718, '11': 18428, '12': 20163, '13': 21064, '14': 21345, '15': 21842, '16': 22155, '17': 2728, '18': 3982, '19': 5404,
  '20': 7466, '21': 9726, '22': 13517, '23': 15906, '24': 17696, '25': 19209, '26': 20593, '27': 11780, '28': 11777, '29': 11773,
  '30': 11601, '31': 9283, '32': 10587, '33': 11581, '34': 12535, '35': 14000, '36': 3969, '37': 4662, '38': 6190, '39': 7833,
  '40': 6449, '41': 4785, '42': 15688, '43': 17166, '44': 18793, '45': 19321, '46': 18627, '47': 16892, '48': 7222, '49': 8742,
  '50': 10200, '51': 11570, '52': 12693, '53': 14541, '54': 16159, '55': 14830, '56': 13204, '57': 11551, '58': 9804, '59': 8712,
  '60': 7957, '61': 10006, '62': 11871, '63': 13423, '64': 15609, '65': 13224, '66': 11248, '67': 9821, ear_r_tragus: 1315,
  ear_r_helix_top: 414, ear_r_lobule: 697, ear_l_tragus: 21918, ear_l_helix_top: 22907, ear_l_lobule: 22534}
jaw_axis:
- [-56.0, -18.0, 2.0]
- [56.0, -18.0, 2.0]
muscles:
- name: zygomatic_major_l
  type: linear
  attachment: [60.17818, -21.16123, 59.322169]
  insertion: [22.618904, -68.530998, 91.900124]
  zone_deg: 40.0
  rs_mm: 68.672536
  rf_mm: 86.672536
- name: zygomatic_major_r
  type: linear
  attachment: [-60.238056, -21.033294, 59.019797]
  insertion: [-22.866922, -68.665237, 91.900002]
  zone_deg: 40.0
  rs_mm: 68.894931
  rf_mm: 86.894931
- name: levator_labii_superioris_l
  type: linear
  attachment: [35.432734, -16.609139, 83.656478]
  insertion: [12.326848, -58.573132, 105.276894]
  zone_deg: 35.0
  rs_mm: 52.557597
  rf_mm: 70.557597
- name: levator_labii_superioris_r
  type: linear
  attachment: [-35.426764, -16.592164, 83.650077]
  insertion: [-12.319424, -58.552834, 105.266159]
  zone_deg: 35.0
  rs_mm: 52.553801
  rf_mm: 70.553801
- name: depressor_anguli_oris_l
  type: linear
  attachment: [33.865326, -93.871445, 70.384063]
  insertion: [23.873114, -71.70356, 93.785416]
  zone_deg: 35.0
  rs_mm: 33.747337
  rf_mm: 51.747337
- name: depressor_anguli_oris_r
  type: linear
  attachment: [-33.889525, -93.778507, 70.45422]
  insertion: [-23.930237, -71.831039, 93.741486]
  zone_deg: 35.0
  rs_mm: 33.513811
  rf_mm: 51.513811
- name: frontalis_inner_l
  type: linear
  attachment: [12.516228, 60.947898, 76.216757]
  insertion: [15.167862, 30.4624, 94.914139]
  zone_deg: 40.0
  rs_mm: 35.860686
  rf_mm: 53.860686
- name: frontalis_inner_r
  type: linear
  attachment: [-12.778943, 60.874144, 76.179986]
  insertion: [-15.146849, 30.446228, 94.917778]
  zone_deg: 40.0
  rs_mm: 35.812985
  rf_mm: 53.812985
- name: frontalis_outer_l
  type: linear
  attachment: [38.456874, 61.900451, 60.249496]
  insertion: [46.239597, 29.109129, 77.342079]
  zone_deg: 40.0
  rs_mm: 37.788861
  rf_mm: 55.788861
- name: frontalis_outer_r
  type: linear
  attachment: [-38.453969, 61.907718, 60.238854]
  insertion: [-46.248779, 29.045071, 77.371521]
  zone_deg: 40.0
  rs_mm: 37.871373
  rf_mm: 55.871373
- name: corrugator_l
  type: linear
  attachment: [4.774585, 2.585613, 94.042686]
  insertion: [30.610365, 27.912434, 90.905083]
  zone_deg: 40.0
  rs_mm: 36.315009
  rf_mm: 54.315009
- name: corrugator_r
  type: linear
  attachment: [-4.972228, 2.593209, 93.960012]
  insertion: [-30.611395, 27.9132, 90.906792]
  zone_deg: 40.0
  rs_mm: 36.163393
  rf_mm: 54.163393
- name: risorius_l
  type: linear
  attachment: [54.18915, -65.231288, 47.637309]
  insertion: [24.00647, -69.194122, 91.899918]
  zone_deg: 30.0
  rs_mm: 53.720357
  rf_mm: 71.720357
- name: risorius_r
  type: linear
  attachment: [-54.191515, -65.264836, 47.583815]
  insertion: [-24.011724, -69.183868, 91.899979]
  zone_deg: 30.0
  rs_mm: 53.759659
  rf_mm: 71.759659
- name: mentalis_l
  type: linear
  attachment: [6.364758, -77.418626, 96.870444]
  insertion: [11.833799, -100.34771, 97.202835]
  zone_deg: 45.0
  rs_mm: 23.574643
  rf_mm: 41.574643
- name: mentalis_r
  type: linear
  attachment: [-6.275169, -77.476276, 96.858892]
  insertion: [-11.872869, -100.287697, 97.194725]
  zone_deg: 45.0
  rs_mm: 23.490593
  rf_mm: 41.490593
- name: orbicularis_oris
  type: sphincter
  center: [0.0, -68.61201, 94.903189]
  axes:
  - [1.0, 0.0, 0.0]
  - [0.0, 1.0, 0.0]
  - [0.0, 0.0, 1.0]
  semi_axes_mm: [30.991465, 17.379457]
- name: orbicularis_oculi_l
  type: sphincter
  center: [35.434232, -0.607733, 82.86974]
  axes:
  - [0.952531, -0.095878, -0.28895]
  - [0.10015, 0.994972, 0.0]
  - [0.287497, -0.028938, 0.957344]
  semi_axes_mm: [22.927167, 31.516034]
- name: orbicularis_oculi_r
  type: sphincter
  center: [-35.434232, -0.607733, 82.86974]
  axes:
  - [0.952531, 0.095878, 0.28895]
  - [-0.10015, 0.994972, 0.0]
  - [-0.287497, -0.028938, 0.957344]
  semi_axes_mm: [22.927167, 31.516034]
