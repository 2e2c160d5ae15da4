format: workbench-generic-model/1
mesh: generic_head.ply
mesh_units: mm
arrays: generic_head.npz
uv_from_mesh: false
landmarks: {'0': 1132, '1': 1759, '2': 2509, '3': 2805, '4': 3376, '5': 5028, '6': 6971, '7': 9426, '8': 11545, '9': 13688,
  '10': 16029, '11': 17968, '12': 19742, '13': 20524, '14': 20739, '15': 21457, '16': 22085, '17': 3135, '18': 4430, '19': 6351,
  '20': 7839, '21': 10067, '22': 13366, '23': 14768, '24': 16959, '25': 18864, '26': 20164, '27': 11710, '28': 11599, '29': 11708,
  '30': 11591, '31': 9613, '32': 10907, '33': 11578, '34': 12428, '35': 13581, '36': 4941, '37': 5527, '38': 6901, '39': 8123,
  '40': 7159, '41': 5515, '42': 15293, '43': 16363, '44': 17895, '45': 18461, '46': 17883, '47': 16231, '48': 7894, '49': 9316,
  '50': 10576, '51': 11808, '52': 12154, '53': 13874, '54': 15385, '55': 13989, '56': 13016, '57': 11298, '58': 9996, '59': 8954,
  '60': 8418, '61': 10139, '62': 11669, '63': 12883, '64': 14868, '65': 13027, '66': 11667, '67': 10008, ear_r_tragus: 1106,
  ear_r_helix_top: 363, ear_r_lobule: 614, ear_l_tragus: 22148, ear_l_helix_top: 22961, ear_l_lobule: 22592}
jaw_axis:
- [-56.0, -18.0, 2.0]
- [56.0, -18.0, 2.0]
muscles:
- name: zygomatic_major_l
  type: linear
  attachment: [48.492353, -22.336496, 53.309604]
  insertion: [22.991465, -67.572548, 91.900002]
  zone_deg: 40.0
  rs_mm: 64.697871
  rf_mm: 82.697871
- name: zygomatic_major_r
  type: linear
  attachment: [-48.492353, -22.336496, 53.309604]
  insertion: [-22.991465, -67.572548, 91.900002]
  zone_deg: 40.0
  rs_mm: 64.697871
  rf_mm: 82.697871
- name: levator_labii_superioris_l
  type: linear
  attachment: [34.073642, -17.037079, 80.371306]
  insertion: [12.236133, -57.973822, 104.81295]
  zone_deg: 35.0
  rs_mm: 52.441278
  rf_mm: 70.441278
- name: levator_labii_superioris_r
  type: linear
  attachment: [-34.073642, -17.037079, 80.371306]
  insertion: [-12.236133, -57.973822, 104.81295]
  zone_deg: 35.0
  rs_mm: 52.441278
  rf_mm: 70.441278
- name: depressor_anguli_oris_l
  type: linear
  attachment: [33.233009, -93.399679, 69.989541]
  insertion: [22.991465, -71.572548, 91.900002]
  zone_deg: 35.0
  rs_mm: 32.578845
  rf_mm: 50.578845
- name: depressor_anguli_oris_r
  type: linear
  attachment: [-33.233009, -93.399679, 69.989541]
  insertion: [-22.991465, -71.572548, 91.900002]
  zone_deg: 35.0
  rs_mm: 32.578845
  rf_mm: 50.578845
- name: frontalis_inner_l
  type: linear
  attachment: [14.548221, 64.986574, 83.460063]
  insertion: [15.275633, 30.23591, 95.633073]
  zone_deg: 40.0
  rs_mm: 36.828249
  rf_mm: 54.828249
- name: frontalis_inner_r
  type: linear
  attachment: [-14.548221, 64.986574, 83.460063]
  insertion: [-15.275633, 30.23591, 95.633073]
  zone_deg: 40.0
  rs_mm: 36.828249
  rf_mm: 54.828249
- name: frontalis_outer_l
  type: linear
  attachment: [41.734757, 64.035202, 63.511684]
  insertion: [47.944847, 29.485338, 78.874985]
  zone_deg: 40.0
  rs_mm: 38.318263
  rf_mm: 56.318263
- name: frontalis_outer_r
  type: linear
  attachment: [-41.734757, 64.035202, 63.511684]
  insertion: [-47.944847, 29.485338, 78.874985]
  zone_deg: 40.0
  rs_mm: 38.318263
  rf_mm: 56.318263
- name: corrugator_l
  type: linear
  attachment: [5.651136, 2.422368, 94.401175]
  insertion: [30.187219, 26.772965, 89.928619]
  zone_deg: 40.0
  rs_mm: 34.856488
  rf_mm: 52.856488
- name: corrugator_r
  type: linear
  attachment: [-5.651136, 2.422368, 94.401175]
  insertion: [-30.187219, 26.772965, 89.928619]
  zone_deg: 40.0
  rs_mm: 34.856488
  rf_mm: 52.856488
- name: risorius_l
  type: linear
  attachment: [49.126531, -66.138917, 41.558326]
  insertion: [23.991465, -69.072548, 91.900002]
  zone_deg: 30.0
  rs_mm: 56.34414
  rf_mm: 74.34414
- name: risorius_r
  type: linear
  attachment: [-49.126531, -66.138917, 41.558326]
  insertion: [-23.991465, -69.072548, 91.900002]
  zone_deg: 30.0
  rs_mm: 56.34414
  rf_mm: 74.34414
- name: mentalis_l
  type: linear
  attachment: [6.737143, -79.643114, 99.029271]
  insertion: [10.240311, -99.551126, 93.438696]
  zone_deg: 45.0
  rs_mm: 20.972737
  rf_mm: 38.972737
- name: mentalis_r
  type: linear
  attachment: [-6.737143, -79.643114, 99.029271]
  insertion: [-10.240311, -99.551126, 93.438696]
  zone_deg: 45.0
  rs_mm: 20.972737
  rf_mm: 38.972737
- name: orbicularis_oris
  type: sphincter
  center: [0.0, -68.654807, 94.817747]
  axes:
  - [1.0, 0.0, 0.0]
  - [0.0, 1.0, 0.0]
  - [0.0, 0.0, 1.0]
  semi_axes_mm: [30.991465, 16.61529]
- name: orbicularis_oculi_l
  type: sphincter
  center: [34.865107, -0.349945, 79.86911]
  axes:
  - [0.916717, -0.262188, -0.301475]
  - [0.274982, 0.961449, 0.0]
  - [0.289853, -0.0829, 0.953474]
  semi_axes_mm: [20.548002, 30.284235]
- name: orbicularis_oculi_r
  type: sphincter
  center: [-34.865107, -0.349945, 79.86911]
  axes:
  - [0.916717, 0.262188, 0.301475]
  - [-0.274982, 0.961449, 0.0]
  - [-0.289853, -0.0829, 0.953474]
  semi_axes_mm: [20.548002, 30.284235]
