"""Landmark detection (dlib backend) and head masks on rendered ICT-FaceKit heads with ground truth."""

import numpy as np
import pytest

pytest.importorskip("dlib", reason="the 'detect' extra is not installed (pip install '.[detect]')")
pytest.importorskip("face_recognition_models", reason="the 'detect' extra is not installed (pip install '.[detect]')")

from tests.support import detect_scene as scene  # noqa: E402

from workbench.landmarks.consistency import check_views, view_thresholds  # noqa: E402
from workbench.landmarks.detect import Detection, detect, detect_landmarks, to_scheme  # noqa: E402
from workbench.landmarks.headmask import MaskParams, below_neck, head_mask, iou  # noqa: E402
from workbench.landmarks.scheme import IBUG68  # noqa: E402


@pytest.fixture(scope="module")
def views():
    if not scene.available():
        pytest.skip(f"third-party asset {scene.ICT} is absent (../shared/assets is not beside this clone)")
    head, cams, rendered = scene.rendered(seed=1, size=512)
    dets = [detect(rgb) for rgb, _, _ in rendered]
    return head, cams, rendered, dets


def test_detection_lands_near_the_true_landmarks(views):
    _, cams, rendered, dets = views
    for cam, (rgb, _, truth), d in zip(cams, rendered, dets):
        assert d is not None, cam.name
        err = np.linalg.norm(d.points - truth, axis=1)  # NaN where the true point is hidden
        # 512 px views, face ~300 px tall; the rest is ICT's vertex choice vs the iBUG annotation
        assert np.nanmedian(err) < 8.0, (cam.name, np.nanmedian(err))
        inner = err[27:68]  # nose, eyes, lips: no silhouette sliding
        assert np.nanpercentile(inner, 90) < 13.0, (cam.name, np.nanpercentile(inner, 90))


def test_mapping_is_ibug_order_on_the_subjects_right(views):
    _, cams, rendered, dets = views
    front = [c.name for c in cams].index("front")
    pts = detect_landmarks(rendered[front][0])
    assert list(pts) == list(IBUG68)
    # iBUG 0 / 36 (jaw start, outer eye corner) are on the subject's right = image left in a frontal view
    assert pts["0"][0] < pts["16"][0] and pts["36"][0] < pts["45"][0] and pts["48"][0] < pts["54"][0]
    # a mirrored mapping would put each point on its partner: the true mapping is much closer
    truth = rendered[front][2]
    d = dets[front].points
    mirror = [int(scene_mirror(i)) for i in range(68)]
    assert np.nanmedian(np.linalg.norm(d - truth, axis=1)) * 3 < np.nanmedian(np.linalg.norm(d[mirror] - truth, axis=1))


def scene_mirror(i: int) -> str:
    from workbench.landmarks.scheme import MIRROR

    return MIRROR[str(i)]


def test_points_outside_the_image_are_absent_and_no_face_gives_nothing():
    p = np.tile([10.0, 10.0], (68, 1))
    p[5] = [-3.0, 10.0]
    p[6] = [10.0, 100.5]
    out = to_scheme(Detection(p, 1.0, (0, 0, 50, 50), "dlib"), width=100, height=100)
    assert "5" not in out and "6" not in out and len(out) == 66
    assert detect_landmarks(np.full((200, 200, 3), 120, np.uint8)) == {}


def test_outlier_rejection_drops_a_corrupted_view(views):
    head, cams, rendered, dets = views
    obs = np.stack([d.points for d in dets])
    boxes = np.array([d.box[2] - d.box[0] for d in dets])
    corrupt = np.arange(36, 48)  # the eyes of one view slide 40 px (a detector failure)
    obs[0, corrupt] += [0.0, 40.0]
    chk = check_views(cams, obs, view_thresholds(boxes))
    assert chk.rejected[0, corrupt].all()
    assert chk.inlier[1:, corrupt].all()
    err = np.linalg.norm(chk.X[corrupt] - head.landmarks[corrupt], axis=1)
    assert np.median(err) < 6.0  # mm: the eyes still triangulate from the two good views
    assert chk.confidence[corrupt].max() < np.median(chk.confidence[48:68])


def test_grabcut_head_mask_iou(views):
    _, cams, rendered, dets = views
    for cam, (rgb, truth_mask, _), d in zip(cams, rendered, dets):
        m = head_mask(rgb, d.points)
        truth = truth_mask & ~below_neck(truth_mask.shape, d.points, MaskParams().neck)
        assert iou(m, truth) >= 0.95, (cam.name, iou(m, truth))
        assert not (m & below_neck(m.shape, d.points, MaskParams().neck)).any()


def test_grabcut_head_mask_on_a_cluttered_background():
    if not scene.available() or not (scene.ASSETS / "opencv_stereo" / "left01.jpg").is_file():
        pytest.skip("third-party assets (ict_facekit, opencv_stereo) are absent")
    _, cams, rendered = scene.rendered(seed=1, size=512, background="left01.jpg")
    front = [c.name for c in cams].index("front")
    rgb, truth_mask, _ = rendered[front]
    d = detect(rgb)
    truth = truth_mask & ~below_neck(truth_mask.shape, d.points, MaskParams().neck)
    assert iou(head_mask(rgb, d.points), truth) >= 0.95
