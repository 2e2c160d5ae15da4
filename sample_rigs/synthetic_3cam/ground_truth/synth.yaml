command: workbench synth RIG_DIR --subject-seed 1 --subject-scale 1.0 --seed 0 --cameras 3 --noise-px 0.5 --image-size 1024
  --board-poses 24 --supersample 2
subject: subject_1
seed: 0
cameras: 3
noise_px: 0.5
image_size: 1024
board_poses: 24
supersample: 2
skin: {tone: 0.8754500071250689, seed: 1}
neck_cut_y_mm: -159.98241
