units: mm
cameras:
- {name: right, width: 1024, height: 1024, model: OPENCV, image: images/right.png, mask: masks/right.png, landmarks: landmarks/right.json}
- {name: center, width: 1024, height: 1024, model: OPENCV, image: images/center.png, mask: masks/center.png, landmarks: landmarks/center.json}
- {name: left, width: 1024, height: 1024, model: OPENCV, image: images/left.png, mask: masks/left.png, landmarks: landmarks/left.json}
- {name: heldout, width: 1024, height: 1024, model: OPENCV, role: heldout, image: images/heldout.png, mask: masks/heldout.png}
calibration:
  object:
    dictionary: DICT_5X5_1000
    planes:
    - name: upper
      squares: [7, 5]
      square_mm: 30.0
      marker_mm: 22.0
      first_id: 0
      origin: [-105.0, 80.44343375274775, -98.04171400602922]
      x_axis: [1.0, 0.0, 0.0]
      y_axis: [0.0, -0.7071067811865476, 0.7071067811865476]
    - name: lower
      squares: [7, 5]
      square_mm: 30.0
      marker_mm: 22.0
      first_id: 17
      origin: [-105.0, -46.8357868608308, 8.024303171952916]
      x_axis: [1.0, 0.0, 0.0]
      y_axis: [0.0, -0.7071067811865476, -0.7071067811865476]
    images: {right: calib/object_right.png, center: calib/object_center.png, left: calib/object_left.png}
  board:
    type: charuco
    dictionary: DICT_4X4_250
    squares: [18, 13]
    square_mm: 15.0
    marker_mm: 11.0
    images:
      right: [calib/board_right_00.png, calib/board_right_01.png, calib/board_right_02.png, calib/board_right_03.png, calib/board_right_04.png,
        calib/board_right_05.png, calib/board_right_06.png, calib/board_right_07.png, calib/board_right_08.png, calib/board_right_09.png,
        calib/board_right_10.png, calib/board_right_11.png, calib/board_right_12.png, calib/board_right_13.png, calib/board_right_14.png,
        calib/board_right_15.png, calib/board_right_16.png, calib/board_right_17.png, calib/board_right_18.png, calib/board_right_19.png,
        calib/board_right_20.png, calib/board_right_21.png, calib/board_right_22.png, calib/board_right_23.png]
      center: [calib/board_center_00.png, calib/board_center_01.png, calib/board_center_02.png, calib/board_center_03.png,
        calib/board_center_04.png, calib/board_center_05.png, calib/board_center_06.png, calib/board_center_07.png, calib/board_center_08.png,
        calib/board_center_09.png, calib/board_center_10.png, calib/board_center_11.png, calib/board_center_12.png, calib/board_center_13.png,
        calib/board_center_14.png, calib/board_center_15.png, calib/board_center_16.png, calib/board_center_17.png, calib/board_center_18.png,
        calib/board_center_19.png, calib/board_center_20.png, calib/board_center_21.png, calib/board_center_22.png, calib/board_center_23.png]
      left: [calib/board_left_00.png, calib/board_left_01.png, calib/board_left_02.png, calib/board_left_03.png, calib/board_left_04.png,
        calib/board_left_05.png, calib/board_left_06.png, calib/board_left_07.png, calib/board_left_08.png, calib/board_left_09.png,
        calib/board_left_10.png, calib/board_left_11.png, calib/board_left_12.png, calib/board_left_13.png, calib/board_left_14.png,
        calib/board_left_15.png, calib/board_left_16.png, calib/board_left_17.png, calib/board_left_18.png, calib/board_left_19.png,
        calib/board_left_20.png, calib/board_left_21.png, calib/board_left_22.png, calib/board_left_23.png]
ground_truth: ground_truth
