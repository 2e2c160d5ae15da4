"""Peer for bench_detect: MediaPipe 0.10.14 legacy face mesh, run in ITS OWN interpreter.

MediaPipe cannot live in the workbench's environment (it installs the non-headless
opencv-contrib-python over the headless one), so bench_detect calls this script with the
interpreter named by ``WORKBENCH_MEDIAPIPE_PYTHON`` (a separate venv with mediapipe==0.10.14).

    python _mediapipe_peer.py IMAGE.png [...]   ->  JSON on stdout:
    {"load_s": s, "views": [{"image": path, "seconds": s, "points": [[x, y], ...] | null}]}

Points are pixels with (0, 0) at the centre of the top-left pixel (MediaPipe's normalised
coordinates put 0 at the image's left edge: x_px = x * W - 0.5).
"""

import json
import sys
import time

import cv2
import mediapipe as mp

t = time.perf_counter()
mesh = mp.solutions.face_mesh.FaceMesh(static_image_mode=True, max_num_faces=1, refine_landmarks=True)
load_s = time.perf_counter() - t
views = []
for path in sys.argv[1:]:
    img = cv2.cvtColor(cv2.imread(path), cv2.COLOR_BGR2RGB)
    h, w = img.shape[:2]
    t = time.perf_counter()
    res = mesh.process(img)
    dt = time.perf_counter() - t
    pts = None
    if res.multi_face_landmarks:
        pts = [[p.x * w - 0.5, p.y * h - 0.5] for p in res.multi_face_landmarks[0].landmark]
    views.append({"image": path, "seconds": dt, "points": pts})
print(json.dumps({"load_s": load_s, "views": views}))
